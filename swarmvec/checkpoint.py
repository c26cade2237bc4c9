"""A run with an `out` saves its trials as they finish and can be resumed.

start(target, fp)          run.json: the fingerprint, a new run id, the run's size;
resume(target, fp, ids)    run.json checked against this run (a different config or other
                           code is refused), then every saved chunk checked (io.scan_parts);
ChunkWriter                batch.run's progress callback: the trials finished in each chunk
                           as parts of every table, trials last (its write is the commit).
"""

from __future__ import annotations

import json
import queue
import threading
import uuid
from datetime import datetime
from pathlib import Path

import numpy as np

from . import batch as B
from . import fingerprint as F
from . import interrupts, io, tables
from .errors import ConfigError
from .outdir import Target


def start(
    target: Target,
    fp: dict,
    n_trials: int,
    started: datetime,
    layout: str = "parts",
    extra: dict | None = None,
) -> dict:
    """Write run.json for a new run; return the tag its parts carry. `layout`: "parts"
    (one process: chunks merged into one file per table) or "dataset" (a sharded run)."""
    run = {"run_id": uuid.uuid4().hex, "fingerprint": F.digest(fp)}
    path = target.path / io.RUN_STATE
    target.wrote(path)
    io.write_json(
        {
            "format": io.FORMAT,
            **run,
            "n_trials": n_trials,
            "fingerprint_full": fp,
            "layout": layout,
            **(extra or {}),
            "started_utc": started.isoformat(timespec="seconds"),
        },
        path,
    )
    return run


def check_layout(target: Target, layout: str, shown: str) -> None:
    """ConfigError if the interrupted run in `target` was written in another layout (a
    sharded run resumed without cluster=, a one-process run with it, a merge stopped midway
    given to a sweep, a sweep's run given to a merge), saying which command finishes it.
    `layout`: the caller's ("parts", "dataset": the sweep, `out=`; "merge": `--into`)."""
    try:
        theirs = io.read_json(target.path / io.RUN_STATE).get("layout", "parts")
    except io.ResultsError:
        return  # resume() says what is wrong with it
    if theirs == layout:
        return
    who = f"--into {shown}" if layout == "merge" else f"out={shown}"
    if theirs == "merge":
        raise ConfigError(
            f"{who}: holds an interrupted merge (stopped before its manifest.json); finish "
            f"it by running the same merge again (python -m swarmvec.merge RUN... --into "
            f"{shown}) or give a new directory"
        )
    if layout == "merge":
        kind = "sharded run (cluster=...)" if theirs == "dataset" else "one-process run"
        raise ConfigError(
            f"{who}: holds an interrupted {kind} of python -m swarmvec.sweep, not a merge; "
            f"resume it with the sweep command that started it, or give --into a new directory"
        )
    if theirs == "dataset":
        raise ConfigError(
            f"{who}: holds an interrupted sharded run (cluster=...); resume it "
            f"with cluster= (local, tcp://HOST:PORT, slurm or pbs: any cluster gives "
            f"the same numbers) or give a new directory"
        )
    raise ConfigError(
        f"{who}: holds an interrupted one-process run; resume it without cluster= or give a new directory"
    )


def resume(
    target: Target,
    fp: dict,
    shown: str,
    tables_: list[str],
    ids: np.ndarray,
    scan=io.scan_parts,
    plan=None,
) -> tuple[dict, io.Scan]:
    """The tag of the interrupted run in `target` and what its parts (`scan`: or shards,
    io.scan_shards) hold; ConfigError if it is not this run (another config, other code,
    an unreadable run.json). With the run's `plan` (config.Plan), a run of the same grid in
    another order is said so, with the order that resumes it (grid_order)."""
    out = target.path
    try:
        prev = io.read_json(out / io.RUN_STATE)
    except io.ResultsError as e:
        raise ConfigError(
            f"out={shown}: holds an interrupted run whose run.json is unreadable ({e}); give a new directory"
        ) from None
    if prev.get("format") != io.FORMAT:
        raise ConfigError(
            f"out={shown}: holds an interrupted run of another results format; give a new directory"
        )
    theirs = prev.get("fingerprint_full") or prev.get("fingerprint") or {}
    if not isinstance(theirs, dict):
        theirs = {}
    mine = {k: v for k, v in fp.items() if k != "code"}
    other = {k: v for k, v in theirs.items() if k != "code"}
    if mine != other:
        order = grid_order(plan, mine, other) if plan is not None else None
        if order is not None:
            raise ConfigError(
                f"out={shown}: holds an interrupted run of the same grid in another order: the "
                f"points are numbered in the order given; give a new directory, or resume with {order}"
            )
        where = first_difference(mine, other)
        raise ConfigError(
            f"out={shown}: holds an interrupted run of a different config (it "
            f"differs in {where}); resume it with the same settings or give a new "
            f"directory"
        )
    if fp.get("code") != theirs.get("code"):
        where = first_difference(fp.get("code") or {}, theirs.get("code") or {})
        raise ConfigError(
            f"out={shown}: holds an interrupted run made by other code (it differs in "
            f"{where}); the trials of two versions are never mixed: give a new "
            f"directory, or finish that run with the code that started it"
        )
    run = {"run_id": prev.get("run_id"), "fingerprint": F.digest(fp)}
    if not isinstance(run["run_id"], str):
        raise ConfigError(
            f"out={shown}: holds an interrupted run without a run id (an older "
            f"swarmvec's); give a new directory"
        )
    valid = set(zip(ids[:, 0].tolist(), ids[:, 1].tolist()))
    return run, scan(out, tables_, run, valid)


def grid_order(plan, mine: dict, theirs: dict) -> str | None:
    """When an interrupted run's fingerprint `theirs` is this run's, `mine` (both without
    the code), with the same grid points numbered in another order (the grid keys, or a
    key's values, given in another order): the grid overrides in the order that numbers
    them as that run did, from this run's `plan` (the user's own override of a key whose
    values are in that order, else the key's values as this run spelled them); else None."""
    import itertools
    import shlex

    from .config import ALWAYS_COLUMNS, _parse_key, _value_of

    def rest(fp: dict) -> dict:
        return {k: v for k, v in fp.items() if k not in ("grid_columns", "points")}

    def axes(fp: dict):
        """[(key, its values)], the slowest key first, when the points are their product
        (Hydra's sweeper numbers them so, in the order of the keys given), else None."""
        grids = [p["grid"] for p in fp["points"]]
        found = {k: [] for k in grids[0]}
        for g in grids:
            for k, values in found.items():
                if g.get(k) not in values:
                    values.append(g.get(k))
        # a key's stride: the first point where its value changes
        stride = {k: next((i for i, g in enumerate(grids) if g.get(k) != grids[0][k]), 0) for k in found}
        keys = sorted(found, key=lambda k: -stride[k])
        product = [dict(zip(keys, c)) for c in itertools.product(*(found[k] for k in keys))]
        return [(k, found[k]) for k in keys] if product == grids else None

    try:
        canon = [sorted(json.dumps(p, sort_keys=True) for p in fp["points"]) for fp in (mine, theirs)]
        if rest(mine) != rest(theirs) or canon[0] != canon[1] or not mine["points"]:
            return None
        order, ours = axes(theirs), dict(axes(mine) or [])
        # the grid columns of a run given the keys in that order: that run's too
        if order is None or theirs["grid_columns"] != list(ALWAYS_COLUMNS) + [
            k for k, _ in order if k not in ALWAYS_COLUMNS
        ]:
            return None
    except (KeyError, TypeError, AttributeError, IndexError):  # a run.json of another shape
        return None
    items = []
    for key, values in order:
        given = [o for o in plan.overrides if _parse_key(o) == key]
        if given and ours.get(key) == values:
            items.append(given[-1])
            continue
        at = [next(i for i, p in enumerate(mine["points"]) if p["grid"][key] == v) for v in values]
        spelled = [_value_of(key, plan.points[i].overrides) for i in at]
        if None in spelled:
            return None
        head = given[-1].partition("=")[0] if given else key
        items.append(f"{head}={','.join(spelled)}")
    return " ".join(shlex.quote(o) for o in items)


def first_difference(a, b, path: str = "") -> str:
    """Where two JSON-like values first differ, with both values (b there, a now)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b or a[k] != b[k]:
                if k in a and k in b:
                    return first_difference(a[k], b[k], f"{path}.{k}" if path else str(k))
                return f"{path}.{k}" if path else str(k)
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            if x != y:
                return first_difference(x, y, f"{path}[{i}]")
    return f"{path} ({_short(b)} there, {_short(a)} now)"


def _short(v) -> str:
    t = json.dumps(v, default=str)
    return t if len(t) <= 40 else t[:37] + "..."


def subset(b: B.Batch, idx: np.ndarray) -> B.Batch:
    """The trials `idx` of a batch as a batch of their own (for their tables)."""
    from . import state as S

    return B.Batch(
        b.params,
        b.point[idx],
        b.trial[idx],
        b.seeds[idx],
        S.State(*(a[idx] for a in b.state)),
        S.Records(*(a[idx] for a in b.rec)),
        b.strategies,
    )


PARTS_THREAD = "swarmvec-parts"  # the name of ChunkWriter's writer thread
KEEP_MAX_BYTES = 256 * 2**20  # parts held in memory for the merge, at most (then read back)


class ChunkWriter:
    """batch.run's progress callback with an out: after each chunk, the trials finished in
    it as part k of every table (trials last: a trial is saved once its trials part is).
    It keeps the parts it wrote in memory (`kept`, up to KEEP_MAX_BYTES in all), so that
    the merge does not read them back.

    The parts are written on a thread of their own while the engine runs the next chunk:
    written between chunks they held the engine up for about a sixth of the default sweep's
    wall time on two threads. The chunk's trials are copied out first (`subset`), so the
    thread never reads the batch the engine writes. One write is in flight at most: the
    next chunk's call waits for the last one and raises its error, if any, in the calling
    thread. `close()` waits for it and ends the thread (batch.run's caller calls it before
    the merge and on any exception, so an interrupted run still saves every chunk it
    finished, and no part is written after the run has counted its parts and let go of
    its out). Starting the thread, handing it a part and closing it run with Ctrl-C and
    SIGTERM held off (interrupts.held), so a signal cannot leave a part handed over but
    not waited for. With `on_chunk` (tests, the API) each chunk's part is written before
    `on_chunk` sees it."""

    def __init__(
        self,
        target: Target,
        b: B.Batch,
        grids,
        k: int,
        already: int,
        total: int,
        run: dict,
        tables_: list[str],
        on_chunk=None,
    ):
        self.target, self.out, self.grids, self.k = target, target.path, grids, k
        self.already, self.total, self.run, self.on_chunk = already, total, run, on_chunk
        self.order = [t for t in ("robots", "trajectories", "trials") if t in tables_]
        self.saved = np.zeros(len(b.point), dtype=bool)
        self.written = 0
        self.progress = None
        self.kept = {name: {} for name in self.order}
        self.kept_bytes = 0
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        self._idle = threading.Event()
        self._idle.set()
        self._error: BaseException | None = None
        # a daemon: should a caller ever skip close(), the process can still exit
        self._thread = threading.Thread(target=self._loop, name=PARTS_THREAD, daemon=True)
        with interrupts.held():
            self._thread.start()

    def _dir(self, table: str) -> None:
        d = io.parts_dir(self.out, table)
        if not d.is_dir():
            self.target.wrote(d)
            io.mkdir(d)

    def _loop(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                return
            try:
                self._write(*job)
            except BaseException as e:  # raised in the calling thread by wait()
                self._error = e
            finally:
                self._idle.set()

    def _write(self, sub: B.Batch, k: int) -> None:
        frames = tables.frames(sub, self.grids)
        for name in self.order:
            self._dir(name)
            self.target.wrote(io.parts_dir(self.out, name) / f"part-{k:06d}.parquet")
            io.write_part(self.out, name, k, frames[name], self.run, self.kept[name])
            # counted as Arrow holds it; beyond the cap the merge reads the part back
            size = self.kept[name][k].nbytes
            if self.kept_bytes + size <= KEEP_MAX_BYTES:
                self.kept_bytes += size
            else:
                del self.kept[name][k]
        self.written += len(sub.point)

    def wait(self) -> None:
        """Wait for the part in flight; raise its error here (once)."""
        self._idle.wait()
        err, self._error = self._error, None
        if err is not None:
            raise err

    def close(self) -> None:
        """Wait for the part in flight and end the thread; the part's error, if any, is
        raised here. Idempotent."""
        with interrupts.held():
            self._idle.wait()
            if self._thread.is_alive():
                self._jobs.put(None)
                self._thread.join()
        self.wait()

    def __call__(self, b: B.Batch, limit: int) -> None:
        self.wait()
        new = np.flatnonzero(b.state.done & ~self.saved)
        if len(new):
            sub = subset(b, new)
            with interrupts.held():  # handed over and counted as in flight, or neither
                self._idle.clear()
                self._jobs.put((sub, self.k))
                self.saved[new] = True
                self.k += 1
        if self.progress is not None:
            self.progress(b, limit)
        if self.on_chunk is not None:
            self.wait()
            self.on_chunk(
                {
                    "step_limit": limit,
                    "chunk": self.k - 1 if len(new) else None,
                    "new": len(new),
                    "done": self.already + self.written,
                    "total": self.total,
                }
            )


def saved(out: Path, fallback: int) -> int:
    """Trials saved in `out`'s parts (what a resume would find), or `fallback`."""
    try:
        return io.count_saved(out)
    except OSError:
        return fallback
