"""The commands' argument parser (analysis, plots, merge, replay, view; ScriptParser for the
scripts under experiments/): argparse's, with its errors on one line, as the sweep's (a
usage block above the error is argparse's default; a script reading stderr sees one line
naming the argument and where to look), beginning as every command's own errors do
(errors.error_line: swarmvec.X: error:); the types of their options (whole numbers, seeds,
threads, a file to write at the end), shared with the bench's KEY=VALUE reader; and the
check of a figure directory they make before printing anything."""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

from .errors import ResultsError, error_line

# plots', replay's and view's --master-seed
MASTER_SEED_HELP = "of a merged dataset, the master seed whose trials to show (default: its first)"
# what plots', replay's and view's --point is when not given (analysis.point_shown)
POINT_DEFAULT = "(default 0; of a merged dataset's master seed that ran none there, its first)"


class _Version(argparse.Action):
    """--version: about.text(), worked out only when asked for (it runs git)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from .about import show

        parser.exit(show())


class Parser(argparse.ArgumentParser):
    """argparse's, with its errors on one line, and --version (about.text) as every command's."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.add_argument(
            "--version", action=_Version, help="print swarmvec's version, git commit and libraries, and exit"
        )

    def error(self, message: str):
        sys.stderr.write(error_line(self.prog, f"{message} (see {self.prog} --help)") + "\n")
        sys.exit(2)


class ScriptParser(Parser):
    """The command line of a script under experiments/ (python experiments/NAME.py): Parser's
    one-line usage errors, exit 2, begun "NAME: error:" as the scripts' own lines are
    (errors.command_name); fail() says a script's own refusal of its arguments the same way.
    `file`: the script's (__file__, or its name)."""

    def __init__(self, file: str | None = None, prog: str | None = None, **kw):
        # argparse makes a subcommand's parser with prog= (PROG SUB) and no file
        super().__init__(prog=prog or f"python experiments/{Path(file).stem}.py", **kw)

    def fail(self, message, code: int = 2) -> int:
        """Print `message` as the script's one-line error; its exit code, `code` (return it):
        2, its arguments refused, unless the script says another."""
        sys.stderr.write(error_line(self.prog, " ".join(str(message).split())) + "\n")
        return code


def dpi(text: str) -> int:
    """--dpi: a raster resolution a figure can be drawn at (a 30,000 dpi page is gigabytes)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: a whole number of dots per inch") from None
    if not 20 <= v <= 1200:
        raise argparse.ArgumentTypeError(f"{v}: must be in 20..1200")
    return v


def path(text: str) -> str:
    """A path option (--dest, --out, --into): an empty one would be the working directory
    (Path("") is "."), or read as not given at all; it is refused instead."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: empty; give a path")
    return text


def whole(low: int, high: int | None = None, allowed: str | None = None):
    """A type for an option or KEY=VALUE (argparse's, bench.read_args'): a whole number in
    low..high (high None: no bound); `allowed` says so in words. Its error begins with the
    value, as dpi's does."""
    allowed = allowed or (f"a whole number >= {low}" if high is None else f"a whole number in {low}..{high}")

    def read(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or v < low or (high is not None and v > high):
            raise argparse.ArgumentTypeError(f"{text}: must be {allowed}")
        return v

    return read


def wholes(low: int, high: int | None = None, allowed: str | None = None):
    """A type: a comma-separated list of distinct whole numbers in low..high."""
    allowed = allowed or (f"whole numbers >= {low}" if high is None else f"whole numbers in {low}..{high}")
    one = whole(low, high)

    def read(text: str) -> tuple[int, ...]:
        try:
            vals = tuple(one(t) for t in text.split(","))
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(f"{text}: must be {allowed}, comma-separated") from None
        twice = next((v for i, v in enumerate(vals) if v in vals[:i]), None)
        if twice is not None:
            raise argparse.ArgumentTypeError(f"{text}: lists {twice} twice")
        return vals

    return read


def number(low: float):
    """A type: a finite number >= low."""

    def read(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and v >= low):
            raise argparse.ArgumentTypeError(f"{text}: must be a number >= {low:g}")
        return v

    return read


def threads(many: bool = False):
    """A type: a count of threads Numba can run (many: a comma-separated list of them).
    It imports Numba, for its NUMBA_NUM_THREADS."""
    import numba

    n = numba.config.NUMBA_NUM_THREADS
    allowed = f"in 1..{n} (the threads Numba may use: NUMBA_NUM_THREADS)"
    return wholes(1, n, f"whole numbers {allowed}") if many else whole(1, n, f"a whole number {allowed}")


# a master seed: trial seeds derive from it, and it is an int64 column (config.py's rule)
SEED = whole(0, 2**63 - 1, "a whole number in [0, 2**63)")


def out_file(text: str) -> str:
    """A file a command writes when it has finished (--out FILE): refused at once where it
    could not be written, not after the minutes of work - an empty path, a directory, a
    directory that does not exist or where no file can be made (tried). Nothing is left."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: empty; give a file")
    p = Path(text).expanduser()
    d = p.parent
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: is a directory; give a file")
    if not d.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: {d} is not a directory; give a file in one that exists")
    if not os.access(d, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise argparse.ArgumentTypeError(f"{text}: cannot write there (no permission)")
    # os.access says yes to root anywhere, and nothing of /proc or a read-only mount: try it
    # (a file opened to append, which changes nothing; none there, a probe file made and
    # removed; a device or pipe is not opened: a FIFO would wait for its reader)
    try:
        if p.is_file():
            open(p, "a").close()
        elif not p.exists():
            fd, probe = tempfile.mkstemp(prefix=f".{p.name}.probe-", dir=d)
            os.close(fd)
            os.unlink(probe)
    except OSError as e:
        where = "" if p.exists() else f"a new file in {d}: "
        raise argparse.ArgumentTypeError(f"{text}: cannot write there ({where}{e.strerror or e})") from None
    return text


def write_out(text: str, path: str, option: str = "--out") -> str | None:
    """Write `text` to the file `path` of `option` (out_file's, at a command's end); None, or
    the one line saying why it could not (a full disk), naming the option. A file is written
    as io writes every file (a temporary one beside it, fsync'd, renamed over it), so a
    failure leaves no half of it (and an earlier file whole); a device or pipe (/dev/stdout)
    is written as it is."""
    p = Path(path).expanduser()
    try:
        if (p.exists() and not p.is_file()) or (p.is_symlink() and not p.exists()):
            with open(p, "w") as f:
                f.write(text)
            return None
        from . import io  # pandas and pyarrow: only once the command's work is done

        p = Path(os.path.realpath(p))  # a link's file replaced, not the link
        # the mode open(path, "w") leaves (an earlier file's, else the umask's)
        mode = p.stat().st_mode & 0o7777 if p.exists() else 0o666 & ~_umask()

        def write(tmp: Path) -> None:
            tmp.write_text(text, encoding="utf-8")
            os.chmod(tmp, mode)

        io.atomic(p, write)
    except OSError as e:
        return f"{option} {path}: cannot write it ({e.strerror or e})"
    return None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_dest(dest: Path, shown: str) -> None:
    """ResultsError unless figures can be written in the directory `dest` (made when missing),
    said as `shown` (the option, or the default path): before a command prints or draws."""
    d = Path(dest)
    while not d.exists() and d.parent != d:
        d = d.parent
    if d == Path(dest) and not d.is_dir():
        raise ResultsError(f"{shown}: exists and is not a directory; give a directory for the figures")
    if not d.is_dir():
        raise ResultsError(f"{shown}: cannot write the figures ({d} is a file, not a directory)")
    if not os.access(d, os.W_OK | os.X_OK):
        raise ResultsError(f"{shown}: cannot write the figures (no permission to write in {d})")
    # os.access says yes to root anywhere, and nothing of /proc or a read-only mount: try it,
    # making the missing directories and a probe file, then removing all of them again
    missing, p = [], Path(dest)
    while not p.exists() and p.parent != p:
        missing.append(p)
        p = p.parent
    made = []
    try:
        for m in reversed(missing):
            m.mkdir()
            made.append(m)
        probe = Path(dest) / f".probe-{os.getpid()}"
        probe.touch()
        probe.unlink()
    except OSError as e:
        raise ResultsError(f"{shown}: cannot write the figures ({e.strerror or e})") from None
    finally:
        for m in reversed(made):
            try:
                m.rmdir()
            except OSError:
                pass
