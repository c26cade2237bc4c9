"""A sharded run: a grid's trials as shards - (grid point, trial range) - on Dask workers,
written as they finish into one dataset partitioned by grid point (io: `<table>/point=P/`).

The driver (this module, in the command's process):
 1. takes the grid as composed once by the command (every point's config a plain dict) and
    checks it as one batch would (params; the memory of one shard);
 2. claims out (outdir: the lock, one run per out), runs the canary trial itself, and
    writes run.json (the fingerprint, with the canary's digest; layout "dataset") - or,
    for an interrupted run, checks run.json and scans the shards on disk (io.scan_shards):
    a shard that passes every check of a chunk is kept, any other is deleted;
 3. connects to the cluster (swarmvec.cluster), asks every worker for its canary digest
    and refuses the workers whose digest is not its own;
 4. submits one task per missing shard (shard.Spec: plain data, no Hydra in the workers)
    and writes each shard's tables as they arrive (robots, trajectories, trials last, each
    atomically and durably), so a shard is in out wholly or not at all;
 5. once every shard is in, checks that the dataset holds every (point, trial) once, writes
    config.yaml and manifest.json (last: the run is complete) and deletes run.json.

Only the driver writes into out: the workers send their tables back through Dask, so out
need not be on a file system the workers share, the lock's promise (one run per out) holds
as it does for one process, and a worker that dies or is refused leaves nothing behind.
Faults: a worker that dies mid-shard has its shards run again elsewhere (Dask, up to
distributed.scheduler.allowed-failures times); a shard whose task raises is retried
(RETRIES) and then reported, the shards done stay saved and the same command resumes the
rest; a driver that dies (its local workers exit with it) leaves its shards on disk, and
the same command resumes.
"""

from __future__ import annotations

import math
import shutil
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pyarrow as pa

from . import api, checkpoint, cluster, io, limits, shard, tables
from . import batch as B
from . import fingerprint as F
from . import manifest as M
from .config import ConfigError, Plan
from .errors import ClusterError, OutputError, ResultsError, ShardsFailed
from .errors import shown as short
from .progress import Progress
from .schema import RUN_KEYS

RETRIES = 2  # a shard whose task raises is tried this many more times
# with no shard back for this long, the driver looks for workers that joined (a restarted
# one has a new address) and moves the shards kept to workers that are gone onto them
STUCK_CHECK_S = 5.0
SHARDS_PER_WORKER = 8  # the default shard size aims at this many shards per worker
MAX_SHARD_TRIALS = 256  # ... and at most this many trials in one (memory, load balance)
ORDER = ("robots", "trajectories", "trials")  # the trials file last: the shard's commit


def default_shard_trials(trials: int, n_points: int, workers: int) -> int:
    """Trials per shard: about SHARDS_PER_WORKER shards per worker over the whole grid (the
    last shards then cost little of the run's tail), at most MAX_SHARD_TRIALS."""
    per_point = max(1, math.ceil(SHARDS_PER_WORKER * max(1, workers) / max(1, n_points)))
    return max(1, min(MAX_SHARD_TRIALS, math.ceil(trials / per_point)))


def plan_shards(n_points: int, trials: int, size: int, done: set) -> list[tuple[int, int, int]]:
    """(point, first, end) of the shards that cover every trial not in `done`: runs of
    consecutive missing trials, cut every `size` trials."""
    out = []
    for g in range(n_points):
        missing = [k for k in range(trials) if (g, k) not in done]
        i = 0
        while i < len(missing):
            j = i
            while j + 1 < len(missing) and missing[j + 1] == missing[j] + 1 and j + 1 - i < size:
                j += 1
            out.append((g, missing[i], missing[j] + 1))
            i = j + 1
    return out


def execute(
    plan: Plan,
    settings: dict,
    argv: list[str] | None = None,
    unique_out: bool = False,
    on_shard=None,
    read_back: str = "all",
) -> api.Result:
    """Run `plan` as shards on settings["cluster"] (see the module docstring); the Result
    holds the tables read back from the dataset (read_back="trials": the trials only, as
    the command needs). Without an out, the dataset goes to a temporary directory that is
    deleted once read back. `on_shard(info)` after each shard is written (tests)."""
    api._refuse_fork_after_engine()
    started = datetime.now(timezone.utc)
    t0 = time.perf_counter()
    where = settings["cluster"]
    settings = {**settings, "cluster": where if isinstance(where, str) else "client"}
    cfgs = [p.config for p in plan.points]
    for p in plan.points:  # the configs say what actually ran
        p.config.update({k: settings[k] for k in RUN_KEYS})
    with api.physical(cfgs):
        B.build_params(cfgs)
    record_robots = settings["record"] == "robots"
    names = [t for t in ORDER if t != "robots" or record_robots]
    trials = settings["trials"]
    n_total = trials * len(cfgs)
    ids = np.stack(
        [np.repeat(np.arange(len(cfgs)), trials), np.tile(np.arange(trials), len(cfgs))], axis=1
    ).astype(np.int64)
    grids = [{c: (p.grid[c] if c in p.grid else p.config[c]) for c in plan.columns} for p in plan.points]
    grid_schema = pa.Schema.from_pandas(tables.grid_frame(grids), preserve_index=False)
    canary = shard.Canary(
        F.digest({"config": cfgs[0], "seed": settings["seed"]}),
        cfgs[0],
        grids[0],
        grid_schema,
        settings["seed"],
    )

    temporary = settings["out"] is None
    out_setting = tempfile.mkdtemp(prefix="swarmvec-shards-") if temporary else settings["out"]
    target, settings = api.claim_out(
        plan, settings, out_setting, unique_out and not temporary, n_total, record_out=not temporary
    )
    out, shown = target.path, short(out_setting)
    done_before: set = set()
    rejected: list[str] = []
    cl = None
    complete = False
    try:
        want = shard.canary_digest(canary)  # this machine's numbers: the reference
        api._engine_used()
        fp = api.fingerprint(plan, settings)
        fp["code"]["canary"] = want
        if target.partial:
            checkpoint.check_layout(target, "dataset", shown)
            run_tag, scan = checkpoint.resume(target, fp, shown, names, ids, scan=io.scan_shards, plan=plan)
            done_before, rejected = scan.done, scan.rejected
        else:
            run_tag = checkpoint.start(target, fp, n_total, started, layout="dataset")
        cl = cluster.connect(where, settings["workers"])
        size = settings["shard_trials"] or default_shard_trials(trials, len(cfgs), cl.expected_workers)
        _check_memory(cfgs, size, settings["record"], len(plan.columns))
        todo = plan_shards(len(cfgs), trials, size, done_before)
        specs = [
            shard.Spec(g, a, b, cfgs[g], grids[g], grid_schema, settings["seed"], record_robots)
            for g, a, b in todo
        ]
        runner = _Runner(
            cl, target, run_tag, canary, want, names, n_total, len(done_before), settings["quiet"], on_shard
        )
        with Progress(
            n_total,
            np.array([api.P.build_point(c) for c in cfgs]),
            settings["quiet"],
            already=len(done_before),
            what="running shards",
        ) as bar:
            runner.bar = bar
            runner.verify_workers()
            runner.run(specs)
        if runner.failed:
            raise ShardsFailed(runner.failure_text(shown, n_total), out, io.count_saved(out), n_total)
        trials_df = _read_complete(out, ids, shown, names)
        wall = time.perf_counter() - t0
        man = M.manifest(
            plan, settings, {"trials": trials_df}, argv, started, wall, len(done_before), fp, rejected
        )
        man.update(_manifest_extra(cl, runner, size, len(specs), want, names))
        io.write_text(M.config_yaml(plan, settings), out / io.CONFIG)
        io.write_json(man, out / io.MANIFEST)
        complete = True
        io.unlink(out / io.RUN_STATE)
        io.fsync_dir(out)
    except BaseException as e:
        complete = complete or (out / io.MANIFEST).exists()
        if cl is not None:
            cl.close()
            cl = None
        try:
            if not complete:
                raise api._failure(e, target, shown, None, len(done_before), n_total) from None
            if isinstance(e, KeyboardInterrupt):
                raise api.Interrupted(getattr(e, "signum", 2), n_total, n_total, out, complete=True) from None
            if not isinstance(e, OSError):
                raise
        finally:
            target.release()
            if temporary and not complete:
                shutil.rmtree(out, ignore_errors=True)
    finally:
        if cl is not None:
            cl.close()
    target.release()
    traj = robots = None
    if read_back == "all":
        traj = io.read_results(out, "trajectories")
        robots = io.read_results(out, "robots") if record_robots else None
    res = api.Result(trials_df, traj, robots, man, None if temporary else out, plan)
    if temporary:
        shutil.rmtree(out, ignore_errors=True)
    return res


def _check_memory(cfgs: list[dict], size: int, record: str, n_cols: int) -> None:
    """One shard must fit a worker like one batch fits this machine (the worst point's)."""
    worst = max(cfgs, key=lambda c: limits.estimate([c], size, record, n_cols).peak)
    limits.check([worst], size, record, n_cols)


def _read_complete(out: Path, ids: np.ndarray, shown: str, names: list[str]):
    """The trials table of the finished dataset, checked: every (point, trial) once, and
    every committed shard has its file in every table."""
    trials_df = io.read_results(out, "trials")
    api._check_complete(trials_df, ids, shown)
    keys = set(io.shard_files(out, "trials"))
    for t in names:
        if set(io.shard_files(out, t)) != keys:
            raise ResultsError(
                f"out={shown}: the {t} dataset does not hold the same shards as "
                f"the trials dataset; the shards are corrupt"
            )
    return trials_df


def _manifest_extra(cl, runner, size: int, n_shards: int, want: str, names) -> dict:
    return {
        "layout": "dataset",
        "files": {t: f"{t}/" for t in names},
        "cluster": {
            "kind": cl.kind,
            "describe": cl.describe,
            "workers": runner.reports,
            "refused_workers": runner.refused_text,
            "shard_trials": size,
            "shards_computed": n_shards,
            "shards_redone": runner.redone,
        },
        "canary_digest": want,
    }


class _Runner:
    """Submits the shards, writes each as its result arrives, refuses workers whose canary
    differs, retries and reports failures."""

    def __init__(self, cl, target, run_tag, canary, want, names, total, already, quiet, on_shard):
        self.cl, self.client, self.target, self.run_tag = cl, cl.client, target, run_tag
        self.canary, self.want, self.names = canary, want, names
        self.total, self.done, self.quiet, self.on_shard = total, already, quiet, on_shard
        self.reports: dict[str, dict] = {}
        self.refused: set[str] = set()
        self.refused_text: list[str] = []
        self.allowed: list[str] | None = None  # None: any worker
        self.pinned: dict[str, list[str]] = {}  # a shard's key -> the workers it may run on
        self.failed: list[tuple] = []
        self.redone = 0
        self.bar = None
        self.n_shards = 0
        self.shards_done = 0

    def say(self, msg: str) -> None:
        print(f"swarmvec: {msg}", file=sys.stderr, flush=True)

    def verify_workers(self) -> None:
        """Every worker present now runs the canary; those whose digest differs are refused.
        Batch jobs (slurm, pbs) may wait in their queue: this waits for the first worker."""
        if not cluster.workers_of(self.client):
            if not self.quiet:
                self.say(f"waiting for the first worker ({self.cl.describe})")
            try:
                self.client.wait_for_workers(
                    1, timeout=None if self.cl.kind in ("slurm", "pbs") else cluster.TCP_WAIT_S
                )
            except TimeoutError:
                raise ClusterError(
                    f"the cluster ({self.cl.describe}) has no worker (waited {cluster.TCP_WAIT_S} s)"
                ) from None
        got = self.client.run(shard.probe, self.canary, on_error="return")
        self._check(got)
        if not set(self.reports) - self.refused:
            raise ClusterError(
                f"no worker of the cluster ({self.cl.describe}) computes this "
                f"machine's numbers: {'; '.join(self.refused_text)[:300]}; run the "
                f"command on a node like the workers, or fix their environment"
            )

    def _check(self, got: dict) -> None:
        """The workers' canary reports (client.run of shard.probe): kept, or refused."""
        for addr, rep in sorted(got.items()):
            if isinstance(rep, BaseException):
                self.refuse(addr, f"its canary trial failed ({type(rep).__name__}: {rep})")
                continue
            self.reports[addr] = rep
            if rep["digest"] != self.want:
                self.refuse(
                    addr,
                    f"its canary trial's digest {rep['digest'][:16]}... is not this "
                    f"machine's {self.want[:16]}... (another libm, CPU or library build "
                    f"computes other numbers)",
                )

    def refuse(self, addr: str, why: str) -> None:
        if addr not in self.refused:
            self.refused.add(addr)
            self.refused_text.append(f"{addr}: {why}")
            others = [a for a in cluster.workers_of(self.client) if a not in self.refused]
            where = "run on the other workers" if others else "wait for a worker that computes them"
            self.say(f"refused worker {addr}: {why}; its shards {where}")
            if self.cl.owned:
                try:
                    self.client.retire_workers([addr], close_workers=True)
                except Exception:  # noqa: BLE001  (gone already)
                    pass
        self._keep_off()

    def _keep_off(self) -> None:
        """An external cluster's workers are not ours to close: the run keeps off the refused
        ones by sending its shards to the others, those connected now."""
        good = [a for a in cluster.workers_of(self.client) if a not in self.refused]
        self.allowed = None if self.cl.owned else good

    def submit(self, spec: shard.Spec):
        key = f"swarmvec-{self.run_tag['run_id'][:8]}-{spec.point}-{spec.name}-{self.redone}"
        if self.allowed is not None:
            self.pinned[key] = list(self.allowed)
        return self.client.submit(
            shard.run,
            spec,
            self.canary,
            self.want,
            key=key,
            retries=RETRIES,
            workers=self.allowed,
            allow_other_workers=False,
        )

    def run(self, specs: list[shard.Spec]) -> None:
        from distributed import as_completed

        self.n_shards = len(specs)
        self._show()
        futures = {}
        for spec in specs:
            f = self.submit(spec)
            futures[f.key] = (f, spec)
        queue = as_completed([f for f, _ in futures.values()])
        try:
            while futures:
                batch = queue.next_batch(block=False)
                if not batch:
                    if not self._wait(queue):
                        self._unstick(futures, queue)
                    continue
                for fut in batch:
                    self._one(fut, futures, queue)
        except BaseException:
            self.client.cancel([f for f, _ in futures.values()], force=True)
            raise

    def _result(self, fut):
        """A finished shard's result, or None if it was lost (its worker died before it was
        fetched: Dask would compute it again, on the workers it is kept to, which may be gone)."""
        while True:
            try:
                return fut.result(timeout=STUCK_CHECK_S)
            except TimeoutError:
                if fut.status != "finished":
                    return None  # else still on its way

    def _wait(self, queue) -> bool:
        """Whether a shard came back within STUCK_CHECK_S."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < STUCK_CHECK_S:
            if queue.has_ready():
                return True
            time.sleep(0.05)
        self._show()  # the workers now (the line is redrawn as shards arrive)
        return False

    def _unstick(self, futures: dict, queue) -> None:
        """Shards kept to workers that are all gone (an external cluster with a refused
        worker: a restarted worker has a new address) would wait for ever: the workers that
        joined are checked (their canary), and those shards go to the good ones now."""
        if self.allowed is None:
            return
        now = set(cluster.workers_of(self.client))
        new = sorted(now - set(self.reports) - self.refused)
        if new:
            self._check(self.client.run(shard.probe, self.canary, workers=new, on_error="return"))
        self._keep_off()
        if not self.allowed:
            return
        for key, (fut, spec) in list(futures.items()):
            if fut.status == "pending" and not now & set(self.pinned.get(key, ())):
                futures.pop(key)
                self.pinned.pop(key, None)
                fut.cancel()
                self._again(spec, futures, queue)

    def _again(self, spec: shard.Spec, futures: dict, queue) -> None:
        """Submit `spec` once more (a new key), to the workers allowed now."""
        self.redone += 1
        nf = self.submit(spec)
        futures[nf.key] = (nf, spec)
        queue.add(nf)

    def _one(self, fut, futures: dict, queue) -> None:
        """A shard's future come back: written, resubmitted (its worker refused) or failed."""
        if fut.key not in futures:  # moved by _unstick (cancelled): its new future stands
            return
        _, spec = futures.pop(fut.key)
        self.pinned.pop(fut.key, None)
        if fut.status == "finished":
            res = self._result(fut)
            if res is None:  # its result was lost with its worker: computed again
                fut.cancel()
                self._keep_off()
                self._again(spec, futures, queue)
                return
            self.write(spec, res)
        else:
            exc = fut.exception()
            if isinstance(exc, shard.CanaryMismatch):
                self.refuse(
                    exc.worker,
                    f"its canary trial's digest {exc.got[:16]}... is not this machine's {self.want[:16]}...",
                )
                if self.allowed == []:
                    raise ClusterError(
                        f"every worker of {self.cl.describe} was refused "
                        f"(canary): {'; '.join(self.refused_text)[:300]}"
                    )
                self._again(spec, futures, queue)
            else:
                self.failed.append((spec, exc))
        fut.release()

    def write(self, spec: shard.Spec, res: dict) -> None:
        frames = res["tables"]
        got = frames["trials"].column("trial").to_numpy()
        if not np.array_equal(got, np.arange(spec.first, spec.end)):
            raise ResultsError(
                f"shard {spec.point}/{spec.name}: the worker returned other trials ({len(got)} rows)"
            )
        for name in self.names:
            io.write_shard(
                self.target.path,
                name,
                spec.point,
                spec.name,
                frames[name],
                self.run_tag,
                wrote=self.target.wrote,
            )
        self.done += spec.end - spec.first
        self.shards_done += 1
        self._show()
        if self.on_shard is not None:
            self.on_shard(
                {
                    "chunk": f"{spec.point}/{spec.name}",
                    "new": spec.end - spec.first,
                    "done": self.done,
                    "total": self.total,
                    "worker": res["worker"],
                }
            )

    def _show(self) -> None:
        if self.bar is not None:
            # the workers the run uses: connected and not refused
            n = len(set(cluster.workers_of(self.client)) - self.refused) if self.bar.mode != "off" else 0
            self.bar.update(self.done, f"shards {self.shards_done}/{self.n_shards}, {n} workers")

    def failure_text(self, shown: str, total: int) -> str:
        spec, exc = self.failed[0]
        n = len(self.failed)
        saved = io.count_saved(self.target.path)
        what = f"{type(exc).__name__}: {exc}"
        if type(exc).__name__ == "KilledWorker":
            what = "it killed its worker each time (out of memory? lower shard_trials)"
        return (
            f"out={shown}: {n} shard{'s' if n > 1 else ''} failed on the workers after "
            f"{RETRIES + 1} tries (point {spec.point}, trials {spec.first}-{spec.end - 1}: "
            f"{what[:200]}); {saved} of {total} trials are saved - fix the cause and run the "
            f"same command to resume"
        )


__all__ = ["execute", "plan_shards", "default_shard_trials", "ConfigError", "OutputError"]
