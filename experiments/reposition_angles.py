"""Where does the stagnation strategy's repositioning bring a stalled pusher back to the prey?

    python experiments/reposition_angles.py [--trials 20] [--seed 0] [override ...]

Runs `strategy=stagnation prey_mass=3,4.5` (plus any overrides) with record=robots and, for
every reposition episode (a robot entering the `reposition` state), takes the robot's angle
round the prey's centre where it left (its sample on entering reposition, when it had been
pushing) and where it next
  push   entered a pushing state (push or push_again), and
  touch  touched the prey again (rim gap <= 2 cm, after first getting 10 cm away),
and prints, per prey mass and over both: the episodes, those that never came back before the
trial ended, the median and quartiles of |angle moved| (degrees), and the share that came back
more than 20 degrees away (a robot's width: 0.4 m subtends 19 degrees at the 1.2 m from the
prey's centre at which it touches the prey) and more than 45 degrees away. Then each
point's success and median transport time of the same trials (trials.parquet).
"""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd

import swarmvec
from swarmvec import cli
from swarmvec.errors import ConfigError

GRID = ["strategy=stagnation", "prey_mass=3,4.5"]
PUSHING = ("push", "push_again")
TOUCH_M = 0.02  # rim gap that counts as touching
AWAY_M = 0.10  # first this far away, then touching again counts
WIDTH_DEG = 20.0  # a robot's width seen from the prey's centre (19 deg), rounded up
FAR_DEG = 45.0


def episodes(robots: pd.DataFrame, traj: pd.DataFrame, prey_r: float, robot_r: float) -> pd.DataFrame:
    """One row per reposition episode: point, trial, robot, t_s, left_deg, push_deg, touch_deg
    (NaN: never came back), d_push_deg, d_touch_deg (|angle moved|)."""
    prey = traj.set_index(["point", "trial", "t_s"])[["prey_x", "prey_y"]]
    df = robots.join(prey, on=["point", "trial", "t_s"])
    ang = np.degrees(np.arctan2(df["y_m"] - df["prey_y"], df["x_m"] - df["prey_x"]))
    gap = np.hypot(df["x_m"] - df["prey_x"], df["y_m"] - df["prey_y"]) - prey_r - robot_r
    df = df.assign(ang=ang.to_numpy(), gap=gap.to_numpy())
    rows = []
    for (g, k, r), d in df.groupby(["point", "trial", "robot"], sort=True):
        d = d.sort_values("t_s")
        st = d["state"].to_numpy()
        a = d["ang"].to_numpy()
        gp = d["gap"].to_numpy()
        t = d["t_s"].to_numpy()
        enter = np.flatnonzero((st == "reposition") & (np.r_[[""], st[:-1]] != "reposition"))
        for i in enter:
            push = touch = np.nan
            later = np.flatnonzero(np.isin(st[i + 1 :], PUSHING))
            # the next push after leaving: skip samples still in the old push state
            later = later[later > np.argmax(st[i + 1 :] != "reposition")] if len(later) else later
            if len(later):
                push = a[i + 1 + later[0]]
            away = np.flatnonzero(gp[i:] > AWAY_M)
            if len(away):
                j = i + away[0]
                back = np.flatnonzero(gp[j:] <= TOUCH_M)
                if len(back):
                    touch = a[j + back[0]]
            rows.append((g, k, r, t[i], a[i], push, touch))
    out = pd.DataFrame(rows, columns=["point", "trial", "robot", "t_s", "left_deg", "push_deg", "touch_deg"])

    def moved(col):
        return np.abs((out[col] - out["left_deg"] + 180.0) % 360.0 - 180.0)

    return out.assign(d_push_deg=moved("push_deg"), d_touch_deg=moved("touch_deg"))


def summary(ep: pd.DataFrame) -> str:
    lines = []
    for what in ("push", "touch"):
        v = ep[f"d_{what}_deg"].to_numpy()
        back = v[~np.isnan(v)]
        if not len(back):
            lines.append(f"  {what:5s} episodes {len(v)}, none came back")
            continue
        q1, med, q3 = np.percentile(back, [25, 50, 75])
        lines.append(
            f"  {what:5s} episodes {len(v):3d}, not back {len(v) - len(back):2d}; |moved| median {med:5.1f} "
            f"deg [IQR {q1:5.1f}, {q3:5.1f}]; > {WIDTH_DEG:.0f} deg: {(back > WIDTH_DEG).sum()}/{len(back)} "
            f"({(back > WIDTH_DEG).mean():.0%}); > {FAR_DEG:.0f} deg: {(back > FAR_DEG).sum()}/{len(back)}"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=cli.whole(1), default=20)
    ap.add_argument("--seed", type=cli.SEED, default=0)
    ap.add_argument("overrides", nargs="*")
    a = ap.parse_args(argv)
    try:
        res = swarmvec.run(GRID + a.overrides, trials=a.trials, seed=a.seed, record="robots")
    except ConfigError as e:  # an override the simulator refuses, before any trial runs
        return ap.fail(e)
    cfg = res.plan.points[0].config
    ep = episodes(res.robots, res.trajectories, cfg["prey"]["radius_m"], cfg["robot"]["radius_m"])
    tr = res.trials
    print(f"strategy=stagnation, {a.trials} trials per point, seed {a.seed}, overrides {a.overrides}")
    for mass in sorted(tr["prey_mass"].unique()):
        t = tr[tr["prey_mass"] == mass]
        pts = t["point"].unique()
        print(
            f"prey_mass={mass:g}: success {int(t['success'].sum())}/{len(t)}, transport time median "
            f"{t['transport_time_s'].median():.1f} s (mean {t['transport_time_s'].mean():.1f} s), "
            f"reposition entries per trial {len(ep[ep['point'].isin(pts)]) / len(t):.2f}"
        )
        print(summary(ep[ep["point"].isin(pts)]))
    print("both masses:")
    print(summary(ep))
    return 0


if __name__ == "__main__":
    sys.exit(main())
