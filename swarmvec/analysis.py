"""Reading a results directory and summarising it in the layout of the thesis's
Tables 4.3 (path) and 4.4 (transport time), with the thesis's numbers beside ours.

    trials, traj = load("results/my-run")
    print(format_summary(summary(trials)))

`python -m swarmvec.analysis OUT` prints the same table.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from . import io
from .io import ResultsError
from .tables import ID_COLUMNS, METRIC_COLUMNS, OCC_COLUMNS

# SPEC section 4 (thesis Tables 4.3, 4.4, section 4.3.1), keyed by (prey mass kg, recruit)
THESIS = {
    (3.0, True): dict(path_length_mean_m=13.068, path_length_sd_m=0.67, path_efficiency=1.159,
                      transport_time_mean_s=186.7, transport_time_sd_s=25.6,
                      transport_time_min_s=133.3, transport_time_max_s=232.6),
    (3.0, False): dict(path_length_mean_m=13.161, path_length_sd_m=1.51, path_efficiency=1.167,
                       transport_time_mean_s=169.6, transport_time_sd_s=72.3,
                       transport_time_min_s=110.9, transport_time_max_s=246.6),
    (4.5, True): dict(path_length_mean_m=13.37, path_length_sd_m=1.24, path_efficiency=1.186,
                      transport_time_mean_s=331.8, transport_time_sd_s=84.4,
                      transport_time_min_s=221.4, transport_time_max_s=446.0),
    (4.5, False): dict(path_length_mean_m=13.43, path_length_sd_m=0.87, path_efficiency=1.191,
                       transport_time_mean_s=320.8, transport_time_sd_s=62.7,
                       transport_time_min_s=228.2, transport_time_max_s=402.2),
}
# successes out of 50 trials per prey mass, both strategies together (thesis 4.3.1)
THESIS_SUCCESS = {3.0: (48, 50), 4.5: (44, 50)}

REQUIRED_TRIALS = ["point", "trial", "seed", "prey_mass", "recruit", "n_robots", "success",
                   "transport_time_s", "path_length_m", "path_efficiency", "steps"]
REQUIRED_TRAJ = ["point", "trial", "t_s", "prey_x", "prey_y", "prey_speed"]
STAT_COLUMNS = ["n_trials", "n_success", "success_rate", "path_length_mean_m", "path_length_sd_m",
                "path_efficiency", "transport_time_mean_s", "transport_time_sd_s",
                "transport_time_min_s", "transport_time_max_s"]


# ---- loading ----------------------------------------------------------------------------

def _check_dir(out: Path) -> None:
    if not out.is_dir():
        raise ResultsError(f"{out}: no such results directory")
    if not io.table_path(out, "trials").exists() and not (out / "trials.parts").is_dir():
        raise ResultsError(f"{out}: no trials.parquet here; not a swarmvec results directory")


def _require(df: pd.DataFrame, cols: list[str], path: Path) -> pd.DataFrame:
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise ResultsError(f"{path}: missing columns {', '.join(missing)}; not a swarmvec table "
                           f"of this version")
    return df


def load(out: str | Path, partial: bool = False) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(trials, trajectories) of a results directory; ResultsError says what is wrong.
    An interrupted run's directory (no manifest yet) is refused, naming how many trials
    are done: its finished trials are a biased sample (the short ones finish first).
    partial=True reads them anyway, with a warning."""
    out = Path(out)
    _check_dir(out)
    io.check_complete(out, partial)
    p = io.table_path(out, "trials")
    trials = _require(io.read_table(p, "trials"), REQUIRED_TRIALS, p)
    p = io.table_path(out, "trajectories")
    traj = _require(io.read_table(p, "trajectories"), REQUIRED_TRAJ, p)
    return trials, traj


def load_robots(out: str | Path) -> pd.DataFrame:
    out = Path(out)
    p = io.table_path(out, "robots")
    if not p.exists():
        raise ResultsError(f"{out}: no robots.parquet; re-run the sweep with record=robots")
    return io.read_table(p, "robots")


def load_manifest(out: str | Path) -> dict:
    return io.read_json(Path(out) / io.MANIFEST)


# ---- the summary ------------------------------------------------------------------------

def grid_columns(trials: pd.DataFrame) -> list[str]:
    """The grid columns of a trials table: everything that is not an id or a metric."""
    known = set(ID_COLUMNS) | set(METRIC_COLUMNS) | set(OCC_COLUMNS)
    return [c for c in trials.columns if c not in known]


def _sd(x: pd.Series) -> float:
    return float(x.std(ddof=1)) if len(x) > 1 else math.nan


def _thesis_row(row: dict) -> dict | None:
    """The thesis's numbers when the point is the thesis set-up at 3 or 4.5 kg."""
    m = float(row["prey_mass"])
    mass = next((k for k in THESIS_SUCCESS if math.isclose(m, k)), None)
    if mass is None or int(row.get("n_robots", 5)) != 5:
        return None
    for key in ("controller.strategy", "controller"):
        if key in row and row[key] != "thesis":
            return None
    k, n = THESIS_SUCCESS[mass]
    ref = dict(THESIS[(mass, bool(row["recruit"]))])
    return {"success": f"{k}/{n}", "success_rate": k / n, **ref}


def summary(trials: pd.DataFrame) -> pd.DataFrame:
    """One row per grid point: success count/total and rate; over the successful trials,
    path length mean and sd, path efficiency (mean), transport time mean, sd, min and max
    (thesis Tables 4.3, 4.4); `thesis_*` columns hold the thesis's numbers where the point
    matches its set-up (3 or 4.5 kg, recruitment on or off, 5 robots), else NaN."""
    grid = grid_columns(trials)
    rows = []
    for point, g in trials.groupby("point", sort=True):
        ok = g[g["success"].astype(bool)]
        row = {"point": int(point), **{c: g[c].iloc[0] for c in grid}}
        row.update({
            "n_trials": len(g), "n_success": int(len(ok)), "success_rate": len(ok) / len(g),
            "path_length_mean_m": ok["path_length_m"].mean(), "path_length_sd_m": _sd(ok["path_length_m"]),
            "path_efficiency": ok["path_efficiency"].mean(),
            "transport_time_mean_s": ok["transport_time_s"].mean(),
            "transport_time_sd_s": _sd(ok["transport_time_s"]),
            "transport_time_min_s": ok["transport_time_s"].min(),
            "transport_time_max_s": ok["transport_time_s"].max(),
        })
        ref = _thesis_row(row)
        row["thesis_success"] = ref["success"] if ref else None
        for c in STAT_COLUMNS[2:]:
            row[f"thesis_{c}"] = ref[c] if ref and c in ref else math.nan
        rows.append(row)
    df = pd.DataFrame(rows)
    for c in ("n_trials", "n_success"):
        df[c] = df[c].astype(np.int64)
    return df


def recruit_effect(trials: pd.DataFrame) -> pd.DataFrame:
    """The effect of recruitment, paired by trial: trial k of every grid point has the
    same seed (same start poses and noise draws, rng.derive_trial_seed), so for each
    setting of the other grid keys where recruit takes both values, trial k with
    recruitment is compared with trial k without. One row per such setting: pairs in
    which both transported the prey, mean and sd of the time difference (on - off, s),
    a normal-approximation 95 % interval of the mean, and the success counts."""
    if "recruit" not in trials or trials["recruit"].nunique() < 2:
        return pd.DataFrame()
    others = [c for c in grid_columns(trials) if c != "recruit"]
    rows = []
    for key, g in (trials.groupby(others, sort=True) if others else [((), trials)]):
        on = g[g["recruit"].astype(bool)].set_index("trial")
        off = g[~g["recruit"].astype(bool)].set_index("trial")
        both = on.index.intersection(off.index)
        if len(both) == 0:
            continue
        d = (on.loc[both, "transport_time_s"] - off.loc[both, "transport_time_s"]).dropna()
        sd = _sd(d)
        half = 1.96 * sd / math.sqrt(len(d)) if len(d) > 1 else math.nan
        key = key if isinstance(key, tuple) else (key,)
        rows.append({**dict(zip(others, key)), "n_pairs": len(d),
                     "time_diff_mean_s": d.mean() if len(d) else math.nan, "time_diff_sd_s": sd,
                     "time_diff_ci95_lo_s": d.mean() - half if len(d) else math.nan,
                     "time_diff_ci95_hi_s": d.mean() + half if len(d) else math.nan,
                     "success_on": int(on.loc[both, "success"].sum()),
                     "success_off": int(off.loc[both, "success"].sum()), "n_trials": len(both)})
    return pd.DataFrame(rows)


def format_recruit_effect(e: pd.DataFrame) -> str:
    """recruit_effect as text lines ('' when there is nothing to pair)."""
    if e.empty:
        return ""
    lines = ["Recruitment effect, paired by trial seed (time with - without, over trials "
             "transported in both):"]
    for _, r in e.iterrows():
        where = ", ".join(f"{c}={r[c]:g}" if isinstance(r[c], float) else f"{c}={r[c]}"
                          for c in e.columns if c not in RECRUIT_EFFECT_COLUMNS)
        lines.append(f"  {where}: {_f(r['time_diff_mean_s'], '+.1f')} s "
                     f"[95 % CI {_f(r['time_diff_ci95_lo_s'], '+.1f')}, "
                     f"{_f(r['time_diff_ci95_hi_s'], '+.1f')}] over {int(r['n_pairs'])} pairs; "
                     f"success {int(r['success_on'])}/{int(r['n_trials'])} with, "
                     f"{int(r['success_off'])}/{int(r['n_trials'])} without")
    return "\n".join(lines)


RECRUIT_EFFECT_COLUMNS = ["n_pairs", "time_diff_mean_s", "time_diff_sd_s", "time_diff_ci95_lo_s",
                          "time_diff_ci95_hi_s", "success_on", "success_off", "n_trials"]


def _f(x, fmt: str) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def _pm(mean, sd, fmt: str) -> str:
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return "-"
    return f"{mean:{fmt}} ± {_f(sd, fmt)}"


def format_summary(s: pd.DataFrame) -> str:
    """The summary as text: Tables 4.3 and 4.4 side by side, one line per grid point and,
    where the point matches the thesis's set-up, a 'thesis' line under it."""
    extra = [c for c in s.columns if c not in ("point", "prey_mass", "recruit") and
             not c.startswith("thesis_") and c not in STAT_COLUMNS and s[c].nunique() > 1]
    head1 = ["Prey mass", "Strategy", *extra, "Success", "Path length (m)", "Path", "Transport time (s)",
             "", ""]
    head2 = ["", "", *[""] * len(extra), "", "mean ± sd", "efficiency", "mean ± sd", "min", "max"]
    body = []
    for _, r in s.iterrows():
        strat = "with recruitment" if bool(r["recruit"]) else "without recruitment"
        body.append([f"m = {r['prey_mass']:g} kg", strat, *[f"{c}={r[c]}" for c in extra],
                     f"{r['n_success']}/{r['n_trials']} ({100 * r['success_rate']:.0f}%)",
                     _pm(r["path_length_mean_m"], r["path_length_sd_m"], ".2f"),
                     _f(r["path_efficiency"], ".3f"),
                     _pm(r["transport_time_mean_s"], r["transport_time_sd_s"], ".1f"),
                     _f(r["transport_time_min_s"], ".1f"), _f(r["transport_time_max_s"], ".1f")])
        if r.get("thesis_success"):
            body.append(["", "  thesis", *[""] * len(extra),
                         f"{r['thesis_success']}* ({100 * r['thesis_success_rate']:.0f}%)",
                         _pm(r["thesis_path_length_mean_m"], r["thesis_path_length_sd_m"], ".3f"),
                         _f(r["thesis_path_efficiency"], ".3f"),
                         _pm(r["thesis_transport_time_mean_s"], r["thesis_transport_time_sd_s"], ".1f"),
                         _f(r["thesis_transport_time_min_s"], ".1f"),
                         _f(r["thesis_transport_time_max_s"], ".1f")])
    table = [head1, head2, *body]
    widths = [max(len(row[i]) for row in table) for i in range(len(head1))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in table]
    lines.insert(2, "-" * len(max(lines, key=len)))
    notes = ["Path length, efficiency and transport time over the successful trials "
             "(transported within sim.time_limit_s_per_kg x prey mass)."]
    if s["thesis_success"].notna().any():
        notes.append("* thesis: successes of 50 trials per prey mass, both strategies together "
                     "(thesis 4.3.1).")
    return "\n".join(lines + [""] + notes)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0].startswith("-"):
        print("usage: python -m swarmvec.analysis OUT", file=sys.stderr)
        return 2
    try:
        trials, _ = load(argv[0])
    except ResultsError as e:
        print(f"swarmvec.analysis: error: {e}", file=sys.stderr)
        return 2
    print(format_summary(summary(trials)))
    effect = format_recruit_effect(recruit_effect(trials))
    if effect:
        print("\n" + effect)
    return 0


if __name__ == "__main__":
    sys.exit(main())
