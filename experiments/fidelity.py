"""Fidelity report: the thesis grid on master seeds never used for tuning, judged by
statistics against the thesis's Tables 4.3/4.4 and section 4.3.

    python experiments/fidelity.py [--seeds 101-110] [--trials 50] [--out FILE] [override ...]

Runs prey_mass=3,4.5 x recruit=on,off for each master seed (default: the ten seeds
101-110, 50 trials per grid point each, 500 per point pooled) and prints:

1. pooled per point: success with a Wilson 95 % interval, transport time and path
   length (mean, sd, 95 % t interval) over the successful trials, path efficiency;
2. tests against the thesis at the 1 % level: each prey mass's success count against
   the thesis's (both strategies pooled, 48/50 and 44/50; Fisher's exact test, two-sided),
   each point's mean transport time and mean path length against the thesis's mean, sd
   and n (Welch's t-test from summary statistics; n = the thesis's successes per strategy,
   24 at 3 kg and 22 at 4.5 kg, half of its pooled counts);
3. per-seed consistency: each seed's success rate and mean time against the pooled value,
   in standard errors of a seed (must be within 3), with the exact binomial chance of the
   largest success reading and of any seed-point beyond 3 standard errors;
4. the acceptance bands: success >= 90 % at 3 kg and >= 80 % at 4.5 kg, path efficiency
   1.10-1.25, mean time 150-210 s at 3 kg and 280-380 s at 4.5 kg, heavy >= 1.4 x light;
5. the qualitative findings: straight paths (share of trials in which the prey's rim
   touches a wall, median of each trial's largest distance from the start-nest line;
   beside them, the bow a smooth path of the point's mean length needs, the share of trials
   straying farthest above the line, and how far from the nest the prey was when it first
   touched a wall),
   stop-and-go pushing (Fig. 4.2: share of the transport spent stopped, stops per
   minute, for the heavy prey more erratic: more stops per minute, and beside that verdict
   whether it spends a larger share stopped), recruitment no faster (paired by trial seed).

Exit status 0 when every test, band and qualitative target holds, else 1 (74: the report
printed, --out not written). The behaviour constants in conf/ were tuned on master seeds
1000 and up and on the optimiser's own seed stream (experiments/study_calibrate.py); seeds
101-110 were never used for tuning.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
import pandas as pd
from scipy import stats

import swarmvec
import swarmvec.config
from swarmvec import cli
from swarmvec.analysis import THESIS, THESIS_SUCCESS
from swarmvec.columns import WALL_TOUCH_M
from swarmvec.errors import ConfigError

ALPHA = 0.01
THESIS_N = {3.0: 24, 4.5: 22}  # the thesis's successes per strategy (48/2, 44/2)
BANDS = {3.0: dict(success=0.90, time=(150.0, 210.0)), 4.5: dict(success=0.80, time=(280.0, 380.0))}
EFFICIENCY = (1.10, 1.25)
WALL_SHARE_MAX = 0.10
LINE_DEV_MAX_M = 1.0
FIRST_TOUCH_M = (3.0, 6.0)  # bands of the prey's distance from the nest at its first wall touch
STOP_MPS = 0.02  # the prey counts as stopped below this speed
GO_MPS = 0.05  # and as moving again above this (hysteresis: a stop is a real stop)


def seeds_arg(text: str) -> list[int]:
    """--seeds: master seeds as ranges and single ones, 101-110 or 1,5,9-12."""
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        try:
            a, b = cli.SEED(lo), cli.SEED(hi or lo)
        except argparse.ArgumentTypeError:
            a = b = None
        if a is None or b < a:
            what = "master seeds >= 0 as LOW-HIGH or single ones, comma-separated"
            raise argparse.ArgumentTypeError(f"{text}: {what}")
        out += range(a, b + 1)
    return out


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    if n == 0:
        return math.nan, math.nan
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return c - h, c + h


def t_interval(x: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    if len(x) < 2:
        return math.nan, math.nan
    h = stats.t.ppf(0.5 + level / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return x.mean() - h, x.mean() + h


def welch_p(x: np.ndarray, mean: float, sd: float, n: int) -> float:
    return float(
        stats.ttest_ind_from_stats(x.mean(), x.std(ddof=1), len(x), mean, sd, n, equal_var=False).pvalue
    )


def binom_beyond(n: int, p: float, dev: float) -> float:
    """P(|X/n - p| >= dev) for X ~ Binomial(n, p): the exact chance that a seed of n trials
    at the true success rate p reads at least `dev` away from it (two-sided). Near 100 %
    the binomial is skewed, and its tail beyond 3 standard errors is several times the
    normal approximation's 0.0027."""
    k = np.arange(n + 1)
    pmf = stats.binom.pmf(k, n, p)
    return float(pmf[np.abs(k / n - p) >= dev - 1e-12].sum())


def stop_and_go(traj: pd.DataFrame, trials: pd.DataFrame) -> pd.DataFrame:
    """Per successful trial: share of its transport phase spent stopped and stops per
    minute. The transport phase runs from the prey's first move (speed > GO_MPS) to its
    arrival; a stop is a fall below STOP_MPS after having been above GO_MPS."""
    ok = trials[trials.success][["seed_master", "point", "trial", "prey_mass", "recruit", "transport_time_s"]]
    t = traj.merge(ok, on=["seed_master", "point", "trial"])
    rows = []
    for _, g in t.groupby(["seed_master", "point", "trial"], sort=False):
        v = g["prey_speed"].to_numpy()
        ts = g["t_s"].to_numpy()
        moving = np.flatnonzero(v > GO_MPS)
        if len(moving) == 0:
            continue
        v = v[moving[0] :]
        span = ts[-1] - ts[moving[0]]
        stops, state = 0, 1
        for s in v:
            if state == 1 and s < STOP_MPS:
                stops, state = stops + 1, 0
            elif state == 0 and s > GO_MPS:
                state = 1
        rows.append(
            {
                "prey_mass": g["prey_mass"].iloc[0],
                "recruit": g["recruit"].iloc[0],
                "stopped_share": float((v < STOP_MPS).mean()),
                "stops_per_min": stops / max(span, 1e-9) * 60.0,
                "speed_cv": float(v.std() / v.mean()) if v.mean() > 0 else math.nan,
            }
        )
    return pd.DataFrame(rows)


def first_touch(tj: pd.DataFrame, overrides: list[str] = ()) -> pd.DataFrame:
    """Per trial (seed_master, point, trial): where its prey first touched a wall in the
    0.1 s samples (rim within WALL_TOUCH_M), as the centre's distance from the nest (m;
    NaN if no sample touches). From the samples, so a touch shorter than 0.1 s can be
    missed: the trials table's `wall_touched` is checked every step."""
    cfg = swarmvec.config.compose_one(list(overrides))
    a, r = cfg["arena"], cfg["prey"]["radius_m"] + WALL_TOUCH_M
    x, y = tj.prey_x.to_numpy(), tj.prey_y.to_numpy()
    touch = (x < r) | (x > a["width_m"] - r) | (y < r) | (y > a["height_m"] - r)
    d = np.hypot(x - a["nest_x_m"], y - a["nest_y_m"])
    keys = ["seed_master", "point", "trial"]
    at = tj.loc[touch, keys].assign(nest_dist_m=d[touch]).groupby(keys, sort=False).first()
    return tj[keys].drop_duplicates().join(at, on=keys).reset_index(drop=True)


def bow_and_side(tj: pd.DataFrame, overrides: list[str] = ()) -> pd.DataFrame:
    """Per trial (seed_master, point, trial): on which side of the straight start-nest line its
    prey's centre strayed farthest in the 0.1 s samples (`above`: to the right of the direction
    of travel from the start to the nest; for the thesis's set-up, towards the arena's top-left)."""
    cfg = swarmvec.config.compose_one(list(overrides))
    a, pr = cfg["arena"], cfg["prey"]
    ux, uy = a["nest_x_m"] - pr["x_m"], a["nest_y_m"] - pr["y_m"]
    norm = math.hypot(ux, uy)
    # signed distance, > 0 on the right of the travel from the start to the nest
    side = (uy * (tj.prey_x.to_numpy() - pr["x_m"]) - ux * (tj.prey_y.to_numpy() - pr["y_m"])) / norm
    keys = ["seed_master", "point", "trial"]
    d = tj[keys].assign(dev=side, absdev=np.abs(side))
    far = d.loc[d.groupby(keys, sort=False).absdev.idxmax()]
    return far[keys].assign(above=far.dev.to_numpy() > 0.0).reset_index(drop=True)


def parabola_length(h: float, chord: float) -> float:
    """The arc length of a parabola of height h over a chord: (L/2)(sqrt(1 + a^2) +
    asinh(a)/a), a = 4h/L; about L + 8 h^2 / (3 L) while h << L."""
    a = 4.0 * h / chord
    return chord if a == 0.0 else 0.5 * chord * (math.sqrt(1.0 + a * a) + math.asinh(a) / a)


def bow_needed_m(path_m: float, straight_m: float) -> float:
    """The height of the one smooth (parabolic) bow whose length is path_m over a chord of
    straight_m: parabola_length inverted (by bisection: it grows with h); 0 for a path no
    longer than the chord."""
    if not path_m > straight_m:
        return 0.0
    lo, hi = 0.0, path_m  # a bow as high as the path is long is longer than the path
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if parabola_length(mid, straight_m) < path_m else (lo, mid)
    return 0.5 * (lo + hi)


def run(seeds: list[int], trials: int, overrides: list[str]) -> tuple[pd.DataFrame, pd.DataFrame]:
    tr_all, tj_all = [], []
    for s in seeds:
        t0 = time.time()
        tr, tj = swarmvec.run(
            ["prey_mass=3,4.5", "recruit=on,off", *overrides], trials=trials, seed=s, quiet=True
        )
        tr["seed_master"] = s
        tj = tj[["point", "trial", "t_s", "prey_speed", "prey_x", "prey_y"]].copy()
        tj["seed_master"] = s
        tr_all.append(tr)
        tj_all.append(tj)
        print(f"# seed {s}: {len(tr)} trials in {time.time() - t0:.0f} s", file=sys.stderr, flush=True)
    return pd.concat(tr_all, ignore_index=True), pd.concat(tj_all, ignore_index=True)


def report(
    tr: pd.DataFrame, tj: pd.DataFrame, seeds: list[int], trials: int, overrides: list[str]
) -> tuple[str, bool]:
    lines, failures = [], []
    ok_all = tr[tr.success]
    lines.append(
        f"# python experiments/fidelity.py --seeds {seeds[0]}-{seeds[-1]} --trials {trials}"
        + (" " + " ".join(overrides) if overrides else "")
    )
    lines.append(
        f"# swarmvec {swarmvec.__version__}; {len(seeds)} master seeds x {trials} trials "
        f"per grid point = {len(seeds) * trials} per point pooled"
    )
    lines.append("")
    lines.append("1. Pooled, per grid point (time and path over successful trials; 95 % intervals)")
    head = (
        f"{'point':<18}{'success':>9} {'rate [Wilson]':<22}{'time s mean±sd':>16} "
        f"{'[t 95%]':<16}{'path m mean±sd':>16} {'[t 95%]':<15}{'eff':>6}   thesis time / path"
    )
    lines.append(head)
    means = {}
    for (m, rec), g in tr.groupby(["prey_mass", "recruit"]):
        ok = g[g.success]
        lo, hi = wilson(int(ok.shape[0]), len(g))
        tt, pl = ok.transport_time_s.to_numpy(), ok.path_length_m.to_numpy()
        means[m, rec] = tt.mean()
        th = THESIS[(float(m), bool(rec))]
        lines.append(
            f"{m:g} kg {'recruit' if rec else 'no recruit':<11}{ok.shape[0]:>5}/{len(g):<4}"
            f"{ok.shape[0] / len(g):.3f} [{lo:.3f}, {hi:.3f}]  "
            f"{tt.mean():7.1f} ± {tt.std(ddof=1):5.1f} [{t_interval(tt)[0]:6.1f}, {t_interval(tt)[1]:6.1f}] "
            f"{pl.mean():7.2f} ± {pl.std(ddof=1):4.2f} [{t_interval(pl)[0]:5.2f}, {t_interval(pl)[1]:5.2f}] "
            f"{ok.path_efficiency.mean():6.3f}   {th['transport_time_mean_s']:.1f} ± "
            f"{th['transport_time_sd_s']:.1f} / {th['path_length_mean_m']:.3f} ± "
            f"{th['path_length_sd_m']:.2f}"
        )

    lines.append("")
    lines.append(f"2. Tests against the thesis (reject at p < {ALPHA})")
    lines.append(f"{'quantity':<44}{'ours':>14}{'thesis':>16}{'p':>10}  verdict")
    for m, (k, n) in THESIS_SUCCESS.items():
        g = tr[tr.prey_mass == m]
        ks = int(g.success.sum())
        p = float(stats.fisher_exact([[ks, len(g) - ks], [k, n - k]]).pvalue)
        ok = p >= ALPHA
        failures += [] if ok else [f"success {m:g} kg p={p:.3g}"]
        lines.append(
            f"{f'success, {m:g} kg (Fisher exact)':<44}{f'{ks}/{len(g)}':>14}{f'{k}/{n}':>16}"
            f"{p:>10.3g}  {'consistent' if ok else 'DIFFERS'}"
        )
    for (m, rec), g in tr.groupby(["prey_mass", "recruit"]):
        ok_g = g[g.success]
        th = THESIS[(float(m), bool(rec))]
        for what, col, mean, sd in (
            ("time", "transport_time_s", th["transport_time_mean_s"], th["transport_time_sd_s"]),
            ("path", "path_length_m", th["path_length_mean_m"], th["path_length_sd_m"]),
        ):
            x = ok_g[col].to_numpy()
            p = welch_p(x, mean, sd, THESIS_N[float(m)])
            ok = p >= ALPHA
            name = f"{what}, {m:g} kg {'recruit' if rec else 'no recruit'} (Welch)"
            failures += [] if ok else [f"{name} p={p:.3g}"]
            lines.append(
                f"{name:<44}{x.mean():>14.2f}{f'{mean:g} ± {sd:g}':>16}{p:>10.3g}  "
                f"{'consistent' if ok else 'DIFFERS'}"
            )

    lines.append("")
    lines.append("3. Per-seed consistency: largest |seed - pooled| / (standard error of one seed)")
    worst, succ = [], {}  # succ: (prey mass, recruit, seed) -> (trials, pooled rate, se)
    for (m, rec), g in tr.groupby(["prey_mass", "recruit"]):
        p_all = g.success.mean()
        ok_g = g[g.success]
        mu_all, sd_all = ok_g.transport_time_s.mean(), ok_g.transport_time_s.std(ddof=1)
        for s, gs in g.groupby("seed_master"):
            se_p = math.sqrt(max(p_all * (1 - p_all), 1e-12) / len(gs))
            ok_s = gs[gs.success]
            z_p = (gs.success.mean() - p_all) / se_p
            z_t = (ok_s.transport_time_s.mean() - mu_all) / (sd_all / math.sqrt(max(len(ok_s), 1)))
            worst.append((abs(z_p), "success", m, rec, s))
            worst.append((abs(z_t), "time", m, rec, s))
            succ[m, rec, s] = (len(gs), p_all, se_p)
    for what in ("success", "time"):
        z, _, m, rec, s = max(w for w in worst if w[1] == what)
        ok = z <= 3.0
        failures += [] if ok else [f"seed {s} {what} z={z:.2f}"]
        lines.append(
            f"  {what:<8} largest z = {z:.2f} (seed {s}, {m:g} kg, "
            f"{'recruit' if rec else 'no recruit'}): {'within 3' if ok else 'OUTSIDE 3'}"
        )
        if what == "success":
            # the criterion stays as stated; these say how surprising its reading is
            n_s, p_all, se_p = succ[m, rec, s]
            beyond3 = [binom_beyond(n, p, 3.0 * se) for n, p, se in succ.values()]
            anyone = 1.0 - float(np.prod(1.0 - np.array(beyond3)))
            lines.append(
                f"           exact binomial: a seed of {n_s} this far from its point's pooled "
                f"{p_all:.3f} has probability {binom_beyond(n_s, p_all, z * se_p):.2g}; among "
                f"the {len(beyond3)} seed-points, one or more beyond 3 standard errors has "
                f"probability {anyone:.2f} if every seed shares its point's rate"
            )

    lines.append("")
    lines.append("4. Acceptance bands (pooled)")
    for m, band in BANDS.items():
        g = tr[tr.prey_mass == m]
        rate = g.success.mean()
        ok = rate >= band["success"]
        failures += [] if ok else [f"band success {m:g}"]
        lines.append(f"  success {m:g} kg {rate:.3f} >= {band['success']:.2f}: {'ok' if ok else 'FAILS'}")
        for rec in (True, False):
            t = means[m, rec]
            lo, hi = band["time"]
            ok = lo <= t <= hi
            eff = ok_all[(ok_all.prey_mass == m) & (ok_all.recruit == rec)].path_efficiency.mean()
            ok_e = EFFICIENCY[0] <= eff <= EFFICIENCY[1]
            failures += [] if ok else [f"band time {m:g} {rec}"]
            failures += [] if ok_e else [f"band eff {m:g} {rec}"]
            lines.append(
                f"  {m:g} kg {'recruit' if rec else 'no recruit':<11} time {t:6.1f} in "
                f"[{lo:g}, {hi:g}]: {'ok' if ok else 'FAILS'}; efficiency {eff:.3f} in "
                f"[{EFFICIENCY[0]}, {EFFICIENCY[1]}]: {'ok' if ok_e else 'FAILS'}"
            )
    for rec in (True, False):
        r = means[4.5, rec] / means[3.0, rec]
        ok = r >= 1.4
        failures += [] if ok else [f"band ratio {rec}"]
        lines.append(
            f"  heavy / light time, {'recruit' if rec else 'no recruit'}: {r:.2f} >= 1.4: "
            f"{'ok' if ok else 'FAILS'}"
        )

    lines.append("")
    lines.append("5. Qualitative findings")
    lines.append(
        f"  straight paths (thesis Fig. 4.1): share of trials whose prey touches a wall (rim "
        f"within 1 cm) < {WALL_SHARE_MAX:.0%}, median largest distance from the start-nest "
        f"line < {LINE_DEV_MAX_M:g} m"
    )
    for (m, rec), g in tr.groupby(["prey_mass", "recruit"]):
        k = int(g.wall_touched.sum())
        lo, hi = wilson(k, len(g))
        dev = g.line_dev_max_m.median()
        ok = k / len(g) < WALL_SHARE_MAX and dev < LINE_DEV_MAX_M
        failures += [] if ok else [f"straightness {m:g} {rec}"]
        lines.append(
            f"    {m:g} kg {'recruit' if rec else 'no recruit':<11} wall touched {k / len(g):.3f} "
            f"[{lo:.3f}, {hi:.3f}], median line distance {dev:.2f} m (90th pct "
            f"{g.line_dev_max_m.quantile(0.9):.2f}): {'ok' if ok else 'FAILS'}"
        )
    # why both aims cannot hold with these paths: the bow a smooth path of the point's mean length
    # needs, and which side of the line the paths stray to
    cfg = swarmvec.config.compose_one(list(overrides))
    a, pr = cfg["arena"], cfg["prey"]
    chord = math.hypot(a["nest_x_m"] - pr["x_m"], a["nest_y_m"] - pr["y_m"]) - cfg["sim"]["success_dist_m"]
    bs = bow_and_side(tj, overrides).merge(tr[["seed_master", "point", "trial", "prey_mass", "recruit"]])
    lines.append(
        f"  a smooth path of the point's mean length (successful trials) bows this far from the "
        f"{chord:.2f} m chord (a parabola's arc length); the share of trials whose prey strays farthest "
        f"above the line (to the right of its travel)"
    )
    for (m, rec), g in bs.groupby(["prey_mass", "recruit"]):
        path = tr[(tr.prey_mass == m) & (tr.recruit == rec) & tr.success].path_length_m.mean()
        k = int(g.above.sum())
        lo, hi = wilson(k, len(g))
        theirs = bow_needed_m(THESIS[float(m), bool(rec)]["path_length_mean_m"], chord)
        lines.append(
            f"    {m:g} kg {'recruit' if rec else 'no recruit':<11} bow {bow_needed_m(path, chord):.2f} m "
            f"(the thesis's mean path: {theirs:.2f} m); "
            f"above the line {k / len(g):.2f} [{lo:.2f}, {hi:.2f}]"
        )
    ft = first_touch(tj, overrides).merge(tr[["seed_master", "point", "trial", "prey_mass", "recruit"]])
    lines.append(
        "  where the prey first touches a wall (0.1 s samples; thesis 4.3.4: coordination is "
        "hardest near the nest, which is near two walls): the share of the point's trials whose "
        "prey's centre was this far from the nest at its first touch"
    )
    for (m, rec), g in ft.groupby(["prey_mass", "recruit"]):
        d = g.nest_dist_m.to_numpy()
        edges = (0.0, *FIRST_TOUCH_M, np.inf)
        parts = [
            f"{lo:g}-{hi:g} m {np.mean((d >= lo) & (d < hi)):.2f}"
            if np.isfinite(hi)
            else f"> {lo:g} m {np.mean(d >= lo):.2f}"
            for lo, hi in zip(edges[:-1], edges[1:])
        ]
        lines.append(
            f"    {m:g} kg {'recruit' if rec else 'no recruit':<11} "
            + ", ".join(parts)
            + f"; none {np.isnan(d).mean():.2f}"
        )
    sg = stop_and_go(tj, tr)
    lines.append(
        f"  stop-and-go (thesis Fig. 4.2): per successful trial, from the prey's first move "
        f"(> {GO_MPS} m/s) to the nest; a stop is a fall below {STOP_MPS} m/s"
    )
    for (m, rec), g in sg.groupby(["prey_mass", "recruit"]):
        lines.append(
            f"    {m:g} kg {'recruit' if rec else 'no recruit':<11} stopped "
            f"{g.stopped_share.median():.2f} "
            f"of the time (median), {g.stops_per_min.median():.1f} stops/min, speed CV "
            f"{g.speed_cv.median():.2f}"
        )
    light_sg, heavy_sg = sg[sg.prey_mass == 3.0], sg[sg.prey_mass == 4.5]
    light, heavy = light_sg.stops_per_min, heavy_sg.stops_per_min
    p = float(stats.mannwhitneyu(heavy, light, alternative="greater").pvalue)
    erratic = heavy.median() > light.median() and p < ALPHA
    lines.append(
        f"    heavy prey more erratic (more stops per minute; Mann-Whitney one-sided p = {p:.2g}): "
        f"{'yes' if erratic else 'NO'}"
    )
    failures += [] if erratic else ["heavy prey not more erratic"]
    # a second reading of Fig. 4.2, reported beside the verdict (which stays the stops' rate)
    p_s = float(
        stats.mannwhitneyu(heavy_sg.stopped_share, light_sg.stopped_share, alternative="greater").pvalue
    )
    lines.append(
        f"    (beside it: heavy prey stopped a larger share of the transport; Mann-Whitney "
        f"one-sided p = {p_s:.2g}: {'yes' if p_s < ALPHA else 'no'})"
    )
    lines.append(
        "  recruitment no faster (paired by trial seed: time with - without, trials "
        "transported in both; 95 % t interval)"
    )
    for m in (3.0, 4.5):
        g = tr[tr.prey_mass == m]
        on = g[g.recruit].set_index(["seed_master", "trial"]).transport_time_s
        off = g[~g.recruit].set_index(["seed_master", "trial"]).transport_time_s
        d = (on - off).dropna().to_numpy()
        lo, hi = t_interval(d)
        ok = hi > 0  # recruitment is not significantly faster
        failures += [] if ok else [f"recruitment faster at {m:g} kg"]
        lines.append(
            f"    {m:g} kg: {d.mean():+.1f} s [{lo:+.1f}, {hi:+.1f}] over {len(d)} pairs: "
            f"{'no faster' if ok else 'FASTER'}"
        )
    lines.append("")
    lines.append("ALL HOLD" if not failures else "FAILS: " + "; ".join(failures))
    return "\n".join(lines), not failures


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=seeds_arg, default=seeds_arg("101-110"))
    ap.add_argument("--trials", type=cli.whole(1), default=50)
    ap.add_argument("--out", type=cli.out_file, help="also write the report to this file")
    ap.add_argument("overrides", nargs="*")
    a = ap.parse_args(argv)
    try:
        tr, tj = run(a.seeds, a.trials, a.overrides)
    except ConfigError as e:  # an override the simulator refuses, before any trial runs
        return ap.fail(e)
    text, ok = report(tr, tj, a.seeds, a.trials, a.overrides)
    print(text)
    why = cli.write_out(text + "\n", a.out) if a.out else None
    if why:  # 74: sysexits EX_IOERR, as the sweep's
        return ap.fail(f"{why}; the report is above", 74)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
