"""The polygon scenario against the thesis's, paired by trial seed: transport success, its
time, and how far the polygon prey turns (docs/scenarios.md#the-polygon-scenario-measured;
the printed table is experiments/polygon_transport.txt).

    python experiments/polygon_transport.py [--trials 50] [--seed 0]
"""

from __future__ import annotations

import sys

import numpy as np

from swarmvec import batch, cli, config


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=cli.whole(1), default=50)
    ap.add_argument("--seed", type=cli.SEED, default=0)
    a = ap.parse_args(argv)
    plan = config.expand(["scenario=thesis,polygon", "prey_mass=3,4.5"])
    b = batch.make_batch([p.config for p in plan.points], a.trials, a.seed)
    batch.run(b)
    st = b.state
    print(f"{a.trials} trials per point, master seed {a.seed}; success: at the nest within 100 s/kg x mass")
    head = f"{'scenario':9} {'mass':>4} {'success':>9} {'time s median [IQR]':>22}"
    print(head, f"{'|turn| deg median, max':>24}")
    for g, pt in enumerate(plan.points):
        sel = b.point == g
        dt = pt.config["sim"]["dt_s"]
        limit = pt.config["sim"]["time_limit_s_per_kg"] * pt.config["prey_mass"]
        t = np.where(st.transport_step[sel] >= 0, st.transport_step[sel] * dt, np.nan)
        ok = t <= limit
        turn = np.degrees(np.abs(st.prey_th[sel]))
        if ok.any():
            q = np.percentile(t[ok], [25, 50, 75])
            times = f"{q[1]:10.1f} [{q[0]:.1f}, {q[2]:.1f}]"
        else:  # no transport: no time to give
            times = f"{'—':>10} {'':12}"
        print(
            f"{pt.grid['scenario']:9} {pt.config['prey_mass']:4g} {ok.sum():4d}/{sel.sum():<4d}"
            f" {times} {np.median(turn):14.1f}, {turn.max():.1f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
