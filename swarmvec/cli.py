"""The reading commands' argument parser (analysis, plots, merge, replay, view): argparse's,
with its errors on one line, as the sweep's (a usage block above the error is argparse's
default; a script reading stderr sees one line naming the argument and where to look),
beginning as every command's own errors do (errors.error_line: swarmvec.X: error:); and
the check of a figure directory they make before printing anything."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .errors import ResultsError, error_line

# plots', replay's and view's --master-seed
MASTER_SEED_HELP = "of a merged dataset, the master seed whose trials to show (default: its first)"
# what plots', replay's and view's --point is when not given (analysis.point_shown)
POINT_DEFAULT = "(default 0; of a merged dataset's master seed that ran none there, its first)"


class Parser(argparse.ArgumentParser):
    def error(self, message: str):
        sys.stderr.write(error_line(self.prog, f"{message} (see {self.prog} --help)") + "\n")
        sys.exit(2)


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


def out_file(text: str) -> str:
    """A file a command writes when it has finished (--out FILE): refused at once where it
    could not be written, not after the minutes of work - an empty path, a directory, a
    directory that does not exist or that this user cannot write in. Nothing is created."""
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
    return text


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
