"""Ownership of an output directory: one run at a time, and cleanup that removes only what
this run made.

`claim(out)` creates `out` (and its missing parents), takes an exclusive lock on it, and
only then looks at what it holds, so two runs can never both decide that a directory is
theirs. The lock is `flock(LOCK_EX | LOCK_NB)` on `out/.swarmvec.lock`, held for the
whole run (released by the kernel if the process dies, even by kill -9, so a lock is never
stale). A second run arriving on a locked `out` - with the same config or another - is
refused at once with one line naming the holder (OutInUse; the command's exit code 75):
it does not wait, because a wait of unknown length looks like a hang, and once the first
run has finished the same command is refused as finished ("already holds results") or
resumes what it left. Locks are advisory and work on local file systems (and NFS v4).

What `claim` finds, under the lock:
  new      out did not exist, or is an empty directory: a fresh run;
  partial  out holds run.json and no manifest.json: an interrupted run to resume;
and a ConfigError for anything else (a finished run, other people's files - hidden ones
too: only swarmvec's own lock and temporary files, a .gitkeep or .keep, and the `allow`ed
names do not count - not a directory). An out that lies inside another run's, merge's or
optimisation's directory (one holding run.json, manifest.json, a results table,
optimize.json, or a lock a live run holds) is refused as well, naming that directory
(ConfigError, or OutInUse while a live run holds it): results are never written among
another run's. The check is made before anything is created and again
once out is locked, so a run that claims the enclosing directory at the same moment either
sees out's directories there ("holds other files") or is seen here by its lock.

Only in a directory found to be ours (new or partial) are the temporary files that a killed
run of ours left deleted - by their exact names (`.<one of swarmvec's files>.tmp-<pid>`),
never a stranger's. `Target.discard()` undoes a run that saved nothing: it deletes the files
the run recorded as written (`Target.wrote`), then removes the directories it created
itself, deepest first, with rmdir - which fails on a directory that holds anything else, so
a parent that another run has put results in since is never removed.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import re
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from . import io
from .errors import ConfigError, OutInUse, ResultsError, shown
from .io import MANIFEST, RUN_STATE

LOCK = ".swarmvec.lock"
# an optimisation's state file and the start of its format (optimize.py's STATE and FORMAT;
# it imports this module, tests/test_outdir.py checks they agree)
OPTIMIZATION, OPTIMIZATION_FORMAT = "optimize.json", "swarmvec-optimize/"
# the empty files that keep an empty directory in git: a directory holding only one is empty
PLACEHOLDERS = (".gitkeep", ".keep")
# the files swarmvec writes atomically (io._atomic: `.<name>.tmp-<pid>` first) in an out of
# its own: a run's and a merge's, and the optimiser's (optimize.py: STATE, GENERATIONS, ...)
_OWN_FILES = (
    io.RUN_STATE,
    io.MANIFEST,
    io.CONFIG,
    *(f"{t}.parquet" for t in io.TABLES),
    # optimize.py's STATE, GENERATIONS, BEST, FIGURE, VALIDATION* (it imports this module;
    # tests/test_outdir.py checks the two agree)
    OPTIMIZATION,
    "generations.parquet",
    "best.yaml",
    "convergence.png",
    "validation.csv",
    "validation.txt",
    "validation_trials.parquet",
)
_OWN_TEMP = re.compile(r"\.(?:" + "|".join(map(re.escape, _OWN_FILES)) + r")\.tmp-[0-9]+")
# in the directories a run makes inside its out (<table>.parts/, <table>/point=P/, a merge's
# runs/<R>/): its parts and shards, and the copies of its runs' files
_PART_TEMP = re.compile(
    r"\.(?:[A-Za-z0-9_=-]+\.parquet|" + "|".join(map(re.escape, _OWN_FILES)) + r")\.tmp-[0-9]+"
)
# errors of the machine, not of the command: the caller reports them as I/O errors
_ENVIRONMENT = {errno.ENOSPC, errno.EDQUOT, errno.EIO}


@dataclass
class Target:
    """An output directory claimed by this run: `path`, what it held (`state`), the lock."""

    path: Path
    state: str  # "new" | "partial"
    created: list[Path] = field(default_factory=list)  # directories this run made, outermost first
    written: list[Path] = field(default_factory=list)  # files and directories it wrote inside
    _fd: int | None = None
    ours: bool = False  # found to be a run's own (new or partial): its temp files may go

    @property
    def partial(self) -> bool:
        return self.state == "partial"

    def wrote(self, path: Path) -> None:
        """Record a file or directory this run created inside `path` (for discard)."""
        if path not in self.written:
            self.written.append(path)

    def release(self) -> None:
        """Drop the lock: unlink the lock file while still holding it (a run waiting on the
        old inode then sees it gone and retries), then close it."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            os.unlink(self.path / LOCK)
        except OSError:
            pass
        finally:
            os.close(fd)

    def discard(self) -> None:
        """Remove what this run wrote and the directories it created, if they are empty.
        Never raises (it runs while another error is on its way to the user)."""
        # temp files are ours only while we hold the lock, in a directory found to be ours
        held = self._fd is not None and self.ours
        for p in reversed(self.written):
            try:
                if p.is_dir() and not p.is_symlink():
                    if held:
                        _drop_temps(p, _PART_TEMP)
                    os.rmdir(p)
                else:
                    io.unlink(p)
            except OSError:
                pass
        if held:
            _drop_temps(self.path)
        self.release()
        for d in reversed(self.created):
            try:
                os.rmdir(d)  # only if empty: a parent holding anything else stays
            except OSError:
                break

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()
        return False


def _own_temp(name: str, pattern: re.Pattern = _OWN_TEMP) -> bool:
    """Whether `name` is a temporary file of one of swarmvec's writes (a kill cut short)."""
    return pattern.fullmatch(name) is not None


def _drop_temps(d: Path, pattern: re.Pattern = _OWN_TEMP) -> None:
    """Delete swarmvec's own temporary files in `d` (of writes a killed run left); only
    call it for a directory that is ours."""
    try:
        for name in os.listdir(d):
            if _own_temp(name, pattern):
                io.unlink(d / name)
    except OSError:
        pass


class _Label:
    """How a message names the directory: `out=DIR` (sweep) or `--into DIR` (merge)."""

    def __init__(self, out, label: str):
        self.text = f"{label}{shown(out)}"
        self.option = label.rstrip("= ")  # "out", "--into"

    def __str__(self) -> str:
        return self.text


def claim(out: Path | str, unique: bool = False, allow: tuple[str, ...] = (), label: str = "out=") -> Target:
    """Create and lock `out` (see the module docstring). With `unique`, `out` is a base
    name: the first of out, out-2, out-3, ... that this call creates itself is used.
    `allow`: names of files that may be there besides a run's own (a Hydra job's log and
    records, in the job directory Hydra made for it). `label`: how messages name out -
    "out=" (a sweep's setting) or "--into " (a merge's option). Raises ConfigError (one line
    naming out) or OutInUse; leaves nothing behind then."""
    path = Path(out).expanduser()
    who = _Label(out, label)
    try:
        return _claim(path, who, unique, allow)
    except OSError as e:
        if e.errno in _ENVIRONMENT or _interrupted_run(path):
            raise  # not the command's fault; for an interrupted run's out, the
            # caller counts what is saved
        if exists(path / MANIFEST):  # read-only, but finished anyway
            raise ConfigError(
                f"{who}: already holds results (a finished run); give a new directory"
            ) from None
        raise ConfigError(
            f"{who}: cannot write there ({e.strerror or e}); give a writable directory"
        ) from None


def hold(out: Path | str) -> Target:
    """Lock an existing directory that a tool of swarmvec's own (the optimiser) resumes in:
    the same exclusive lock as `claim`, without claim's look at what it holds. OutInUse
    when another run holds it."""
    target = Target(Path(out).expanduser(), "partial", ours=True)
    _lock(target, _Label(out, "out="))
    return target


def enclosing_run(path: Path | str) -> tuple[Path, str, str | None] | None:
    """The nearest directory above `path` that holds a swarmvec run or merge, as (that
    directory, what it holds, the lock holder's line or None), or None. What counts: a lock
    a live run holds ("held"), run.json or manifest.json of swarmvec's results format, an
    optimisation's optimize.json, a `<table>.parts/` or `<table>/point=P/` directory, or a
    results table file with swarmvec's tag. A manifest.json or trials.parquet of another
    tool does not count."""
    p = Path(path).expanduser()
    try:  # named as given (base for out=base/sub), then the absolute ones above
        given = [q for q in p.parents if str(q) != "."] if not p.is_absolute() else []
        chain = [*given, *Path(os.path.abspath(p)).parents]
    except (OSError, ValueError):
        return None
    seen = set()
    for named in chain:
        try:
            d = Path(os.path.realpath(named))  # through symlinks: link/x where link is a run
            if d in seen or not d.is_dir():
                continue
        except (OSError, ValueError):
            continue
        seen.add(d)
        holder = held_by(d)
        if holder is not None:
            return named, "held", holder
        what = _holds_run(d)
        if what is not None:
            return named, what, None
    return None


def held_by(d: Path) -> str | None:
    """The holder, as " (pid N since ...)" ("" if it wrote none), when a live run holds d's
    lock; else None."""
    try:
        fd = os.open(d / LOCK, os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError as e:
            if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                return _holder(fd)
            return None
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def _state_file(d: Path, name: str, fmt: str) -> dict | None:
    """The JSON object in d/name if its "format" begins with `fmt` (swarmvec's), else None."""
    try:
        with open(d / name, encoding="utf-8") as f:
            obj = json.loads(f.read(2**22))
    except (OSError, ValueError):
        return None
    return obj if isinstance(obj, dict) and str(obj.get("format", "")).startswith(fmt) else None


def _holds_run(d: Path) -> str | None:
    """What swarmvec run d holds ("a finished run", "an interrupted run", "a merge", "a
    finished optimisation", ...) or None."""
    kinds = {name: _state_file(d, name, "swarmvec-results") for name in (MANIFEST, RUN_STATE)}
    if kinds[MANIFEST] is not None:
        return "a finished merge" if kinds[MANIFEST].get("kind") == "merged" else "a finished run"
    if kinds[RUN_STATE] is not None:
        merging = kinds[RUN_STATE].get("layout") == "merge"
        return "an interrupted merge" if merging else "an interrupted run"
    state = _state_file(d, OPTIMIZATION, OPTIMIZATION_FORMAT)
    if state is not None:  # its status: running (a live one holds its lock), done, failed, ...
        return "a finished optimisation" if state.get("status") == "done" else "an unfinished optimisation"
    for t in io.TABLES:
        try:
            if (d / f"{t}.parts").is_dir() or any(
                _point_dir(q) for q in (d / t).glob("point=*") if (d / t).is_dir()
            ):
                return "a run's results"
            if (d / f"{t}.parquet").is_file() and _tagged(d / f"{t}.parquet"):
                return "a run's results"
        except OSError:
            continue
    return None


def _point_dir(q: Path) -> bool:
    return q.is_dir() and q.name.split("=", 1)[1].isdigit()


def _tagged(p: Path) -> bool:
    """Whether a Parquet file carries swarmvec's tag (its footer only)."""
    try:
        import pyarrow.parquet as pq

        return b"swarmvec" in (pq.read_schema(p).metadata or {})
    except Exception:  # noqa: BLE001  (not Parquet, unreadable: not ours)
        return False


def refuse_nested(path: Path | str, label: str = "out=") -> None:
    """ConfigError, or OutInUse while a live run holds it, if `path` lies inside another
    run's or merge's directory (enclosing_run), naming that directory."""
    _refuse_nested(Path(path).expanduser(), _Label(path, label))


def _refuse_nested(path: Path, who: _Label) -> None:
    found = enclosing_run(path)
    if found is None:
        return
    d, what, holder = found
    where = shown(d)
    if what == "held":
        raise OutInUse(
            f"{who}: lies inside {where}, which another swarmvec run{holder} "
            f"is writing to; results never go inside another run's directory: give a "
            f"directory outside {where}",
            out=d,
        )
    raise ConfigError(
        f"{who}: lies inside {where}, which holds {what} of swarmvec; results never go "
        f"inside another run's directory (it would no longer read as one): give a "
        f"directory outside {where}"
    )


def exists(p: Path) -> bool:
    """Path.exists that says False where it would raise (a name too long, a loop)."""
    try:
        return p.exists()
    except OSError:
        return False


def _interrupted_run(path: Path) -> bool:
    return exists(path / RUN_STATE) and not exists(path / MANIFEST)


def _claim(path: Path, out: _Label, unique: bool, allow: tuple[str, ...] = ()) -> Target:
    if path.exists() and not path.is_dir() and not unique:
        raise ConfigError(f"{out}: exists and is not a directory; give a directory path")
    for d in path.parents:
        if d.exists() and not d.is_dir():
            raise ConfigError(f"{out}: cannot write there ({d} is a file); give a directory path")
    _refuse_nested(path, out)  # before anything is made
    target = Target(path, "new")
    try:
        _make_parents(path.parent, target.created)
        if unique:
            k = 1
            while True:
                try:
                    os.mkdir(target.path)
                    break
                except FileExistsError:
                    k += 1
                    target.path = path.with_name(f"{path.name}-{k}")
            target.created.append(target.path)
        else:
            try:
                os.mkdir(path)
                target.created.append(path)
            except FileExistsError:
                if not path.is_dir():
                    raise ConfigError(
                        f"{out}: exists and is not a directory; give a directory path"
                    ) from None
        for d in target.created:  # their entries durable before anything goes in them
            io.fsync_dir(d.parent)
        _lock(target, out)
        # again, now that out is made and locked: a run that locked an enclosing directory
        # meanwhile is seen here, or its look into that directory sees out's (see above)
        _refuse_nested(target.path, out)
        target.state = _classify(target.path, out, allow)
        target.ours = True
        _drop_temps(target.path)  # of writes a killed run of ours left
        with tempfile.TemporaryFile(dir=target.path):
            pass
    except BaseException:
        target.discard()
        raise
    return target


def _make_parents(d: Path, created: list[Path]) -> None:
    """mkdir -p, recording each directory this call made (not those another made first)."""
    missing = []
    while not d.exists():
        missing.append(d)
        if d.parent == d:
            break
        d = d.parent
    for m in reversed(missing):
        try:
            os.mkdir(m)
            created.append(m)
        except FileExistsError:
            if not m.is_dir():
                raise


def _lock(target: Target, shown: _Label) -> None:
    lock = target.path / LOCK
    for _ in range(50):
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BaseException as e:
            holder = _holder(fd)
            os.close(fd)
            if isinstance(e, OSError) and e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise OutInUse(
                    f"{shown}: another swarmvec run{holder} is writing to it; "
                    f"wait until it has finished (then the same command resumes it if it "
                    f"was stopped, or says it is finished), or give another {shown.option}",
                    out=target.path,
                ) from None
            raise
        # the holder before us may have unlinked the file after we opened it: then we hold a
        # lock on a file nobody else will see; take the one at the path instead
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        except BaseException:
            os.close(fd)
            raise
        if same:
            target._fd = fd  # ours from here: release() unlinks and closes it
            os.ftruncate(fd, 0)
            os.write(fd, f"pid {os.getpid()} since {time.strftime('%Y-%m-%d %H:%M:%S')}\n".encode())
            return
        os.close(fd)
    raise OSError(errno.EBUSY, "could not take the lock file")


def _holder(fd: int) -> str:
    try:
        text = os.pread(fd, 200, 0).decode(errors="replace").strip()
    except OSError:
        return ""
    return f" ({text})" if text else ""


def _tidy_finished(path: Path) -> None:
    """A run stopped after its manifest was written, before it deleted its parts: the parts
    are its own leftovers (the merged tables are complete), so delete them."""
    try:
        io.read_json(path / MANIFEST)
        io.drop_parts(path)
    except (ResultsError, OSError):
        pass


def _classify(path: Path, shown: _Label, allow: tuple[str, ...] = ()) -> str:
    """What a locked `path` holds: "new" or "partial"; ConfigError for anything else. Every
    entry counts as another's - hidden ones too (.env, .git) - except swarmvec's own lock
    and temporary files, a git placeholder (.gitkeep, .keep) and the names in `allow`."""
    has = lambda name: (path / name).exists()  # noqa: E731
    if has(MANIFEST) or (has("trials.parquet") and not has(RUN_STATE)):
        if has(MANIFEST) and (has(RUN_STATE) or any(has(f"{t}.parts") for t in io.TABLES)):
            _tidy_finished(path)
        raise ConfigError(f"{shown}: already holds results (a finished run); give a new directory")
    if has(RUN_STATE):
        return "partial"
    try:
        foreign = [n for n in os.listdir(path) if n not in (LOCK, *PLACEHOLDERS, *allow) and not _own_temp(n)]
    except OSError as e:
        raise ConfigError(f"{shown}: cannot read it ({e.strerror or e}); give a writable directory") from None
    if foreign:
        # never write results among someone else's files (out=/etc, out=~), nor around
        # another run's directory (out=DIR where DIR/x is a run): named when one is there
        runs = ((n, _run_at(path / n)) for n in sorted(foreign))
        inside = next((f" ({n}/ holds {what})" for n, what in runs if what), "")
        raise ConfigError(
            f"{shown}: exists and holds other files{inside}; give a new or empty "
            f"directory (or the out of an interrupted run, to resume it)"
        )
    return "new"


def _run_at(d: Path) -> str | None:
    """What swarmvec run the directory d holds ("a finished run of swarmvec", "a swarmvec
    run in progress"), or None."""
    try:
        if not d.is_dir() or d.is_symlink():
            return None
    except OSError:
        return None
    if held_by(d) is not None:
        return "a swarmvec run in progress"
    what = _holds_run(d)
    return None if what is None else f"{what} of swarmvec"
