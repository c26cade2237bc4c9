"""Time to compose a grid's configs, per point: config.expand (the defaults list composed
once, each point's overrides applied to a copy) against composing every point on its own
with Hydra's compose() (what expand did before), alternated in one process.

    python experiments/compose_time.py [--points 200] [--reps 5]

Prints the median milliseconds per point of each way and their ratio, with the load average
(figures taken under load are not to be believed; compare the ratio).
"""

from __future__ import annotations

import os
import statistics
import time

from swarmvec import cli, config


def per_point_full(overrides: list[str]) -> float:
    with config._hydra():
        parser = config.OverridesParser.create(
            config_loader=config.GlobalHydra.instance().hydra.config_loader
        )
        axes, _ = config._axes(parser, overrides, False)
        import itertools

        combos = list(itertools.product(*axes.values()))
        t = time.perf_counter()
        for combo in combos:
            config._compose(list(combo))
        return (time.perf_counter() - t) / len(combos)


def per_point_shared(overrides: list[str]) -> float:
    t = time.perf_counter()
    plan = config.expand(overrides)
    return (time.perf_counter() - t) / len(plan.points)


def main() -> None:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=cli.whole(1), default=200)
    ap.add_argument("--reps", type=cli.whole(1), default=5)
    a = ap.parse_args()
    grid = [f"prey_mass=range(1,{a.points + 1})", "recruit=on", "sim.max_steps=1000"]
    config.expand(grid[:1])  # warm: imports, the schema, Hydra's plugins
    full, shared = [], []
    for _ in range(a.reps):
        full.append(per_point_full(grid))
        shared.append(per_point_shared(grid))
    f, s = statistics.median(full) * 1e3, statistics.median(shared) * 1e3
    print(f"load average {os.getloadavg()[0]:.2f}; {a.points} points, median of {a.reps}")
    print(f"each point composed alone: {f:.1f} ms/point")
    print(f"shared composition:        {s:.1f} ms/point  ({f / s:.1f}x faster)")


if __name__ == "__main__":
    main()
