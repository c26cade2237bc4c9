"""The errors a user sees, in a module that imports nothing heavy, so that reading results
(io, analysis) does not pull in Hydra or Numba. Each one's str() is one line that says what
to do; the command maps them to its exit codes (sweep.py: 2, 74, 75)."""

from __future__ import annotations

import errno as _errno
import os as _os
import sys as _sys

EXIT_PIPE = 141  # 128 + SIGPIPE, as a tool killed by the broken pipe would


def printed(make) -> int:
    """Print make()'s text on stdout; a reader that went away (`| head`, `| grep -q`) ends it
    quietly, EXIT_PIPE (it was a BrokenPipeError traceback). 0 when it was printed."""
    try:
        print(make(), flush=True)
    except BrokenPipeError:
        # the interpreter flushes stdout again at exit: point it at /dev/null first
        devnull = _os.open(_os.devnull, _os.O_WRONLY)
        _os.dup2(devnull, _sys.stdout.fileno())
        return EXIT_PIPE
    return 0


def _one_line(msg) -> str:
    return " ".join(str(msg).split())


def number(v) -> str:
    """A value as a user types it: a float in the fewest digits that read back as it (3, 4.5,
    0.1234561; not :g's six significant digits, which write 0.1234561 and 0.1234562 alike)."""
    if isinstance(v, float):
        text = repr(float(v))
    elif getattr(getattr(v, "dtype", None), "kind", "") == "f":  # NumPy's float32, float16
        text = str(v)  # the fewest digits at its own precision (repr(float(v)): 0.10000000149011612)
    else:
        return str(v)
    return text[:-2] if text.endswith(".0") else text


def shown(path, limit: int = 160) -> str:
    """A path as a message shows it: whole unless very long (a 4,000-character out)."""
    text = str(path)
    return text if len(text) <= limit else f"{text[:100]}...{text[-40:]} ({len(text)} characters)"


def command_name(prog: str) -> str:
    """How a command names itself at the start of its lines on stderr: swarmvec.X, for its
    prog python -m swarmvec.X (the command to type, as its usage line and --help show it);
    NAME for a script's, python experiments/NAME.py (and its subcommand after it)."""
    if prog.startswith("python -m "):
        return prog.removeprefix("python -m ")
    if prog.startswith("python "):
        script, _, sub = prog.removeprefix("python ").partition(" ")
        return " ".join(filter(None, [script.rsplit("/", 1)[-1].removesuffix(".py"), sub]))
    return prog


def error_line(prog: str, message) -> str:
    """A command's one-line error, argparse's (cli.Parser) and its own alike:
    "swarmvec.X: error: MESSAGE" for the command `prog` (python -m swarmvec.X)."""
    return f"{command_name(prog)}: error: {message}"


def note_line(prog: str, message) -> str:
    """A command's one-line note on stderr, beside its errors (error_line): something true
    of what it shows that the user did not ask about, "swarmvec.X: note: MESSAGE"."""
    return f"{command_name(prog)}: note: {message}"


class ConfigError(ValueError):
    """A user's mistake in the overrides or run settings; str() is one line naming the key."""

    def __init__(self, msg: str):
        super().__init__(_one_line(msg))


class ResultsError(ValueError):
    """A results directory or file that cannot be read as swarmvec results."""


class OutputError(OSError):
    """Writing the results directory failed (disk full, read-only, I/O error) while the
    command itself was right: fix the cause and run the same command (it resumes).
    `saved` of `total` trials were safe in `out` when it happened."""

    def __init__(self, msg: str, err: int | None = None, out=None, saved: int = 0, total: int = 0):
        super().__init__(err if err is not None else _errno.EIO, _one_line(msg))
        self.msg, self.out, self.saved, self.total = _one_line(msg), out, saved, total

    def __str__(self) -> str:
        return self.msg


class OutInUse(RuntimeError):
    """Another swarmvec run holds the lock on `out`; str() names it and what to do."""

    def __init__(self, msg: str, out=None):
        super().__init__(_one_line(msg))
        self.out = out


class ClusterError(RuntimeError):
    """A sharded run's cluster cannot be reached or has no worker that computes this
    machine's numbers; str() is one line saying what to do (the command's exit code 69)."""

    def __init__(self, msg: str):
        super().__init__(_one_line(msg))


class ShardsFailed(RuntimeError):
    """Shards of a sharded run failed on the workers after their retries. `saved` of
    `total` trials are safe in `out` (the same command resumes); str() is one line."""

    def __init__(self, msg: str, out=None, saved: int = 0, total: int = 0):
        super().__init__(_one_line(msg))
        self.out, self.saved, self.total = out, saved, total
