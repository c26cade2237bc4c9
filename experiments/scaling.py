"""Throughput against swarm size (and batch size): the README's scaling table.

    python experiments/scaling.py [--robots 5 50 200 1000] [--trials 16] [--steps 1000]
                                  [--start 3000] [--threads 2] [--reps 3]

The thesis scenario (recruit on, 4.5 kg) with n robots in an arena scaled to fit them at
the density of 50 robots in the thesis's start box: every length of the set-up (arena,
start box, prey and nest positions) times k = max(1, sqrt(n / 50)), the prey's radius
kept (a 1,000-robot arena is 63 x 45 m). Timed from step `start` (untimed before: the
robots have spread, found the prey and crowd round it) for `steps` steps; robot-steps per
second (median of `reps`) and the cost per robot-step, in ns of one core, against 5 robots.
"""

import math
import statistics
import time

import numba

from swarmvec import batch, cli, config
from swarmvec.engine import advance
from swarmvec.errors import ConfigError


def scaled(robots: int) -> list[str]:
    k = max(1.0, math.sqrt(robots / 50))
    f = lambda v: f"{v * k:.4g}"  # noqa: E731
    return [
        f"n_robots={robots}",
        f"arena.width_m={f(14)}",
        f"arena.height_m={f(10)}",
        f"arena.start_x_m=[{f(1)},{f(7)}]",
        f"arena.start_y_m=[{f(1)},{f(5)}]",
        f"prey.x_m={f(11.5)}",
        f"prey.y_m={f(7.5)}",
        f"arena.nest_x_m={f(1.2)}",
        f"arena.nest_y_m={f(1.2)}",
    ]


def measure(trials, robots, steps, start, reps):
    cfg = config.compose_one(
        ["prey_mass=4.5", "recruit=on", f"sim.max_steps={start + steps + 1}", *scaled(robots)]
    )
    rates, cpus = [], []
    for _ in range(reps):
        b = batch.make_batch([cfg], trials, 0)
        advance(b.params, b.state, b.rec, b.point, b.seeds, start)
        t0, c0 = time.perf_counter(), time.process_time()
        advance(b.params, b.state, b.rec, b.point, b.seeds, start + steps)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        made = int((b.state.step - start).sum()) * robots
        rates.append(made / wall)
        cpus.append(cpu / made)
    arena = cfg["arena"]
    return statistics.median(rates), statistics.median(cpus), arena["width_m"], arena["height_m"]


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=cli.whole(1), nargs="+", default=[5, 50, 200, 1000])
    ap.add_argument("--trials", type=cli.whole(1), default=16)
    ap.add_argument("--steps", type=cli.whole(1), default=1000)
    ap.add_argument("--start", type=cli.whole(0), default=3000)
    ap.add_argument("--threads", type=cli.threads(), default=numba.config.NUMBA_NUM_THREADS)
    ap.add_argument("--reps", type=cli.whole(1), default=3)
    a = ap.parse_args(argv)
    try:  # every swarm size's config, before the minutes of timing (n_robots' own limits)
        for n in a.robots:
            config.compose_one(["prey_mass=4.5", "recruit=on", *scaled(n)])
    except ConfigError as e:
        return ap.fail(e)
    numba.set_num_threads(a.threads)
    measure(1, 5, 2, 0, 1)  # compile / load outside the timing
    print(f"{a.trials} trials, {a.threads} threads, steps {a.start}..{a.start + a.steps}, median of {a.reps}")
    print("| robots | arena (m) | M robot-steps/s | ns per robot-step (CPU) | vs 5 robots |")
    print("|---:|---:|---:|---:|---:|")
    base = None
    for n in a.robots:
        rate, cpu, w, h = measure(a.trials, n, a.steps, a.start, a.reps)
        base = base or cpu
        print(f"| {n} | {w:g} x {h:g} | {rate / 1e6:.2f} | {cpu * 1e9:.0f} | {cpu / base:.2f}x |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
