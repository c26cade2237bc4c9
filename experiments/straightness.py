"""Straight paths against path length: how the transport behaviour's levers trade them.

    python experiments/straightness.py [--seed 2001] [--trials 50] [--out DIR]
    python experiments/straightness.py --out experiments/studies/straightness   # the committed study

The thesis reports both a path efficiency of 1.16-1.19 (Table 4.3: the prey travels 1.8-2.2 m
more than the 11.27 m straight distance) and "almost straight" paths (Fig. 4.1). This study
moves one behaviour constant at a time away from the calibrated value, in each direction that
straightens the path (conf/controller/thesis.yaml: alpha_behind_deg, alpha_realign_deg,
slide_gain) and two of them together, and records per prey mass (both strategies pooled):
success, mean transport time, mean path efficiency, the median of each trial's largest distance
from the start-nest line, the share of trials whose prey touches a wall, and the share of the
transport the prey spends stopped (Fig. 4.2). Writes DIR/straightness.txt, DIR/straightness.csv
and DIR/straightness.png (default DIR: results/straightness, as the study scripts' results/NAME;
the committed study, experiments/studies/straightness, only when --out names it).

Why the two pull apart: a path that bows once, smoothly (a parabola of height h over the straight
line of length L), is L + 8 h^2 / (3 L) long to first order, so h = 1 m gives an efficiency of
1.021 (L = 11.27 m), and the thesis's 1.16-1.19 needs h of 2.9-3.3 m, or a path that turns
sharply, zig-zags, or goes back and forth near the nest. The table's "wiggle" measures the last
two on a small scale: the path summed every step less the path through the trajectory's 0.1 s
samples, per trial.
The seed is a tuning seed (never one of the fidelity report's 101-110).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import swarmvec
from swarmvec import cli, io
from swarmvec.errors import ConfigError, ResultsError

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fidelity import EFFICIENCY, LINE_DEV_MAX_M, WALL_SHARE_MAX, parabola_length, stop_and_go  # noqa: E402

STRAIGHT_M = 11.27  # the thesis's start-to-nest distance less the 0.8 m arrival radius
THESIS_EFF = {3.0: (1.159, 1.167), 4.5: (1.186, 1.191)}  # Table 4.3, with / without recruitment

# (label, overrides): the calibrated constants first, then one lever at a time
SETTINGS = [
    ("calibrated", []),
    ("realign 70", ["controller.transport.alpha_realign_deg=70"]),
    ("realign 60", ["controller.transport.alpha_realign_deg=60"]),
    ("realign 45", ["controller.transport.alpha_realign_deg=45"]),
    ("behind 40", ["controller.prepare.alpha_behind_deg=40"]),
    ("behind 30", ["controller.prepare.alpha_behind_deg=30"]),
    ("behind 20", ["controller.prepare.alpha_behind_deg=20"]),
    ("slide 0.03", ["controller.transport.slide_gain=0.03"]),
    ("slide 0.1", ["controller.transport.slide_gain=0.1", "controller.transport.slide_max_deg=60"]),
    ("slide 0.3", ["controller.transport.slide_gain=0.3", "controller.transport.slide_max_deg=60"]),
    (
        "behind 40 + slide 0.1",
        [
            "controller.prepare.alpha_behind_deg=40",
            "controller.transport.slide_gain=0.1",
            "controller.transport.slide_max_deg=60",
        ],
    ),
]


def parabolic_bow(h: float, L: float = STRAIGHT_M) -> float:
    """The efficiency of a path that bows once as a parabola of height h over a straight line
    of length L: its arc length (fidelity.parabola_length) over L."""
    return parabola_length(h, L) / L


def measure(label: str, overrides: list[str], trials: int, seed: int) -> list[dict]:
    tr, tj = swarmvec.run(
        ["prey_mass=3,4.5", "recruit=on,off", *overrides], trials=trials, seed=seed, quiet=True
    )
    tr["seed_master"] = seed
    tj = tj[["point", "trial", "t_s", "prey_x", "prey_y", "prey_speed"]].copy()
    tj["seed_master"] = seed
    sg = stop_and_go(tj, tr)
    # the path through the 0.1 s samples, to compare with the path summed every step
    seg = np.hypot(tj.groupby(["point", "trial"]).prey_x.diff(), tj.groupby(["point", "trial"]).prey_y.diff())
    sampled = seg.groupby([tj.point, tj.trial]).sum().rename("sampled_m").reset_index()
    tr = tr.merge(sampled, on=["point", "trial"], how="left")
    rows = []
    for m, g in tr.groupby("prey_mass"):
        ok = g[g.success]
        st = sg[sg.prey_mass == m]
        rows.append(
            {
                "setting": label,
                "overrides": " ".join(overrides),
                "prey_mass": float(m),
                "trials": len(g),
                "success": float(g.success.mean()),
                "time_s": float(ok.transport_time_s.mean()),
                "efficiency": float(ok.path_efficiency.mean()),
                "line_dev_median_m": float(ok.line_dev_max_m.median()),
                "wall_share": float(ok.wall_touched.mean()),
                "wiggle_mm": float((ok.path_length_m - ok.sampled_m).mean() * 1000.0),
                "stopped_share": float(st.stopped_share.median()) if len(st) else math.nan,
            }
        )
    return rows


def table(df: pd.DataFrame, trials: int, seed: int, out: Path) -> str:
    lines = [
        f"# python experiments/straightness.py --seed {seed} --trials {trials} --out {out}",
        f"# {trials} trials per grid point, both strategies pooled per prey mass; time, efficiency, "
        "line distance, wall share and stopped share over the successful trials",
        f"# aim (issue 9, thesis Fig. 4.1): wall share < {WALL_SHARE_MAX:.0%}, median line distance "
        f"< {LINE_DEV_MAX_M:g} m; thesis efficiency 3 kg {THESIS_EFF[3.0][0]}-{THESIS_EFF[3.0][1]}, "
        f"4.5 kg {THESIS_EFF[4.5][0]}-{THESIS_EFF[4.5][1]}; band {EFFICIENCY[0]}-{EFFICIENCY[1]}",
        f"# a parabolic bow 1 m from the line has efficiency {parabolic_bow(1.0):.3f}; "
        f"2 m: {parabolic_bow(2.0):.3f}; 2.5 m: {parabolic_bow(2.5):.3f}",
        "",
        f"{'setting':24s} {'kg':>4s} {'success':>8s} {'time s':>7s} {'eff':>6s} {'dev m':>6s} "
        f"{'wall':>5s} {'stopped':>8s} {'wiggle':>7s}  both aims  eff in band",
    ]
    for _, r in df.iterrows():
        straight = r.wall_share < WALL_SHARE_MAX and r.line_dev_median_m < LINE_DEV_MAX_M
        band = EFFICIENCY[0] <= r.efficiency <= EFFICIENCY[1]
        lines.append(
            f"{r.setting:24s} {r.prey_mass:4g} {r.success:8.2f} {r.time_s:7.1f} {r.efficiency:6.3f} "
            f"{r.line_dev_median_m:6.2f} {r.wall_share:5.2f} {r.stopped_share:8.2f} {r.wiggle_mm:5.1f}mm  "
            f"{'yes' if straight else 'no':9s}  {'yes' if band else 'no'}"
        )
    both = df[
        (df.wall_share < WALL_SHARE_MAX)
        & (df.line_dev_median_m < LINE_DEV_MAX_M)
        & (df.efficiency >= EFFICIENCY[0])
    ]
    lines += [
        "",
        f"settings x masses with straight paths and efficiency >= {EFFICIENCY[0]}: {len(both)} of {len(df)}",
    ]
    return "\n".join(lines)


def figure(df: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    h = np.linspace(0.0, 3.0, 61)
    for ax, m in zip(axes, (3.0, 4.5)):
        d = df[df.prey_mass == m]
        ax.plot(h, [parabolic_bow(x) for x in h], color="0.6", lw=1, label="a parabolic bow")
        ax.axhspan(*THESIS_EFF[m], color="tab:orange", alpha=0.35, label="thesis, Table 4.3")
        ax.axhspan(*EFFICIENCY, color="tab:orange", alpha=0.08, label="acceptance band")
        ax.axvline(LINE_DEV_MAX_M, color="k", ls=":", lw=1, label="straight-path aim")
        sc = ax.scatter(
            d.line_dev_median_m, d.efficiency, c=d.wall_share, cmap="viridis", vmin=0, vmax=1, zorder=3
        )
        # numbers, not names, beside the points (the names overlap); the key is below
        for _, r in d.iterrows():
            k = [lab for lab, _ in SETTINGS].index(r.setting) + 1
            ax.annotate(
                str(k),
                (r.line_dev_median_m, r.efficiency),
                fontsize=7,
                xytext=(4, 1),
                textcoords="offset points",
            )
        ax.set_title(f"{m:g} kg prey")
        ax.set_xlabel("median largest distance from the start-nest line (m)")
        ax.set_xlim(0, 3)
    axes[0].set_ylabel("mean path efficiency")
    axes[0].legend(fontsize=7, loc="upper left")
    fig.colorbar(sc, ax=axes, label="share of trials touching a wall")
    key = ";  ".join(f"{k} {lab}" for k, (lab, _) in enumerate(SETTINGS, 1))
    fig.text(0.06, -0.04, key, fontsize=7, wrap=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=cli.SEED, default=2001)
    ap.add_argument("--trials", type=cli.whole(1), default=50)
    ap.add_argument(
        "--out",
        type=Path,
        default=Path("results") / "straightness",
        help="default: results/straightness; the committed study: --out experiments/studies/straightness",
    )
    a = ap.parse_args(argv)
    try:  # a directory the tables and the figure can go in, before the runs
        cli.check_dest(a.out, f"--out {a.out}")
    except ResultsError as e:
        return ap.fail(e)
    rows = []
    for label, ov in SETTINGS:
        t0 = time.time()
        try:
            rows += measure(label, ov, a.trials, a.seed)
        except ConfigError as e:  # what the simulator refuses (--trials too many for memory)
            return ap.fail(e)
        print(f"# {label}: {time.time() - t0:.0f} s", file=sys.stderr, flush=True)
    df = pd.DataFrame(rows)
    a.out.mkdir(parents=True, exist_ok=True)
    text = table(df, a.trials, a.seed, a.out)
    io.write_text(text + "\n", a.out / "straightness.txt")
    df.to_csv(a.out / "straightness.csv", index=False)
    figure(df, a.out / "straightness.png")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
