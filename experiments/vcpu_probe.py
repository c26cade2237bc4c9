"""What two threads can gain on this machine: small kernels two at a time, and the engine
alone, beside each kernel, beside a second copy of itself in another process, and as two
threads of one process (README, Speed).

    python experiments/vcpu_probe.py [--trials 12] [--reps 3]

Kernels (each without the GIL, timed alone and as two copies on two threads at once; the
figure is 2 x alone / both, 2.0 = no interference):
  latency   the bench's reference kernel: one dependent chain of arithmetic
  integer   independent integer work each iteration (vectorised by LLVM)
  chase     dependent random reads over 16 MiB (waits on memory)
The engine: the default sweep's four grid points at `--trials` each, 1 thread, timed alone
and then (alternating with fresh "alone" runs) beside each kernel running on another thread,
beside a copy of the same run in a second process, and as two threads on twice the work.
Slower beside a kernel that barely uses a core: the two virtual CPUs share a physical
core's resources (lscpu inside a VM shows only the VM's topology), and two threads then
gain at most 2 / (the slowdown beside). Slower as two threads than as two processes: the
threads share memory that both write (false sharing: engine._private, README "Speed").
The host's state changes within minutes: run it beside `bench job`, not from memory.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from datetime import datetime

import numba
import numpy as np
from numba import njit

from swarmvec import batch, cli, config
from swarmvec.bench import _reference_kernel
from swarmvec.bench_job import alternate, at_once, run_beside

GRID = [(m, r) for m in (3, 4.5) for r in ("on", "off")]
CHASE_N = 1 << 21  # 16 MiB of int64


# not cached: a script loaded by path (the test's importlib) gets cache entries whose
# environment names a module '<dynamic>', which the next load cannot import
@njit(nogil=True)
def _integer(n):
    s = 0
    for i in range(n):
        s += (i * 2654435761) ^ (i >> 3)
    return s


@njit(nogil=True)
def _chase(n, a):
    m = a.shape[0] - 1
    j = 0
    s = 0
    for i in range(n):
        j = (a[j] + i) & m
        s += j
    return s


_TABLE = np.random.default_rng(1).integers(0, CHASE_N, CHASE_N).astype(np.int64)
# (callable, arguments of a ~0.4 s run, arguments of a ~10 ms run: the load's unit)
KERNELS = {
    "latency": (_reference_kernel, (10_000_000,), (300_000,)),
    "integer": (_integer, (2_000_000_000,), (50_000_000,)),
    "chase": (_chase, (3_000_000, _TABLE), (80_000, _TABLE)),
}


def _configs():
    return [config.compose_one([f"prey_mass={m}", f"recruit={r}"]) for m, r in GRID]


def _engine(cfgs, trials: int, copies: int = 1) -> float:
    """Wall time of batch.run over `copies` x the grid's trials (one batch)."""
    ids = np.array([(g, k) for g in range(len(cfgs)) for k in range(trials)] * copies, np.int64)
    b = batch.make_batch(cfgs, trials, 0, trial_ids=ids)
    t0 = time.perf_counter()
    batch.run(b)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--trials", type=cli.whole(1), default=12, help="trials per grid point of the engine's runs"
    )
    ap.add_argument("--reps", type=cli.whole(1), default=3)
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)  # a child: one timed run
    a = ap.parse_args(argv)
    numba.set_num_threads(1)
    cfgs = _configs()
    _engine(cfgs, 1)  # compiled or loaded
    if a.one:
        print(f"{_engine(cfgs, a.trials):.4f}")
        return 0
    for f, _args, unit in KERNELS.values():
        f(*unit)
    print(f"# python experiments/vcpu_probe.py --trials {a.trials} --reps {a.reps}")
    print(f"# {datetime.now().isoformat(timespec='minutes')}; medians of {a.reps}; 2.0x = no interference")
    print("kernels, two copies at once / one:")
    for name, (f, args, _) in KERNELS.items():
        r = [2 * at_once(f, args, 1) / at_once(f, args, 2) for _ in range(a.reps)]
        print(f"  {name:8s} {statistics.median(r):.2f}x  ({', '.join(f'{x:.2f}' for x in r)})")
    print(f"the engine, 1 thread, default grid x {a.trials} trials (against 'alone' runs beside):")
    run = lambda: _engine(cfgs, a.trials)  # noqa: E731
    cmd = [sys.executable, __file__, "--one", f"--trials={a.trials}"]

    def procs() -> float:
        ps = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) for _ in range(2)]
        return max(float(p.communicate()[0].split()[-1]) for p in ps)

    cases = {f"beside {k}": (lambda f=f, u=u: run_beside(run, f, u)) for k, (f, _, u) in KERNELS.items()}
    cases["two processes"] = procs
    cases["two threads, 2x work"] = lambda: _two_threads(cfgs, a.trials)
    alone_all = []
    for label, case in cases.items():
        alone, other = alternate(run, case, a.reps)
        alone_all += alone
        slow = [o / al for o, al in zip(other, alone)]
        print(
            f"  {label:22s} {statistics.median(other):6.2f} s against {statistics.median(alone):.2f} s "
            f"alone: {statistics.median(slow):.2f}x slower ({', '.join(f'{x:.2f}' for x in slow)})"
        )
    print(f"  (alone: {min(alone_all):.2f}-{max(alone_all):.2f} s over the session)")
    return 0


def _two_threads(cfgs, trials: int) -> float:
    numba.set_num_threads(2)
    try:
        return _engine(cfgs, trials, copies=2)
    finally:
        numba.set_num_threads(1)


if __name__ == "__main__":
    sys.exit(main())
