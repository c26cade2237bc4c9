"""The Python API: expand a grid, run all its trials in one engine batch, return the
tables and (given `out`) write the results directory. `python -m swarmvec.sweep` is a
thin layer over `execute`.

    import swarmvec
    trials, traj = swarmvec.run(["prey_mass=3,4.5", "recruit=on,off"], trials=50, seed=0)
    res = swarmvec.run([...], out="results/x", record="robots")   # res.robots, res.manifest, res.out

Threads: `run` may be called from several threads at once (Hydra's composition is
serialised, the engine is thread-safe; each call's results are those of a call alone).
Processes: use `multiprocessing.get_context("spawn")` (or "forkserver"); a process forked
after the engine has run here cannot run it again with GNU OpenMP, Numba's threading
layer on Linux, so `run` refuses in such a child with a ConfigError that says so. Each
worker runs the engine on all cores: give each `NUMBA_NUM_THREADS=1` (or
numba.set_num_threads(1)) when there are as many workers as cores.
"""

from __future__ import annotations

import errno
import os
import time
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from . import __version__, checkpoint, io, limits, outdir, tables
from . import batch as B
from . import fingerprint as F
from . import manifest as M
from . import params as P
from .config import ConfigError, Plan
from .errors import OutputError, ResultsError
from .errors import shown as short
from .plans import (  # noqa: F401  (re-exported: the API's argument checks)
    _ARGS,
    MAX_GRID_POINTS,
    ComposeProgress,
    Interrupted,
    _arg,
    _check_overrides,
    _whole,
    grid_size,
    plan_of,
    settle,
)
from .progress import Progress
from .schema import PLACEMENT_KEYS, RUN_KEYS


class Result(tuple):
    """Everything a run made. Unpacks as `(trials, trajectories)`, the form
    `trials, traj = swarmvec.run(...)`; also has `.trials`, `.trajectories`, `.robots`
    (None without record=robots), `.manifest` (what manifest.json holds), `.out` (the
    results directory, None without out) and `.plan` (the grid: configs and overrides)."""

    def __new__(
        cls,
        trials: pd.DataFrame,
        trajectories: pd.DataFrame,
        robots: pd.DataFrame | None = None,
        manifest: dict | None = None,
        out: Path | None = None,
        plan: Plan | None = None,
    ):
        self = super().__new__(cls, (trials, trajectories))
        self.robots, self.manifest, self.out, self.plan = robots, manifest or {}, out, plan
        return self

    @property
    def trials(self) -> pd.DataFrame:
        return self[0]

    @property
    def trajectories(self) -> pd.DataFrame:
        return self[1]

    def __reduce__(self):  # pickles whole (multiprocessing returns it)
        return (Result, (self[0], self[1], self.robots, self.manifest, self.out, self.plan))

    def __repr__(self) -> str:
        rob = "None" if self.robots is None else f"{len(self.robots)} rows"
        traj = "not read back" if self[1] is None else f"{len(self[1])} trajectory rows"
        return f"swarmvec.Result({len(self[0])} trials, {traj}, robots={rob}, out={self.out})"


# steps between checkpoints (25 s of a trial): each chunk ends in a wait for both threads and
# a part per table, and 1000 made the default sweep 7 % slower on 2 threads
CHUNK_STEPS = 2500


def run(
    overrides: list[str] | None = None,
    trials: int | None = None,
    seed: int | None = None,
    out: str | os.PathLike | None = None,
    quiet: bool | None = None,
    record: str | None = None,
    chunk_steps: int = CHUNK_STEPS,
    cluster=None,
    workers: int | None = None,
    shard_trials: int | None = None,
) -> Result:
    """Run the grid of `overrides` (Hydra override grammar: `prey_mass=3,4.5` sweeps) and
    return a Result: it unpacks as `(trials, trajectories)` DataFrames and holds the robots
    table, the manifest and the out directory too; write them to `out` when given.

    overrides: a list of strings; trials: per grid point (default 50); seed: master seed
    (default 0); out: results directory (default: write nothing); quiet: no progress bar
    (default True); record: "prey" or "robots" (adds robots.parquet; default "prey");
    chunk_steps: steps between checkpoints (>= 1; default CHUNK_STEPS); cluster: None (one
    process, one batch), "local", "tcp://HOST:PORT", "slurm", "pbs" or a dask.distributed
    Client: the trials run as shards on Dask workers (swarmvec.sharded; out then holds a
    dataset partitioned by grid point); workers, shard_trials: see the command's --help.
    Each run setting may also be given as an override (`trials=10`), but not both ways.
    Raises ConfigError (one line, naming the argument or key) for a bad argument, key, type
    or value, before anything runs; OutInUse when another run holds `out`; OutputError (an
    OSError) when writing `out` fails.
    """
    overrides = _check_overrides(overrides)
    given = {
        "trials": _whole("trials", trials),
        "seed": _whole("seed", seed),
        "out": _arg("out", out),
        "quiet": _arg("quiet", quiet),
        "record": _arg("record", record),
        "cluster": cluster,
        "workers": _whole("workers", workers),
        "shard_trials": _whole("shard_trials", shard_trials),
    }
    chunk_steps = _whole("chunk_steps", chunk_steps)
    plan = plan_of(overrides)
    settings = settle(plan, given, defaults={"quiet": True})
    return execute(plan, settings, chunk_steps=chunk_steps)


# ---- processes: the engine after fork --------------------------------------------------

_ENGINE_PID: int | None = None  # the process that first ran the engine here


def _engine_used() -> None:
    global _ENGINE_PID
    if _ENGINE_PID is None:
        _ENGINE_PID = os.getpid()


def _refuse_fork_after_engine() -> None:
    """GNU OpenMP's thread pool does not survive fork(): a child forked after the engine
    ran hangs or dies in its first parallel region (and multiprocessing's Pool.map with it)."""
    if _ENGINE_PID is None or _ENGINE_PID == os.getpid():
        return
    try:
        import numba

        layer = numba.threading_layer()
    except (ImportError, ValueError):
        return
    if layer != "omp":
        return  # tbb and workqueue survive fork
    try:
        from numba.np.ufunc import omppool

        if getattr(omppool, "openmp_vendor", "GNU") != "GNU":
            return
    except ImportError:
        pass
    raise ConfigError(
        "swarmvec.run: this process was forked (multiprocessing's default 'fork' start method) "
        f"from process {_ENGINE_PID} after that had run the engine, and Numba's GNU OpenMP threads "
        "cannot run in such a child (it would hang); use multiprocessing.get_context('spawn') or "
        "'forkserver', or start the workers before the first run"
    )


# ---- a run ----------------------------------------------------------------------------------


def execute(
    plan: Plan,
    settings: dict,
    argv: list[str] | None = None,
    chunk_steps: int = CHUNK_STEPS,
    unique_out: bool = False,
    on_chunk: Callable[[dict], None] | None = None,
    read_back: str = "all",
    allow_files: tuple[str, ...] = (),
) -> Result:
    """Run every trial of every grid point of `plan` in one batch; write `settings["out"]`
    (with `unique_out`, a base name made unique, see outdir.claim).

    With an out, the run holds an exclusive lock on it throughout (outdir), the trials
    finished in each chunk of `chunk_steps` steps are written at once as part files
    (atomically, durably), and an out that holds an interrupted run of the same config and
    code is resumed: its finished and intact chunks are kept, the rest run, and the merged
    tables equal those of an uninterrupted run. A different config or code there is a
    ConfigError. `on_chunk(info)` is called after each chunk (tests: interruption).
    With settings["cluster"], the run is sharded over Dask workers (sharded.execute; its
    Result holds only the trials with read_back="trials"). With an out, read_back="trials"
    leaves the Result's other tables None (they are in out; the command reads only the
    trials, and converting the trajectories cost it 0.05-0.1 s). `allow_files`: names that
    may be in out besides the run's own (outdir.claim: a Hydra job's log)."""
    chunk_steps = _whole("chunk_steps", chunk_steps)
    if read_back not in ("all", "trials"):
        raise ValueError(f"read_back={read_back!r}: 'all' or 'trials'")
    if settings.get("cluster") is not None:
        from . import sharded

        return sharded.execute(
            plan, settings, argv, unique_out=unique_out, on_shard=on_chunk, read_back=read_back
        )
    _refuse_fork_after_engine()
    started = datetime.now(timezone.utc)
    t0 = time.perf_counter()
    cfgs = [p.config for p in plan.points]
    limits.check(cfgs, settings["trials"], settings["record"], len(plan.columns))
    _record_run(plan, settings)
    n_total = settings["trials"] * len(cfgs)
    ids = np.stack(
        [
            np.repeat(np.arange(len(cfgs)), settings["trials"]),
            np.tile(np.arange(settings["trials"]), len(cfgs)),
        ],
        axis=1,
    ).astype(np.int64)
    record_robots = settings["record"] == "robots"
    names = ["trials", "trajectories"] + (["robots"] if record_robots else [])
    grids = [{c: (p.grid[c] if c in p.grid else p.config[c]) for c in plan.columns} for p in plan.points]
    fp = fingerprint(plan, settings)

    if settings["out"] is None:
        b = _make(cfgs, settings, ids, record_robots)
        _engine_used()
        with Progress(len(b.point), b.params.point, settings["quiet"]) as progress:
            B.run(b, chunk_steps=chunk_steps, progress=_hooked(progress, on_chunk))
        frames = tables.frames(b, grids)
        man = M.manifest(plan, settings, frames, argv, started, time.perf_counter() - t0, 0, fp)
        return Result(frames["trials"], frames["trajectories"], frames.get("robots"), man, None, plan)

    read = names if read_back == "all" else ["trials"]  # the tables the Result holds
    shown = short(settings["out"])
    target, settings = claim_out(plan, settings, settings["out"], unique_out, n_total, allow=allow_files)
    out = target.path
    done_before: set = set()
    rejected: list[str] = []
    writer = None
    complete = False
    try:
        if target.partial:
            checkpoint.check_layout(target, "parts", shown)
            run_tag, scan = checkpoint.resume(target, fp, shown, names, ids, plan=plan)
            done_before, k_next, rejected = scan.done, scan.next_k, scan.rejected
            finished = np.array([(int(g), int(k)) in done_before for g, k in ids], dtype=bool)
            todo = ids[~finished]
        else:
            run_tag, k_next, todo = checkpoint.start(target, fp, n_total, started), 0, ids
        b = _make(cfgs, settings, todo, record_robots)
        writer = checkpoint.ChunkWriter(
            target, b, grids, k_next, len(done_before), n_total, run_tag, names, on_chunk
        )
        _engine_used()
        with Progress(n_total, b.params.point, settings["quiet"], already=len(done_before)) as progress:
            writer.progress = progress
            B.run(b, chunk_steps=chunk_steps, progress=writer)
        writer.close()  # the last chunk's part is written
        b = None  # everything is in the parts now: free the batch before merging
        merged = {
            t: io.merge_sorted(out, t, ["point", "trial"], run_tag, writer.kept[t], frame=t in read)
            for t in names
        }
        writer.kept = None  # the merged tables hold the data now
        _check_complete(merged["trials"], ids, shown)
        man = M.manifest(
            plan, settings, merged, argv, started, time.perf_counter() - t0, len(done_before), fp, rejected
        )
        io.write_text(M.config_yaml(plan, settings), out / io.CONFIG)
        io.write_json(man, out / io.MANIFEST)
        complete = True
        io.drop_parts(out)
        target.release()
    except BaseException as e:
        # the manifest on disk marks a finished run, whatever was cut short after it; its
        # leftover parts are tidied by the next run that claims this out
        complete = complete or outdir.exists(out / io.MANIFEST)
        if writer is not None:
            try:  # the part in flight is saved before the count; its own error is not e
                writer.close()
            except BaseException:
                pass
        try:
            if not complete:
                raise _failure(e, target, shown, writer, len(done_before), n_total) from None
            if isinstance(e, KeyboardInterrupt):
                raise Interrupted(getattr(e, "signum", 2), n_total, n_total, out, complete=True) from None
            if not isinstance(e, OSError):
                raise
        finally:
            target.release()
    return Result(merged["trials"], merged["trajectories"], merged.get("robots"), man, out, plan)


def claim_out(
    plan: Plan,
    settings: dict,
    out: str,
    unique: bool,
    total: int,
    record_out: bool = True,
    allow: tuple[str, ...] = (),
) -> tuple[outdir.Target, dict]:
    """Claim `out` (outdir.claim) and put the path claimed into the settings and every
    point's config (None there without `record_out`: a temporary directory)."""
    target = _claim(out, unique, total, allow)
    settings = {**settings, "out": str(target.path) if record_out else None}
    for p in plan.points:
        p.config["out"] = settings["out"]
    return target, settings


def _claim(out: str, unique: bool, total: int, allow: tuple[str, ...] = ()) -> outdir.Target:
    try:
        return outdir.claim(out, unique=unique, allow=allow)
    except KeyboardInterrupt as e:  # claim has undone what it made
        raise Interrupted(getattr(e, "signum", 2), 0, total, None) from None
    except OSError as e:  # disk full, or an interrupted run's out that cannot be written
        prog = io.run_progress(Path(out).expanduser())
        saved, total = prog or (0, 0)
        raise _io_error(e, short(out), saved, total, kept=prog is not None) from None


def _failure(
    e: BaseException, target: outdir.Target, shown: str, writer, before: int, total: int
) -> BaseException:
    """What to raise for a run stopped by `e`: the saved trials are counted on disk (what a
    resume finds); a run that saved nothing removes what it wrote."""
    fallback = before + (writer.written if writer is not None else 0)
    saved = checkpoint.saved(target.path, fallback) if target.path.is_dir() else 0
    kept = target.partial or saved > 0
    if not kept:
        target.discard()
    if isinstance(e, KeyboardInterrupt):
        return Interrupted(getattr(e, "signum", 2), saved, total, target.path if kept else None)
    if isinstance(e, OSError) and not isinstance(e, OutputError):
        return _io_error(e, shown, saved, total, kept)
    if isinstance(e, ResultsError):
        # a part that was sound when the run started cannot be read while merging
        return OutputError(
            f"out={shown}: {e}; {saved} of {total} trials are saved - run the same "
            f"command again: it checks every part and computes the unreadable "
            f"chunks again",
            errno.EIO,
            target.path,
            saved,
            total,
        )
    return e


_REMEDY = {
    errno.ENOSPC: "free space",
    errno.EDQUOT: "free space (disk quota)",
    errno.EROFS: "make it writable",
    errno.EACCES: "make it writable",
    errno.EPERM: "make it writable",
}


def _io_error(e: OSError, shown: str, saved: int, total: int, kept: bool) -> OutputError:
    # pyarrow's OSErrors carry the errno with a longer text ("error writing bytes to file.
    # detail: [errno 28] ..."): the errno's own words are the clearer line
    what = (os.strerror(e.errno) if e.errno else e.strerror or str(e) or type(e).__name__).lower()
    fix = _REMEDY.get(e.errno, "fix the cause")
    if kept:
        count = f"{saved} of {total} trials are saved" if total else f"{saved} trials are saved"
        msg = f"out={shown}: {what}; {count} - {fix} and run the same command"
    else:
        msg = f"out={shown}: {what}; nothing was saved - {fix} and run the command again"
    return OutputError(msg, e.errno, Path(shown), saved, total)


def _record_run(plan: Plan, settings: dict) -> None:
    """The run settings into every point's config: the configs say what actually ran."""
    for p in plan.points:
        p.config.update({k: settings[k] for k in RUN_KEYS})


def finished_here(plan: Plan, settings: dict) -> tuple[pd.DataFrame, dict] | None:
    """(trials, manifest) of the finished run in settings["out"] when it is this plan's run
    (its manifest's fingerprint is this run's: the same configs, grid, trials, seed, record
    and code), else None. For a -m sweep run again on its out: a job that finished is done,
    and only the others run (a plain run's out that holds results stays refused)."""
    import copy

    out = Path(os.path.expanduser(str(settings["out"])))
    try:
        man = io.read_json(out / io.MANIFEST)
    except (ResultsError, OSError):
        return None
    plan = copy.deepcopy(plan)
    _record_run(plan, settings)  # as execute does before its fingerprint
    if man.get("fingerprint") != F.digest(fingerprint(plan, settings)):
        return None
    try:
        return io.read_table(io.table_path(out, "trials"), "trials"), man
    except (ResultsError, OSError):
        return None


def fingerprint(plan: Plan, settings: dict) -> dict:
    """What must match for an out's interrupted run to be resumed by this one: every
    point's config and grid values, the trials, seed and record, the swarmvec version, and
    the code that makes the numbers (fingerprint.code: engine source, numeric versions).
    Where the run is placed (out, quiet, cluster, workers, shard_trials) is not in it."""
    import json

    fp = {
        "swarmvec": __version__,
        "trials": settings["trials"],
        "seed": settings["seed"],
        "record": settings["record"],
        "grid_columns": plan.columns,
        "points": [
            {"grid": p.grid, "config": {k: v for k, v in p.config.items() if k not in PLACEMENT_KEYS}}
            for p in plan.points
        ],
        "code": F.code(),
    }
    return json.loads(json.dumps(fp, default=str))


def preflight(plan: Plan, settings: dict) -> None:
    """What execute refuses before it writes anything, for each grid point of `plan` as a run
    of its own (a -m job): a batch too big for the memory, parameters the engine cannot take,
    a swarm that does not fit in its start box. Raises a one-line ConfigError."""
    for p in plan.points:
        cfgs = [p.config]
        limits.check(cfgs, settings["trials"], settings["record"], len(plan.columns))
        with physical(cfgs):
            B.check_start(cfgs, settings["trials"], settings["seed"])


def _make(cfgs, settings, ids, record_robots) -> B.Batch:
    with physical(cfgs):
        return B.make_batch(
            cfgs, settings["trials"], settings["seed"], record_robots=record_robots, trial_ids=ids
        )


@contextmanager
def physical(cfgs):
    """Turn a config that cannot be simulated (ParamError, or a value that overflows into a
    non-finite physical parameter) into a one-line ConfigError."""
    try:
        yield
    except P.ParamError as e:
        raise ConfigError(str(e)) from None
    except AssertionError:
        # params.build_point: a value that passed validation overflowed into a non-finite
        # physical parameter (e.g. prey_mass=1e308 x the time limit per kg)
        worst = max(
            ((k, v) for c in cfgs for k, v in _numbers(c)), key=lambda kv: abs(kv[1]), default=("config", 0.0)
        )
        raise ConfigError(
            f"{worst[0]}={worst[1]:g}: gives a non-finite physical parameter "
            f"(overflow); use a realistic magnitude"
        ) from None


def _numbers(d: dict, prefix: str = ""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _numbers(v, f"{prefix}{k}.")
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            yield f"{prefix}{k}", float(v)


def _hooked(progress, on_chunk):
    if on_chunk is None:
        return progress

    def call(b, limit):
        progress(b, limit)
        on_chunk({"step_limit": limit, "done": int(b.state.done.sum()), "chunk": None})

    return call


def _check_complete(trials: pd.DataFrame, ids: np.ndarray, shown: str) -> None:
    got = trials[["point", "trial"]].to_numpy()
    if got.shape != ids.shape or not np.array_equal(got, ids):
        raise io.ResultsError(
            f"out={shown}: the merged trials do not match the grid "
            f"({len(got)} rows for {len(ids)} trials); the parts are corrupt"
        )
