"""Where a sharded run's shards run: a Dask cluster, made from the `cluster=` setting.

  local            a LocalCluster on this machine: `workers` processes (default: one per CPU
                   this process may use), each with one Dask thread and CPUs // workers Numba
                   threads (NUMBA_NUM_THREADS in its environment); spawned, never forked
  tcp://HOST:PORT  a running scheduler (`dask scheduler`, then `dask worker tcp://...` on the
                   nodes); its workers are used as they are and not closed
  slurm, pbs       dask-jobqueue: `workers` batch jobs (default 1); each job runs one worker
                   process per core, one Dask thread and one Numba thread each; the queue,
                   account, cores, memory and walltime come from Dask's configuration
                   (~/.config/dask/jobqueue.yaml, or DASK_JOBQUEUE__SLURM__CORES=... variables)
  a Client         (from Python) used as it is, and left open

One Dask thread per worker: a shard's engine runs its own worker threads (its share of the
CPUs, numba.set_num_threads), so one Dask thread per process fills them; a process per core
runs the shards side by side. Dask's and
dask-jobqueue's imports happen here only (the extra `pip install 'swarmvec[dask]'`).
"""

from __future__ import annotations

import logging
import os
from contextlib import suppress
from dataclasses import dataclass, field
from typing import Callable

from .config import CLUSTER_KINDS
from .errors import ClusterError, ConfigError

LOCAL_DEATH_TIMEOUT_S = 20  # a local worker whose driver died (kill -9) exits after this
TCP_WAIT_S = 60  # a scheduler with no worker after this is an error
_QUIET_LOGGERS = ("distributed", "dask_jobqueue", "tornado")


@dataclass
class Cluster:
    client: object  # distributed.Client
    kind: str  # local | tcp | slurm | pbs | client
    owned: bool  # the workers are this run's (refused ones may be retired)
    describe: str  # what the manifest records
    expected_workers: int  # for the default shard size before workers arrive
    _close: list[Callable] = field(default_factory=list)

    def close(self) -> None:
        """Close what this run opened (never a Client it was given); never raises."""
        for f in reversed(self._close):
            with suppress(Exception):
                f()
        self._close.clear()


def cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _dask():
    try:
        import dask
        import distributed
    except ImportError:
        raise ConfigError(
            "cluster=: needs Dask; install it with pip install 'swarmvec[dask]' "
            "(dask, distributed and dask-jobqueue)"
        ) from None
    return dask, distributed


def quiet_logs() -> None:
    """Dask's log lines (a lost worker, a closed connection) are not the command's output:
    what matters is reported by the run in its own words."""
    for name in _QUIET_LOGGERS:
        logging.getLogger(name).setLevel(logging.ERROR)


def connect(spec, workers: int | None = None) -> Cluster:
    """A Cluster for `spec` (see the module docstring); ClusterError when it cannot be
    reached, ConfigError when Dask is missing or the setting is wrong. The command's own
    SIGINT and SIGTERM handlers stay: a jobqueue cluster put one of its own that turned Ctrl-C
    into a silent exit 0 (SystemExit) while the run waited for its first worker."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return _connect(spec, workers)
    kept = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return _connect(spec, workers)
    finally:
        for s, h in kept.items():
            if h is not None and signal.getsignal(s) is not h:
                signal.signal(s, h)


def _connect(spec, workers: int | None) -> Cluster:
    dask, distributed = _dask()
    quiet_logs()
    if isinstance(spec, distributed.Client):
        n = len(spec.scheduler_info().get("workers", {}))
        return Cluster(spec, "client", False, f"client of {spec.scheduler.address}", max(n, 1))
    if spec == "local":
        return _local(dask, distributed, workers)
    if spec in CLUSTER_KINDS:
        return _jobqueue(dask, distributed, spec, workers)
    return _scheduler(distributed, spec)


def _local(dask, distributed, workers: int | None) -> Cluster:
    n = workers or cpus()
    share = max(1, cpus() // n)
    env = {"NUMBA_NUM_THREADS": str(share), "OMP_NUM_THREADS": str(share)}
    with dask.config.set(
        {"distributed.worker.multiprocessing-method": "spawn", "distributed.worker.daemon": False}
    ):
        try:
            lc = distributed.LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                # the scheduler's HTTP server (health, metrics) starts without a dashboard
                # too, on 8787 unless told: a second run's took another port and warned so
                # on stderr, 4 lines in front of the run's own
                scheduler_kwargs={"dashboard_address": ":0"},
                silence_logs=logging.CRITICAL,
                env=env,
                death_timeout=LOCAL_DEATH_TIMEOUT_S,
            )
        except (OSError, TimeoutError) as e:
            raise ClusterError(f"cluster=local: could not start {n} worker processes ({e})") from None
    client = distributed.Client(lc)
    c = Cluster(
        client,
        "local",
        True,
        f"local: {n} workers x 1 thread, {share} Numba thread{'s' if share > 1 else ''} each",
        n,
    )
    c._close += [lc.close, client.close]
    return c


def _scheduler(distributed, address: str) -> Cluster:
    try:
        # Dask's connect timeout (distributed.comm.timeouts.connect, 30 s unless configured,
        # e.g. DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=5s)
        client = distributed.Client(address)
    except (OSError, TimeoutError) as e:
        raise ClusterError(
            f"cluster={address}: no Dask scheduler answers there ({_short(e)}); "
            f"start one (dask scheduler) or check the address"
        ) from None
    c = Cluster(client, "tcp", False, address, 1)
    c._close.append(client.close)
    try:
        client.wait_for_workers(1, timeout=TCP_WAIT_S)
    except (TimeoutError, OSError):
        c.close()
        raise ClusterError(
            f"cluster={address}: the scheduler has no workers (waited "
            f"{TCP_WAIT_S} s); start some with: dask worker {address} "
            f"--nthreads 1 --nworkers N"
        ) from None
    c.expected_workers = max(1, len(client.scheduler_info().get("workers", {})))
    return c


def _jobqueue(dask, distributed, kind: str, jobs: int | None) -> Cluster:
    try:
        import dask_jobqueue
    except ImportError:
        raise ConfigError(
            f"cluster={kind}: needs dask-jobqueue; install it with pip install 'swarmvec[dask]'"
        ) from None
    cls = {"slurm": dask_jobqueue.SLURMCluster, "pbs": dask_jobqueue.PBSCluster}[kind]
    cores = dask.config.get(f"jobqueue.{kind}.cores", None)
    memory = dask.config.get(f"jobqueue.{kind}.memory", None)
    if not cores or not memory:
        raise ConfigError(
            f"cluster={kind}: dask-jobqueue needs the cores and memory of one job: "
            f"set jobqueue.{kind}.cores and jobqueue.{kind}.memory (and queue, "
            f"account, walltime) in ~/.config/dask/jobqueue.yaml; see the README's "
            f"'From a laptop to a cluster'"
        )
    prologue = list(dask.config.get(f"jobqueue.{kind}.job-script-prologue", None) or [])
    prologue += job_prologue()
    try:
        jc = cls(processes=int(cores), job_script_prologue=prologue)
    except (ValueError, TypeError, OSError) as e:
        raise ConfigError(f"cluster={kind}: dask-jobqueue refused its configuration ({_short(e)})") from None
    jobs = jobs or 1
    jc.scale(jobs=jobs)
    client = distributed.Client(jc)
    c = Cluster(
        client,
        kind,
        True,
        f"{kind}: {jobs} job{'s' if jobs > 1 else ''} x {cores} workers (1 thread each)",
        jobs * int(cores),
    )
    c._close += [jc.close, client.close]
    return c


def job_prologue() -> list[str]:
    """Lines every batch job runs before its workers start: one Numba thread per worker
    process (one per core), and Numba's cache on the node's local disk unless the user
    chose a place (one compile per node; a shared cache directory is safe only per CPU
    type and file system that supports atomic renames)."""
    return [
        "export NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1",
        'export NUMBA_CACHE_DIR="${NUMBA_CACHE_DIR:-${TMPDIR:-/tmp}/numba-cache-$USER}"',
    ]


def workers_of(client) -> dict[str, dict]:
    """address -> the scheduler's record of each worker now connected."""
    return dict(client.scheduler_info(n_workers=-1).get("workers", {}))


def _short(e: BaseException) -> str:
    text = " ".join(str(e).split()) or type(e).__name__
    return text if len(text) <= 160 else text[:157] + "..."
