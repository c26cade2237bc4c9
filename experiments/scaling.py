"""Throughput against batch size and swarm size: the README's scaling table.

    python experiments/scaling.py [--trials 1 16 256 1024 4096] [--robots 5 20 50]
                                  [--steps 1000] [--start 3000] [--threads 2]

Robot-steps per second (median of 3) of the thesis scenario (recruit on, 3 kg), timed
from step `start` (untimed before: robots have spread and reached the prey) for `steps`.
"""
import argparse
import statistics
import time

import numba

from swarmvec import batch, config
from swarmvec.engine import advance


def measure(trials, robots, steps, start, reps=3):
    cfg = config.compose_one(["prey_mass=4.5", "recruit=on", f"n_robots={robots}",
                              f"sim.max_steps={start + steps + 1}"])
    rates = []
    for _ in range(reps):
        b = batch.make_batch([cfg], trials, 0)
        advance(b.params, b.state, b.rec, b.point, b.seeds, start)
        t0 = time.perf_counter()
        advance(b.params, b.state, b.rec, b.point, b.seeds, start + steps)
        wall = time.perf_counter() - t0
        made = int((b.state.step - start).sum())
        rates.append(made * robots / wall)
    return statistics.median(rates)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, nargs="+", default=[1, 16, 256, 1024, 4096])
    ap.add_argument("--robots", type=int, nargs="+", default=[5, 20, 50])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--start", type=int, default=3000)
    ap.add_argument("--threads", type=int, default=numba.config.NUMBA_NUM_THREADS)
    a = ap.parse_args()
    numba.set_num_threads(a.threads)
    measure(1, 5, 2, 0, reps=1)    # compile outside the timing
    print(f"robot-steps/s (millions), {a.threads} threads, steps {a.start}..{a.start + a.steps}")
    print("| trials | " + " | ".join(f"{r} robots" for r in a.robots) + " |")
    print("|---:|" + "---:|" * len(a.robots))
    for t in a.trials:
        row = [f"{measure(t, r, a.steps, a.start) / 1e6:.2f}" for r in a.robots]
        print(f"| {t} | " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main()
