"""Robot-steps per second of the simple controller (strategy=random_walk): 256 trials x 5
robots x 2000 steps on 1 and 2 threads, the median of 5 repetitions each.

    python experiments/simple_controller_throughput.py [--trials 256] [--steps 2000] [--reps 5]

The engine is compiled (or loaded from Numba's cache) on a 1-trial batch before anything is
timed; each repetition times engine.advance alone on a fresh batch. The random walk never
finds the prey in 20 s, so every trial makes exactly --steps steps (checked).
"""

from __future__ import annotations

import statistics
import sys
import time

from swarmvec import cli


def measure(trials: int, steps: int, reps: int, threads: int) -> list[float]:
    """Robot-steps per second of each of `reps` timed runs on `threads` threads."""
    import numba

    from swarmvec import batch, config
    from swarmvec.engine import advance

    cfg = config.compose_one(["strategy=random_walk", f"sim.max_steps={steps + 1}"])
    numba.set_num_threads(threads)
    b = batch.make_batch([cfg], 1, 0)
    advance(b.params, b.state, b.rec, b.point, b.seeds, 2)  # compile / load outside timing
    rates = []
    for _ in range(reps):
        b = batch.make_batch([cfg], trials, 0)
        n = int(b.state.n_active.sum())
        t0 = time.perf_counter()
        advance(b.params, b.state, b.rec, b.point, b.seeds, steps)
        wall = time.perf_counter() - t0
        if not (b.state.step == steps).all():
            raise RuntimeError(f"a trial stopped before step {steps}: the robot-steps would be miscounted")
        rates.append(n * steps / wall)
    return rates


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=cli.whole(1, 100_000), default=256)
    ap.add_argument("--steps", type=cli.whole(1, 1_000_000), default=2000)
    ap.add_argument("--reps", type=cli.whole(1), default=5)
    a = ap.parse_args(argv)
    import numba

    for th in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
        rates = measure(a.trials, a.steps, a.reps, th)
        print(
            f"random_walk {a.trials}x5, {th} thread(s): median {statistics.median(rates) / 1e6:.2f} M "
            f"robot-steps/s (min {min(rates) / 1e6:.2f}, max {max(rates) / 1e6:.2f})",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
