"""Reading a results directory and the statistics a reviewer asks of it:

- `summary(trials)`: one row per grid point in the layout of the thesis's Tables 4.3 (path)
  and 4.4 (transport time), with 95 % intervals (Wilson for success rates, Student t for
  means) and the thesis's numbers beside ours where the set-up matches;
- `paired_effect(trials, key)`: what changing one swept key does, paired by trial seed
  (trial k of every grid point starts alike), with a t interval and the Vargha-Delaney A;
  `recruit_effect` is that for recruitment;
- `by_key(trials, key)`: the summary along one swept key (what `--by KEY` prints and plots);
- `adequacy(trials)`: have I run enough trials? Interval half-widths over nested subsets
  of the trials, the comparisons at half and all of the trials, and the trials a target
  width needs.

    trials, traj = load("results/my-run")
    print(format_summary(summary(trials)))

    python -m swarmvec.analysis OUT [--by KEY] [--adequacy] [--format png|pdf|svg] [--dpi N]
                                    [--master-seed S]   # of a merged dataset (default: pooled)

Light by design: pandas, NumPy and pyarrow only (no Numba, no Hydra), so a notebook or a
machine without the engine's compiler reads results quickly.
"""

from __future__ import annotations

import math
import shlex
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from . import cli, io, stats
from .columns import ID_COLUMNS, MASTER_SEED, OCC_PREFIX, TRIAL_METRICS
from .errors import ResultsError, error_line, note_line, number

PROG = "python -m swarmvec.analysis"

# the thesis's Tables 4.3 and 4.4 (and its section 4.3.1), keyed by (prey mass kg, recruit)
THESIS = {
    (3.0, True): dict(
        path_length_mean_m=13.068,
        path_length_sd_m=0.67,
        path_efficiency=1.159,
        transport_time_mean_s=186.7,
        transport_time_sd_s=25.6,
        transport_time_min_s=133.3,
        transport_time_max_s=232.6,
    ),
    (3.0, False): dict(
        path_length_mean_m=13.161,
        path_length_sd_m=1.51,
        path_efficiency=1.167,
        transport_time_mean_s=169.6,
        transport_time_sd_s=72.3,
        transport_time_min_s=110.9,
        transport_time_max_s=246.6,
    ),
    (4.5, True): dict(
        path_length_mean_m=13.37,
        path_length_sd_m=1.24,
        path_efficiency=1.186,
        transport_time_mean_s=331.8,
        transport_time_sd_s=84.4,
        transport_time_min_s=221.4,
        transport_time_max_s=446.0,
    ),
    (4.5, False): dict(
        path_length_mean_m=13.43,
        path_length_sd_m=0.87,
        path_efficiency=1.191,
        transport_time_mean_s=320.8,
        transport_time_sd_s=62.7,
        transport_time_min_s=228.2,
        transport_time_max_s=402.2,
    ),
}
# successes out of 50 trials per prey mass, both strategies together (thesis 4.3.1)
THESIS_SUCCESS = {3.0: (48, 50), 4.5: (44, 50)}

REQUIRED_TRIALS = [
    "point",
    "trial",
    "seed",
    "prey_mass",
    "recruit",
    "n_robots",
    "success",
    "transport_time_s",
    "path_length_m",
    "path_efficiency",
    "steps",
]
REQUIRED_TRAJ = ["point", "trial", "t_s", "prey_x", "prey_y", "prey_speed"]
STAT_COLUMNS = [
    "n_trials",
    "n_success",
    "success_rate",
    "path_length_mean_m",
    "path_length_sd_m",
    "path_efficiency",
    "transport_time_mean_s",
    "transport_time_sd_s",
    "transport_time_min_s",
    "transport_time_max_s",
]
# 95 % intervals (stats.CONFIDENCE): Wilson for the rate, Student t for the means
CI_COLUMNS = [
    "success_ci_lo",
    "success_ci_hi",
    "path_length_ci_lo_m",
    "path_length_ci_hi_m",
    "path_efficiency_ci_lo",
    "path_efficiency_ci_hi",
    "transport_time_ci_lo_s",
    "transport_time_ci_hi_s",
]


# ---- loading ----------------------------------------------------------------------------


def _check_dir(out: Path, partial: bool = False) -> None:
    io.check_dir(out)
    io.check_complete(out, partial)
    if not io.has_table(out, "trials") and not (out / "trials.parts").is_dir():
        # run.json and no trial saved yet (a run compiling or on its first chunk): that run, not a foreign dir
        if io.run_progress(out) is not None:
            raise ResultsError(f"{out}: an incomplete run with no trial saved yet; nothing to read")
        run = io.run_above(out)
        if run is not None:  # OUT/trials/, OUT/figures/: a directory of a run, given for the run
            raise ResultsError(
                f"{out}: a directory inside a results directory; give the results directory ({run})"
            )
        jobs = _jobs_in(out)
        if jobs:  # the out= of a -m sweep: one results directory per Hydra job under it
            last = jobs[-1] if len(jobs) > 1 else None
            where = f"{out / jobs[0]}" + (f" .. {out / last}" if last else "")
            raise ResultsError(
                f"{out}: the directory of a -m sweep, its jobs' results in {where}; read one of "
                f"them, or merge them into one dataset: python -m swarmvec.merge {out} --into NEW"
            )
        raise ResultsError(
            f"{out}: no trials.parquet here (nor a trials/ dataset); not a swarmvec results directory"
        )


def _jobs_in(out: Path) -> list[str]:
    """The numbered subdirectories of `out` that hold results (a -m sweep's jobs), in order."""
    try:
        names = [p.name for p in out.iterdir() if p.name.isdigit() and p.is_dir()]
    except OSError:
        return []
    return sorted((n for n in names if io.has_table(out / n, "trials")), key=int)


def _require(df: pd.DataFrame, cols: list[str], path: Path) -> pd.DataFrame:
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise ResultsError(
            f"{path}: missing columns {', '.join(missing)}; not a swarmvec table of this version"
        )
    return df


def load(out: str | Path, partial: bool = False) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(trials, trajectories) of a results directory; ResultsError says what is wrong.
    Either layout: one file per table (a one-process run) or a dataset partitioned by grid
    point (`trials/point=P/*.parquet`: a sharded or merged run), read with pyarrow.dataset,
    grid columns in their types, rows by point (master seed) and trial - the same frames
    either way. An interrupted run's directory (no manifest yet) is refused, naming how
    many trials are done: its finished trials are a biased sample (the short ones finish
    first). partial=True reads them anyway, with a warning."""
    out = Path(out)
    _check_dir(out, partial)
    trials = _require(_read(out, "trials"), REQUIRED_TRIALS, out / "trials")
    traj = _require(_read(out, "trajectories"), REQUIRED_TRAJ, out / "trajectories")
    return trials, traj


def _read(out: Path, table: str) -> pd.DataFrame:
    parts = out / f"{table}.parts"
    if not io.has_table(out, table) and parts.is_dir():  # partial=True of a chunked run
        return io.read_table(io.table_path(out, table), table)
    return io.read_results(out, table)


def load_robots(out: str | Path) -> pd.DataFrame:
    """robots.parquet of a run with record=robots; ResultsError with the command that
    records them when the run did not."""
    out = Path(out)
    # a missing, foreign or interrupted directory is said as load() says it, not as "no robots"
    _check_dir(out)
    if not io.has_table(out, "robots"):
        try:
            manifest = io.read_json(out / io.MANIFEST)
        except ResultsError:
            manifest = {}
        if not manifest.get("rerun") and manifest.get("runs"):  # merged: no one command made it
            raise ResultsError(
                f"{out}: no robots.parquet (the merged runs did not record robots); re-run each with "
                f"record=robots (its command: {out}/runs/RUN/{io.MANIFEST}, 'rerun') and merge them again"
            )
        hint = manifest.get("rerun") or "python -m swarmvec.sweep ..."
        raise ResultsError(
            f"{out}: no robots.parquet (the run did not record robots); re-run it "
            f"with record=robots, e.g.: {hint} record=robots"
        )
    return io.read_results(out, "robots")


def at_seed(df: pd.DataFrame, seed) -> pd.DataFrame:
    """The rows of master seed `seed` of a merged dataset's table (`df` itself when it has
    no master_seed column or seed is None)."""
    if seed is None or MASTER_SEED not in df:
        return df
    return df[df[MASTER_SEED] == seed].reset_index(drop=True)


def one_seed(trials: pd.DataFrame, *frames: pd.DataFrame, seed=None) -> tuple:
    """(seed, trials, *frames) of one master seed of a merged dataset - its first unless
    `seed` - for figures and replays, where (point, trial) must name one trial; a single
    run's tables as they are, with seed None."""
    if MASTER_SEED not in trials:
        return (None, trials, *frames)
    seed = int(trials[MASTER_SEED].min()) if seed is None else seed
    return (seed, at_seed(trials, seed), *(at_seed(f, seed) for f in frames))


def master_seeds(manifest: dict) -> list[int]:
    """The master seeds of a run's manifest: a merged dataset's `master_seeds`, else its one
    (none for a manifest that names none)."""
    if manifest.get("master_seeds"):
        return [int(s) for s in manifest["master_seeds"]]
    return [] if manifest.get("master_seed") is None else [int(manifest["master_seed"])]


def check_master_seed(manifest: dict, seed: int | None) -> None:
    """ResultsError, one line naming `seed` and the seeds there are, unless `seed` is None or
    one of the run's master seeds (the --master-seed of plots, replay and view)."""
    have = master_seeds(manifest)
    if seed is None or seed in have:
        return
    if manifest.get("master_seeds"):
        raise ResultsError(
            f"--master-seed {seed}: not a master seed of this merged dataset; "
            f"its master seeds are {', '.join(map(str, have))}"
        )
    raise ResultsError(
        f"--master-seed {seed}: this run is not a merged dataset; "
        + (f"its one master seed is {have[0]}" if have else "its manifest names no master seed")
    )


def show_seed(manifest: dict, trials: pd.DataFrame, *frames: pd.DataFrame, seed: int | None = None) -> tuple:
    """(manifest, trials, *frames) of the one master seed that figures, replays and the viewer
    show, where (point, trial) must name one trial: `seed` (check_master_seed), else the
    manifest's own master_seed, else a merged dataset's first; the manifest with its
    master_seed set to the seed shown (a single run's as it is)."""
    check_master_seed(manifest, seed)
    shown, trials, *frames = one_seed(
        trials, *frames, seed=manifest.get("master_seed") if seed is None else seed
    )
    if shown is not None:
        manifest = {**manifest, "master_seed": shown}
    return (manifest, trials, *frames)


def figures_dir(manifest: dict | None, master_seed: int | None) -> str:
    """The default --dest under OUT: figures, or figures-seed{S} for a merged dataset's seed
    asked for by name (another seed's figures are not replaced)."""
    merged = bool((manifest or {}).get("master_seeds"))
    return "figures" if master_seed is None or not merged else f"figures-seed{master_seed}"


def figure_dest(out, dest, manifest: dict | None, master_seed: int | None) -> tuple[Path, str]:
    """The figure directory (`dest` as given, else OUT/figures_dir) and how a message names it:
    "--dest DIR" when given, else the default's path (cli.check_dest's `shown`)."""
    if dest is not None:
        return Path(dest), f"--dest {Path(dest)}"
    d = Path(out) / figures_dir(manifest, master_seed)
    return d, str(d)


def seeds_in(trials: pd.DataFrame) -> list[int]:
    """The master seeds a merged dataset's table holds, sorted ([] for a single run's)."""
    return sorted(int(s) for s in trials[MASTER_SEED].unique()) if MASTER_SEED in trials else []


def pooled_seeds(trials: pd.DataFrame, one_seed: str = "--master-seed S") -> str:
    """The header line of a table or report on a merged dataset's trials of several master
    seeds (analysis --by, --adequacy, and the notebook's): the seeds pooled and the points that
    have fewer of them, in the words of format_summary's between-seed lines, and how to read
    one seed's trials instead (`one_seed`: the command's option, the notebook's call); '' for
    one seed's trials."""
    seeds = seeds_in(trials)
    if len(seeds) < 2:
        return ""
    fewer: dict[tuple, list[int]] = {}
    for point, g in trials.groupby("point", sort=True):
        have = tuple(seeds_in(g))
        if list(have) != seeds:
            fewer.setdefault(have, []).append(int(point))
    where = "".join(
        f"; point{'s' if len(p) > 1 else ''} {spans(p)}: {_listed(h)} only" for h, p in fewer.items()
    )
    return (
        f"Merged runs: each row pools its point's master seeds ({_listed(seeds)}{where}); "
        f"{one_seed} reads one seed's trials"
    )


def _listed(xs) -> str:
    return ", ".join(map(str, xs))


def points_without_trials(manifest: dict, trials: pd.DataFrame) -> list[int]:
    """The grid points of `manifest` with no row in `trials` (of a merged dataset's seed shown:
    the points only its other seeds ran)."""
    have = set(trials["point"].astype(int))
    return [int(q["point"]) for q in manifest["points"] if int(q["point"]) not in have]


def _points_ran(manifest: dict, point: int, trials: pd.DataFrame) -> list[int] | None:
    """The grid points the master seed shown ran (`trials` and `manifest` as show_seed returns
    them) when it is a merged dataset's seed that ran none at `point` but some elsewhere; else
    None (a single run, or a seed with no trial at all: the caller's own error)."""
    seed = manifest.get("master_seed")
    if not manifest.get("master_seeds") or seed is None or (trials["point"] == point).any():
        return None
    return sorted(set(trials["point"].astype(int))) or None


def check_point_shown(manifest: dict, point: int, trials: pd.DataFrame) -> None:
    """ResultsError, one line naming the grid points the master seed shown ran, when `point`
    (a --point given) is not among them (`trials` and `manifest` as show_seed returns them): a
    merged dataset's seed that ran only other points would fail as 'no trials there'."""
    ran = _points_ran(manifest, point, trials)
    if ran is None:
        return
    seed = manifest["master_seed"]
    others = [int(s) for s in manifest["points"][point].get("master_seeds") or []]
    did = f" (master seed{'s' if len(others) > 1 else ''} {spans(others)} did)" if others else ""
    raise ResultsError(
        f"--point {point}: master seed {seed} ran no trials at grid point {point}{did}; it ran grid "
        f"point{'s' if len(ran) > 1 else ''} {spans(ran)}: choose one with --point"
    )


def point_shown(manifest: dict, trials: pd.DataFrame, point: int | None, what: str, note=None) -> int:
    """The grid point plots' snapshot, a replay or a viewer page is of: `point` when given
    (--point; check_point_shown checks it), else 0, or, where the master seed shown of a merged
    dataset ran no trials at point 0, the first it ran, said in one line, `note(line)` (default:
    a warning), with `what` naming what is of it ("the snapshot is of")."""
    if point is not None:
        return point
    ran = _points_ran(manifest, 0, trials)
    if ran is None:
        return 0
    tell(
        f"no --point given: master seed {manifest['master_seed']} ran no trials at grid point 0, so "
        f"{what} grid point {ran[0]}, the first it ran (choose another with --point)",
        note,
    )
    return ran[0]


def tell(line: str, note=None) -> None:
    """A reading command's note: `note(line)` (its one line on stderr), or from Python, where
    no `note` is given, a warning."""
    if note is None:
        import warnings

        warnings.warn(line, stacklevel=3)
    else:
        note(line)


def counted(n: int, what: str) -> str:
    """'1 run', '2 runs': a count and its noun, in the plural but for one."""
    return f"{n} {what}{'' if n == 1 else 's'}"


def spans(values: list[int]) -> str:
    """Sorted whole numbers as runs, '0..3, 7, 9..10': a long grid in a short line."""
    runs = []
    for v in values:
        if runs and v == runs[-1][1] + 1:
            runs[-1][1] = v
        else:
            runs.append([v, v])
    return ", ".join(str(a) if a == b else f"{a}..{b}" for a, b in runs)


def load_manifest(out: str | Path) -> dict:
    return io.read_json(Path(out) / io.MANIFEST)


MERGE_PROG = "python -m swarmvec.merge"  # merge.PROG; merge imports the engine's fingerprints


def _command_line(argv: list) -> str:
    """A manifest's `command` as a shell line: its first item is the program as typed
    ("python -m swarmvec.merge"), not one word to quote; the arguments are quoted."""
    return " ".join([str(argv[0]), *(shlex.quote(str(a)) for a in argv[1:])])


def describe_run(out: str | Path, manifest: dict) -> str:
    """What a run is and how to make it again, in a few lines (the notebook's header): its
    grid, master seed and `rerun`; of a merged dataset its master seeds (the one the paths
    and speed figures show; the tables, by-key and adequacy figures pool them), its trials
    per point under each seed, the merge command and each merged run's own command."""
    v, wall = manifest["versions"]["swarmvec"], manifest.get("wall_time_s")
    if not manifest.get("master_seeds"):
        return (
            f"{out}: {manifest['n_points']} grid points x {manifest['trials_per_point']} trials, "
            f"master seed {manifest['master_seed']}, swarmvec {v}, wall time {wall} s\n"
            f"re-run with: {manifest.get('rerun') or '(not recorded)'}"
        )
    seeds = master_seeds(manifest)
    runs = manifest.get("runs") or []
    lines = [
        f"{out}: a merge of {counted(len(runs), 'run')}, {counted(manifest['n_points'], 'grid point')}, "
        f"{counted(manifest['n_trials'], 'trial')}, master seeds {', '.join(map(str, seeds))} (the paths "
        f"and speed figures show master seed {seeds[0]}; the tables and the other figures pool the seeds), "
        f"swarmvec {v}"
    ]
    per_point = _trials_per_point(manifest)
    if per_point:
        lines.append(per_point)
    if manifest.get("command"):
        lines.append(f"merged with: {_command_line(manifest['command'])}")
    else:  # merged from Python: the command that makes the same dataset
        paths = " ".join(shlex.quote(str(r["path"])) for r in runs)
        lines.append(f"merged with: {MERGE_PROG} {paths} --into {shlex.quote(str(out))}")
    for r in runs:
        try:  # the merge keeps each run's manifest under runs/<R>/
            own = io.read_json(Path(out) / r["manifest"])
        except (KeyError, ResultsError):
            own = {}
        of = ", ".join(map(str, master_seeds(own))) or str(r.get("master_seed"))
        how = own.get("rerun") or (_command_line(own["command"]) if own.get("command") else "(not recorded)")
        lines.append(f"  {r['run']} (master seed{'s' if ',' in of else ''} {of}): {how}")
    return "\n".join(lines)


def _trials_per_point(manifest: dict) -> str | None:
    """A merged dataset's trials per grid point, in all and under each master seed, from its
    points' trials_per_seed (its trials_per_point is only the most any merged run ran), points
    alike said once: 'trials per point: point 0: 3 = 1 + 2 under master seeds 0, 1; point 1: 1
    under master seed 0'; None where a point does not say."""
    groups: dict[tuple, list[int]] = {}
    for q in manifest.get("points") or []:
        if not q.get("trials_per_seed"):
            return None
        counts = tuple(sorted((int(s), int(n)) for s, n in q["trials_per_seed"].items()))
        groups.setdefault(counts, []).append(int(q["point"]))

    def said(counts: tuple) -> str:
        seeds, ns = [s for s, _ in counts], [n for _, n in counts]
        if len(counts) == 1:
            return f"{ns[0]} under master seed {seeds[0]}"
        if len(set(ns)) == 1:
            return f"{sum(ns)} = {ns[0]} under each of master seeds {_listed(seeds)}"
        return f"{sum(ns)} = {' + '.join(map(str, ns))} under master seeds {_listed(seeds)}"

    if len(groups) == 1:
        return f"trials per point: {said(next(iter(groups)))} (every grid point)"
    return "trials per point: " + "; ".join(
        f"point{'s' if len(pts) > 1 else ''} {spans(pts)}: {said(c)}" for c, pts in groups.items()
    )


# ---- the summary ------------------------------------------------------------------------


def grid_columns(trials: pd.DataFrame) -> list[str]:
    """The grid columns of a trials table: everything that is not an id or a metric."""
    known = set(ID_COLUMNS) | {MASTER_SEED} | set(TRIAL_METRICS)
    return [c for c in trials.columns if c not in known and not c.startswith(OCC_PREFIX)]


def varying_columns(trials: pd.DataFrame) -> list[str]:
    """The grid columns that take more than one value in `trials` (the swept keys)."""
    return [c for c in grid_columns(trials) if trials[c].nunique(dropna=False) > 1]


def _sd(x: pd.Series) -> float:
    return float(x.std(ddof=1)) if len(x) > 1 else math.nan


# the config keys a point may set and still be the thesis set-up: the two the thesis varies,
# when the trials stop (sim.max_steps: a cap below the time limit shows as fewer successes) and
# what is recorded; the neighbour grid changes nothing but speed. Run settings (trials, seed,
# record, ...) are not among a manifest's differs_from_default at all.
THESIS_NEUTRAL_KEYS = frozenset(
    {"prey_mass", "recruit", "sim.max_steps", "record_every_s", "sim.grid_min_robots"}
)


def thesis_setup(point: dict) -> bool | None:
    """Whether a manifest's point is the thesis set-up: its config is the default config (no
    overrides: the thesis's strategy, scenario, arena, robots, prey and its start, and the
    calibrated constants) but for THESIS_NEUTRAL_KEYS. Read from the point's
    `differs_from_default` (manifest.differs_from_default, written since this was added);
    None where the manifest does not say (an older one)."""
    keys = point.get("differs_from_default")
    if not isinstance(keys, list):
        return None
    return all(k in THESIS_NEUTRAL_KEYS for k in keys)


def _thesis_setups(manifest: dict | None) -> dict[int, bool]:
    """thesis_setup of each point of a manifest that says (point -> bool)."""
    setups = {}
    for q in (manifest or {}).get("points") or []:
        known = thesis_setup(q)
        if known is not None:
            setups[int(q["point"])] = known
    return setups


def _thesis_row(row: dict, setup: bool | None = None) -> dict | None:
    """The thesis's numbers when the point is the thesis set-up (`setup`: thesis_setup of its
    manifest's point) at 3 or 4.5 kg and 5 robots. setup=None (no manifest, or an older one):
    decided by the grid columns alone (strategy, controller), so what was given one value
    (not a grid column) is taken for the thesis's."""
    if setup is False:
        return None
    m = float(row["prey_mass"])
    mass = next((k for k in THESIS_SUCCESS if math.isclose(m, k)), None)
    if mass is None or int(row.get("n_robots", 5)) != 5:
        return None
    for key in ("strategy", "controller"):
        if key in row and row[key] != "thesis":
            return None
    k, n = THESIS_SUCCESS[mass]
    ref = dict(THESIS[(mass, bool(row["recruit"]))])
    lo, hi = stats.wilson(k, n)
    return {"success": f"{k}/{n}", "success_rate": k / n, "success_ci_lo": lo, "success_ci_hi": hi, **ref}


def _point_stats(g: pd.DataFrame, confidence: float) -> dict:
    """The statistics of one grid point's trials (see `summary`)."""
    ok = g[g["success"].astype(bool)]
    k, n = len(ok), len(g)
    lo, hi = stats.wilson(k, n, confidence) if n else (math.nan, math.nan)
    row = {
        "n_trials": n,
        "n_success": k,
        "success_rate": k / n if n else math.nan,
        "success_ci_lo": lo,
        "success_ci_hi": hi,
        "path_length_sd_m": _sd(ok["path_length_m"]),
        "transport_time_sd_s": _sd(ok["transport_time_s"]),
        "transport_time_min_s": ok["transport_time_s"].min(),
        "transport_time_max_s": ok["transport_time_s"].max(),
    }
    for col, name, unit in (
        ("path_length_m", "path_length", "_m"),
        ("path_efficiency", "path_efficiency", ""),
        ("transport_time_s", "transport_time", "_s"),
    ):
        _, mean, lo, hi = stats.mean_ci(ok[col], confidence)
        key = "path_efficiency" if name == "path_efficiency" else f"{name}_mean{unit}"
        row.update({key: mean, f"{name}_ci_lo{unit}": lo, f"{name}_ci_hi{unit}": hi})
    return row


def summary(
    trials: pd.DataFrame, confidence: float = stats.CONFIDENCE, manifest: dict | None = None
) -> pd.DataFrame:
    """One row per grid point: success count/total and rate with its Wilson interval; over
    the successful trials, path length mean and sd, path efficiency (mean), transport time
    mean, sd, min and max (thesis Tables 4.3, 4.4), each mean with its Student t interval
    (`*_ci_lo*`, `*_ci_hi*`, at `confidence`); `thesis_*` columns hold the thesis's numbers
    where the point is its set-up (3 or 4.5 kg, recruitment on or off, 5 robots, and with
    the run's `manifest` every other key as the default config has it: thesis_setup), else
    NaN (`thesis_success`: "48/50" or missing). Without a manifest (or with one older than
    differs_from_default) only the grid columns are looked at. A merged dataset
    (swarmvec.merge: a `master_seed` column) is pooled over the master seeds of each point,
    and SEED_COLUMNS give the spread between seeds: n_seeds, the least, most and sd of the
    seeds' success rates and of their mean transport times (summary_by_seed: one row per
    point and seed); its `attrs["master_seeds"]` are the seeds pooled (a figure's title says them)."""
    grid = grid_columns(trials)
    setups = _thesis_setups(manifest)
    rows = []
    for point, g in trials.groupby("point", sort=True):
        row = {"point": int(point), **{c: g[c].iloc[0] for c in grid}, **_point_stats(g, confidence)}
        ref = _thesis_row(row, setups.get(int(point)))
        row["thesis_success"] = ref["success"] if ref else None
        for c in STAT_COLUMNS[2:] + ["success_ci_lo", "success_ci_hi"]:
            row[f"thesis_{c}"] = ref[c] if ref and c in ref else math.nan
        if MASTER_SEED in g:
            row.update(_seed_spread(g))
        rows.append(row)
    df = pd.DataFrame(rows)
    for c in ("n_trials", "n_success"):
        df[c] = df[c].astype(np.int64)
    if MASTER_SEED in trials:  # the seeds pooled, for a figure's title (plots.fig_by_key)
        df.attrs["master_seeds"] = seeds_in(trials)
    return df


SEED_COLUMNS = [
    "n_seeds",
    "seed_success_rate_min",
    "seed_success_rate_max",
    "seed_success_rate_sd",
    "seed_transport_time_mean_min_s",
    "seed_transport_time_mean_max_s",
    "seed_transport_time_mean_sd_s",
]


def _seed_spread(g: pd.DataFrame) -> dict:
    """How one point's answer varies between master seeds: the success rate and the mean
    transport time (over successful trials) of each seed, their least, most and sd."""
    rates, means = [], []
    for _, gs in g.groupby(MASTER_SEED, sort=True):
        ok = gs["success"].astype(bool)
        rates.append(float(ok.mean()))
        means.append(float(gs.loc[ok, "transport_time_s"].mean()) if ok.any() else math.nan)
    r, m = pd.Series(rates), pd.Series(means)
    return dict(zip(SEED_COLUMNS, [len(rates), r.min(), r.max(), _sd(r), m.min(), m.max(), _sd(m.dropna())]))


def summary_by_seed(trials: pd.DataFrame, confidence: float = stats.CONFIDENCE) -> pd.DataFrame:
    """`summary` for each (grid point, master seed) of a merged dataset: one row each, the
    master seed after the point (a single run: its rows with its seed)."""
    if MASTER_SEED not in trials:
        return summary(trials, confidence)
    parts = []
    for seed, g in trials.groupby(MASTER_SEED, sort=True):
        s = summary(g.drop(columns=[MASTER_SEED]), confidence)
        s.insert(1, MASTER_SEED, seed)
        parts.append(s)
    return (
        pd.concat(parts, ignore_index=True)
        .sort_values(["point", MASTER_SEED], kind="stable")
        .reset_index(drop=True)
    )


# ---- effects of a swept key, paired by trial seed ----------------------------------------


def numeric_metrics(trials: pd.DataFrame) -> list[str]:
    """The metrics of `trials` that a difference can be taken of: numbers, not flags or words."""
    return [
        c
        for c in trials.columns
        if (c in TRIAL_METRICS or c.startswith(OCC_PREFIX))
        and pd.api.types.is_numeric_dtype(trials[c])
        and not pd.api.types.is_bool_dtype(trials[c])
    ]


# the metrics of a transport (thesis 4.3: over the trials that reached the nest); a trial
# that did not has a partial path, not a transport's
TRANSPORT_METRICS = ("transport_time_s", "path_length_m", "path_efficiency")


def _longest(t: pd.Series) -> np.ndarray:
    """Values with the missing ones (never transported, never discovered) as +inf: slower,
    longer and less efficient than any there is."""
    return np.where(np.isnan(t.to_numpy(np.float64)), np.inf, t.to_numpy(np.float64))


def _metric_of(g: pd.DataFrame, metric: str) -> pd.Series:
    """`metric` of each trial of `g`, NaN where it has none: a transport metric of a trial
    that never reached the nest."""
    if metric in TRANSPORT_METRICS and "transported" in g:
        return g[metric].where(g["transported"].astype(bool))
    return g[metric]


def paired_effect(
    trials: pd.DataFrame, key: str, metric: str = "transport_time_s", confidence: float = stats.CONFIDENCE
) -> pd.DataFrame:
    """What changing `key` from one value to the next (in sorted order; words in the order
    swept: strategy=thesis,random_walk is thesis -> random_walk) does, for every
    setting of the other grid keys. Trial k of every grid point has the same seed (same
    start poses and noise draws, rng.derive_trial_seed), so trial k at one value is paired
    with trial k at the next: one row per (setting, neighbouring values) with

      n_trials, n_pairs        trials at both values; pairs where both have `metric` (a
                               transport's, TRANSPORT_METRICS: where both reached the nest)
      diff_mean, diff_sd       of metric(to) - metric(from) over those pairs
      diff_ci_lo, diff_ci_hi   Student t interval of the mean difference (n_pairs - 1 df)
      success_from, success_to successes (within the time limit) among the n_trials
      a_slower                 Vargha-Delaney A = P(a trial at `to` has the larger metric
                               (takes longer) than one at `from`) over the n_trials, a trial
                               without it (never transported, never discovered) counted as
                               the largest (slowest)
      a_magnitude              negligible | small | medium | large (Vargha and Delaney)
      point_from, point_to     the grid points paired (whose labels say what recruit did there)

    Empty when `key` takes fewer than two values; ResultsError, naming what there is, when
    `key` is not a grid column or `metric` not a numeric metric of `trials`."""
    # a typo is said, not answered with the empty frame of a one-valued key
    check_key(trials, key, "key")
    metrics = numeric_metrics(trials)
    if metric not in metrics:
        raise ResultsError(
            f"metric {metric}: not a numeric metric of the trials; one of {', '.join(metrics)}"
        )
    if trials[key].nunique() < 2:
        return pd.DataFrame()
    others = [c for c in grid_columns(trials) if c != key]
    # trial k under one master seed starts alike at every point (a merged dataset's seeds)
    pair = [MASTER_SEED, "trial"] if MASTER_SEED in trials else "trial"
    rows = []
    groups = trials.groupby(others, sort=True, dropna=False) if others else [((), trials)]
    for setting, g in groups:
        setting = setting if isinstance(setting, tuple) else (setting,)
        values = _in_order(g, key)
        for a, b in zip(values, values[1:]):
            ga = g[g[key] == a].set_index(pair)
            gb = g[g[key] == b].set_index(pair)
            both = ga.index.intersection(gb.index)
            if len(both) == 0:
                continue
            va = _metric_of(ga, metric).loc[both]
            vb = _metric_of(gb, metric).loc[both]
            d = (vb - va).dropna()
            n, mean, lo, hi = stats.mean_ci(d, confidence)
            A = stats.vargha_delaney(_longest(vb), _longest(va))
            rows.append(
                {
                    **dict(zip(others, setting)),
                    "key": key,
                    "from": a,
                    "to": b,
                    "n_trials": len(both),
                    "n_pairs": n,
                    "diff_mean": mean,
                    "diff_sd": _sd(d),
                    "diff_ci_lo": lo,
                    "diff_ci_hi": hi,
                    "success_from": int(ga.loc[both, "success"].sum()),
                    "success_to": int(gb.loc[both, "success"].sum()),
                    "a_slower": A,
                    "a_magnitude": stats.a_magnitude(A),
                    "point_from": int(ga["point"].iloc[0]),
                    "point_to": int(gb["point"].iloc[0]),
                }
            )
    return pd.DataFrame(rows)


PAIRED_COLUMNS = [
    "key",
    "from",
    "to",
    "n_trials",
    "n_pairs",
    "diff_mean",
    "diff_sd",
    "diff_ci_lo",
    "diff_ci_hi",
    "success_from",
    "success_to",
    "a_slower",
    "a_magnitude",
    "point_from",
    "point_to",
]


def paired_effects(
    trials: pd.DataFrame,
    keys: list[str] | None = None,
    metric: str = "transport_time_s",
    confidence: float = stats.CONFIDENCE,
) -> pd.DataFrame:
    """paired_effect of each of `keys` (default: the swept keys) in one frame, empty when
    none has two values. `from` and `to` keep each key's own values: concatenated as they
    are, a number's and a flag's make one float column (recruit as 0.0/1.0)."""
    keys = varying_columns(trials) if keys is None else list(keys)
    parts = [paired_effect(trials, k, metric, confidence) for k in keys]
    parts = [e.astype({"from": object, "to": object}) for e in parts if not e.empty]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def recruit_effect(
    trials: pd.DataFrame, confidence: float = stats.CONFIDENCE, no_recruit: dict | None = None
) -> pd.DataFrame:
    """The effect of recruitment on the transport time: `paired_effect` of `recruit` (time
    with - without), one row per setting of the other grid keys, in the columns
    n_pairs, time_diff_mean_s, time_diff_sd_s, time_diff_ci95_lo_s, time_diff_ci95_hi_s
    (Student t; ci90 at confidence=0.9, and so on), success_on, success_off, n_trials,
    a_slower, a_magnitude, point_on, point_off
    (the grid points paired: format_recruit_effect's words follow their notes). The points of
    `no_recruit` (no_recruitment of the run's manifest) with strategies without recruitment are
    left out: recruit=on and off run the same controller there, there is no effect to show
    (those whose strategy is unknown stay)."""
    if no_recruit:
        trials = trials[~trials["point"].isin(_no_effect(no_recruit))]
    e = paired_effect(trials, "recruit", confidence=confidence)
    if e.empty:
        return e
    e = e.rename(
        columns={
            "diff_mean": "time_diff_mean_s",
            "diff_sd": "time_diff_sd_s",
            "diff_ci_lo": f"time_diff_ci{_level(confidence)}_lo_s",
            "diff_ci_hi": f"time_diff_ci{_level(confidence)}_hi_s",
            "success_from": "success_off",
            "success_to": "success_on",
            "point_from": "point_off",
            "point_to": "point_on",
        }
    )
    return e.drop(columns=["key", "from", "to"])


def _level(confidence: float) -> str:
    """A confidence as the per cent in a column's name: 0.95 -> '95', 0.995 -> '99.5'."""
    return f"{round(confidence * 100, 6):g}"


# recruit_effect's columns at the default confidence
RECRUIT_EFFECT_COLUMNS = [
    "n_pairs",
    "time_diff_mean_s",
    "time_diff_sd_s",
    "time_diff_ci95_lo_s",
    "time_diff_ci95_hi_s",
    "success_on",
    "success_off",
    "n_trials",
    "a_slower",
    "a_magnitude",
    "point_on",
    "point_off",
]


# ---- what `recruit` means at a grid point ------------------------------------------------


# the start of the note of a point whose strategy is not known (recruitment_note, no_recruitment):
# its label says what recruit was set to, not what it did (recruit_label)
RECRUITMENT_UNKNOWN = "recruitment unknown"


def recruitment_note(point: dict) -> str | None:
    """Why `recruit` changes nothing at a grid point (a manifest's point: its config, grid
    and overrides), e.g. 'random_walk has no recruitment'; None where it may change
    something. `recruit` acts only through the strategy's transitions marked `recruit:
    true/false` (strategies.py): a strategy without them runs the same controller with
    recruit=on and off. Read from the strategy file in the config (no Numba). A point whose
    config (or its strategy's states) the manifest does not record (an older or a foreign
    manifest): 'recruitment unknown: ...', not a guess either way (recruitment_unknown)."""
    spec = (point.get("config") or {}).get("strategy")
    if not isinstance(spec, dict) or not isinstance(spec.get("states"), dict):
        return f"{RECRUITMENT_UNKNOWN}: its manifest records no strategy of this point"
    states = [d for d in spec["states"].values() if isinstance(d, dict)]
    if any(isinstance(t, dict) and "recruit" in t for d in states for t in d.get("transitions") or []):
        return None
    name = _strategy_name(point)
    if any(d.get("recruitment") is True for d in states):  # it recruits whatever recruit says
        return f"{name} ignores recruit"
    return f"{name} has no recruitment"


def _strategy_name(point: dict) -> str:
    """The strategy option a point composed (its grid value, else its last strategy=
    override), or 'its strategy' (the default's, changed by overrides of its states)."""
    if isinstance((point.get("grid") or {}).get("strategy"), str):
        return point["grid"]["strategy"]
    for o in reversed(point.get("overrides") or []):
        k, _, v = str(o).partition("=")
        if k.lstrip("+~") == "strategy" and v:
            return v
    return "its strategy"


def no_recruitment(manifest: dict, trials: pd.DataFrame | None = None) -> dict[int, str]:
    """The grid points of a run (its manifest) where `recruit` has no effect or where that is
    not known, each with recruitment_note's words: their rows and labels say so (recruit_label),
    and recruit_effect and adequacy leave out the ones without an effect (not the unknown: a
    difference there is measured, not assumed away). With `trials`, their points that no point
    of the manifest describes (a manifest listing none; none readable, as {}) are unknown too."""
    notes, listed = {}, set()
    for q in manifest.get("points") or []:
        listed.add(int(q["point"]))
        note = recruitment_note(q)
        if note is not None:
            notes[int(q["point"])] = note
    for g in [] if trials is None else sorted(set(trials["point"].astype(int)) - listed):
        notes[g] = f"{RECRUITMENT_UNKNOWN}: no manifest describes this point"
    return notes


def recruitment_unknown(note: str | None) -> bool:
    """Whether a recruitment_note says the point's strategy is not known (not: has no effect)."""
    return bool(note) and note.startswith(RECRUITMENT_UNKNOWN)


def _no_effect(no_recruit: dict | None) -> list[int]:
    """The points of `no_recruit` where recruit is known to have no effect."""
    return [g for g, note in (no_recruit or {}).items() if not recruitment_unknown(note)]


def recruit_label(recruit, note: str | None = None, short: bool = False) -> str:
    """'with recruitment' / 'without recruitment'; where `recruit` has no effect (`note`:
    recruitment_note's reason) 'recruit=on (no effect: random_walk has no recruitment)', or
    with short=True 'recruit=on (no effect)' (a figure's title: the strategy is named beside);
    where the point's strategy is not known 'recruit=on (recruitment unknown: ...)', short
    'recruit=on (recruitment unknown)': what it was set to, not what it did."""
    if recruitment_unknown(note):
        return f"{_kv('recruit', recruit)} ({RECRUITMENT_UNKNOWN if short else note})"
    if note:
        return f"{_kv('recruit', recruit)} (no effect{'' if short else ': ' + note})"
    return "with recruitment" if bool(recruit) else "without recruitment"


def _note(row, no_recruit: dict | None) -> str | None:
    """The no_recruitment note of a row's point (a row with a `point`), or None."""
    if not no_recruit or "point" not in row or pd.isna(row["point"]):
        return None
    return no_recruit.get(int(row["point"]))


def point_label(row, cols: list[str], no_recruit: dict | None = None) -> str:
    """A grid point in words for figures and lists: '3 kg, with recruitment, n_robots=8';
    at a point of `no_recruit` (no_recruitment of the run's manifest; the row's `point`)
    '3 kg, recruit=on (no effect), strategy=random_walk' (short: a panel's title; the
    summary's Strategy column gives the reason)."""
    parts = []
    for c in cols:
        v = row[c]
        if c == "prey_mass":
            parts.append(f"{number(v)} kg")
        elif c == "recruit":
            parts.append(recruit_label(v, _note(row, no_recruit), short=True))
        else:
            parts.append(_kv(c, v))
    return ", ".join(parts)


def _where(r: pd.Series, cols) -> str:
    return ", ".join(_kv(c, r[c]) for c in cols)


def _kv(c: str, v) -> str:
    return f"{c}={_value(c, v)}"


def _value(c: str, v) -> str:
    """A grid value as the command line sets it: recruit on / off (not True / False), a float
    without trailing zeros."""
    if c == "recruit":
        return "on" if bool(v) else "off"
    return number(v)


def _pair_note(r, no_recruit: dict | None, cols=("point_from", "point_to")) -> str | None:
    """The no_recruitment note of what a row of paired_effect (recruit_effect: `cols` point_on,
    point_off) compares: recruitment unknown where either of its grid points' is, else the note
    both share (None where they differ or have none)."""
    notes = [_note({"point": r.get(c)}, no_recruit) for c in cols]
    unknown = [n for n in notes if recruitment_unknown(n)]
    return unknown[0] if unknown else notes[0] if notes[0] == notes[1] else None


def format_recruit_effect(e: pd.DataFrame, no_recruit: dict | None = None) -> str:
    """recruit_effect as text lines ('' when there is nothing to pair). no_recruit: as
    format_summary's; where some pair's grid point has recruitment unknown, the lines say what
    recruit was set to (time at recruit=on - at recruit=off), not with / without recruitment,
    and mark those pairs."""
    if e.empty:
        return ""
    notes = [_pair_note(r, no_recruit, ("point_on", "point_off")) for _, r in e.iterrows()]
    unknown = [recruitment_unknown(n) for n in notes]
    on, off, slower, why = "with", "without", "with recruitment", ""
    if any(unknown):  # what recruit was set to: what it did is not known there
        on, off, slower = "at recruit=on", "at recruit=off", "at recruit=on"
        known = "; ".join(dict.fromkeys(n.partition(": ")[2] for n, u in zip(notes, unknown) if u))
        why = f"; {RECRUITMENT_UNKNOWN} where marked ({known})"
    # the interval's level, from its columns' names (recruit_effect)
    lo = next(c for c in e.columns if c.startswith("time_diff_ci") and c.endswith("_lo_s"))
    level = lo[len("time_diff_ci") : -len("_lo_s")]
    hi = f"time_diff_ci{level}_hi_s"
    lines = [
        f"Recruitment effect, paired by trial seed (time {on} - {off}, over trials transported in "
        f"both; {level} % t interval; A = P(slower {slower})){why}:"
    ]
    fixed = {*RECRUIT_EFFECT_COLUMNS, lo, hi}
    for (_, r), u in zip(e.iterrows(), unknown):
        where = _where(r, [c for c in e.columns if c not in fixed])
        where += f" ({RECRUITMENT_UNKNOWN})" if u else ""
        diff = _diff(r["time_diff_mean_s"], r[lo], r[hi], r["n_pairs"], f"{level} % CI ")
        lines.append(
            f"  {where}: {diff}; "
            f"{_a(r['a_slower'], r['a_magnitude'])}; "
            f"success {int(r['success_on'])}/{int(r['n_trials'])} {on}, "
            f"{int(r['success_off'])}/{int(r['n_trials'])} {off}"
        )
    return "\n".join(lines)


# ---- text helpers ------------------------------------------------------------------------


def _missing(x) -> bool:
    return x is None or (isinstance(x, float) and math.isnan(x))


def _f(x, fmt: str) -> str:
    return "-" if _missing(x) else format(x, fmt)


NO_PAIRS = "no pairs to compare"


def _a(a, magnitude) -> str:
    """'A = 0.62 (small)'; in words when there is no A (a NaN read as '- (nan)')."""
    return f"A: {NO_PAIRS}" if _missing(a) else f"A = {a:.2f} ({magnitude})"


NO_TRANSPORTED = "no transported pairs"


def _diff(mean, lo, hi, n_pairs, ci: str = "") -> str:
    """'+3.1 s [CI -1.0, +7.2] over 4 pairs' (ci names the interval); in words when no pair
    was transported at both or one pair gives no interval (a NaN read as '- s -')."""
    n = int(n_pairs)
    if _missing(mean) or n == 0:
        return NO_TRANSPORTED
    pairs = f"over {n} pair{'s' if n != 1 else ''}"
    if _missing(lo) or _missing(hi):
        return f"{mean:+.1f} s {pairs}, too few for an interval"
    return f"{mean:+.1f} s [{ci}{lo:+.1f}, {hi:+.1f}] {pairs}"


def _pm(mean, sd, fmt: str) -> str:
    if _missing(mean):
        return "-"
    if _missing(sd):  # one value has no sd: '± -' read as a dash in the cell
        return f"{mean:{fmt}} (one trial)"
    return f"{mean:{fmt}} ± {sd:{fmt}}"


def _ci(lo, hi, fmt: str, scale: float = 1.0, unit: str = "") -> str:
    if _missing(lo) or _missing(hi):
        return "-"
    if unit:
        return f"{lo * scale:{fmt}}–{hi * scale:{fmt}}{unit}"
    return f"[{lo * scale:{fmt}}, {hi * scale:{fmt}}]"


def _table(rows: list[list[str]], heads: int = 2) -> list[str]:
    """Left-aligned columns; a rule under the `heads` header rows."""
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in rows]
    lines.insert(heads, "-" * len(max(lines, key=len)))
    return lines


def summary_grid_columns(s: pd.DataFrame) -> list[str]:
    """The grid columns of a summary (or by_key) table."""
    known = set(STAT_COLUMNS) | set(CI_COLUMNS) | set(SEED_COLUMNS) | {"point", MASTER_SEED}
    return [c for c in s.columns if c not in known and not c.startswith("thesis_")]


def format_summary(s: pd.DataFrame, no_recruit: dict | None = None) -> str:
    """The summary as text: Tables 4.3 and 4.4 side by side with 95 % intervals, one line
    per grid point and, where the point matches the thesis's set-up, a 'thesis' line under it.
    no_recruit: no_recruitment of the run's manifest, whose points' Strategy reads
    'recruit=on (no effect: ...)' instead of 'with recruitment'."""
    extra = [c for c in summary_grid_columns(s) if c not in ("prey_mass", "recruit") and s[c].nunique() > 1]
    head1 = [
        "Prey mass",
        "Strategy",
        *extra,
        "Success",
        "95 % CI",
        "Path length (m)",
        "Path",
        "Transport time (s)",
        "",
        "",
        "",
    ]
    head2 = [
        "",
        "",
        *[""] * len(extra),
        "",
        "",
        "mean ± sd",
        "efficiency",
        "mean ± sd",
        "95 % CI of mean",
        "min",
        "max",
    ]
    body = []
    for _, r in s.iterrows():
        body.append(
            [
                f"m = {r['prey_mass']:g} kg",
                recruit_label(r["recruit"], _note(r, no_recruit)),
                *[_kv(c, r[c]) for c in extra],
                f"{r['n_success']}/{r['n_trials']} ({100 * r['success_rate']:.0f}%)",
                _ci(r["success_ci_lo"], r["success_ci_hi"], ".0f", 100, "%"),
                _pm(r["path_length_mean_m"], r["path_length_sd_m"], ".2f"),
                _f(r["path_efficiency"], ".3f"),
                _pm(r["transport_time_mean_s"], r["transport_time_sd_s"], ".1f"),
                _ci(r["transport_time_ci_lo_s"], r["transport_time_ci_hi_s"], ".1f"),
                _f(r["transport_time_min_s"], ".1f"),
                _f(r["transport_time_max_s"], ".1f"),
            ]
        )
        # pd.notna: pandas 3 stores a missing string as NaN, which is truthy
        if pd.notna(r.get("thesis_success")):
            body.append(
                [
                    "",
                    "  thesis",
                    *[""] * len(extra),
                    f"{r['thesis_success']}* ({100 * r['thesis_success_rate']:.0f}%)",
                    _ci(r["thesis_success_ci_lo"], r["thesis_success_ci_hi"], ".0f", 100, "%"),
                    _pm(r["thesis_path_length_mean_m"], r["thesis_path_length_sd_m"], ".3f"),
                    _f(r["thesis_path_efficiency"], ".3f"),
                    _pm(r["thesis_transport_time_mean_s"], r["thesis_transport_time_sd_s"], ".1f"),
                    "-",
                    _f(r["thesis_transport_time_min_s"], ".1f"),
                    _f(r["thesis_transport_time_max_s"], ".1f"),
                ]
            )
    notes = [
        "Path length, efficiency and transport time over the successful trials "
        "(transported within sim.time_limit_s_per_kg x prey mass).",
        "95 % CI: Wilson score interval of the success rate; Student t interval of the mean transport time.",
    ]
    if s["thesis_success"].notna().any():
        notes.append(
            "* thesis: successes of 50 trials per prey mass, both strategies together (thesis 4.3.1)."
        )
    if "n_seeds" in s and s["n_seeds"].max() > 1:
        notes += [
            "",
            "Merged runs: each row pools its point's master seeds; between the seeds (least-most, and sd):",
        ]
        label_cols = [c for c in summary_grid_columns(s) if s[c].nunique() > 1] or ["prey_mass"]
        for _, r in s.iterrows():
            label = point_label(r, label_cols, no_recruit)
            if int(r["n_seeds"]) == 1:  # an sd of one value is nan: say what it is
                notes.append(f"  {label}: one seed, so no spread; success {100 * r['success_rate']:.0f}%")
                continue
            if math.isnan(r["seed_transport_time_mean_min_s"]):
                time = "no successful trial"
            elif math.isnan(r["seed_transport_time_mean_sd_s"]):
                time = (
                    f"mean transport time {r['seed_transport_time_mean_min_s']:.1f} s "
                    f"(one seed with a successful trial: no spread)"
                )
            else:
                time = (
                    f"mean transport time {r['seed_transport_time_mean_min_s']:.1f}-"
                    f"{r['seed_transport_time_mean_max_s']:.1f} s (sd "
                    f"{_f(r['seed_transport_time_mean_sd_s'], '.1f')} s)"
                )
            notes.append(
                f"  {label}: {int(r['n_seeds'])} seeds; success "
                f"{100 * r['seed_success_rate_min']:.0f}-"
                f"{100 * r['seed_success_rate_max']:.0f}% (sd "
                f"{100 * r['seed_success_rate_sd']:.1f} pp); {time}"
            )
    return "\n".join(_table([head1, head2, *body]) + [""] + notes)


# ---- one swept key -------------------------------------------------------------------------


def check_key(trials: pd.DataFrame, key: str, label: str = "key") -> None:
    """ResultsError unless `key` is a grid column of `trials`, naming the ones it has
    (the message names `key` after `label`: the option or argument it came as; the
    command passes "--by")."""
    grid = grid_columns(trials)
    if key not in grid:
        swept = varying_columns(trials)
        raise ResultsError(
            f"{label} {key}: not a grid column of this run; its grid columns are "
            f"{', '.join(grid)}" + (f" (swept: {', '.join(swept)})" if swept else "")
        )


def by_key(
    trials: pd.DataFrame, key: str, confidence: float = stats.CONFIDENCE, manifest: dict | None = None
) -> pd.DataFrame:
    """The summary (with the run's `manifest`, as summary's) ordered along `key`: the other
    swept keys first (one series each), then `key`; ResultsError when `key` is not a grid column
    (naming the argument `key`: the command checks --by itself, before it prints)."""
    check_key(trials, key, "key")
    series = [c for c in varying_columns(trials) if c != key]
    s = summary(trials, confidence, manifest)
    return s.sort_values([*series, key], kind="stable", key=lambda v: _sweep_rank(v, s)).reset_index(
        drop=True
    )


def _is_word(v: pd.Series) -> bool:
    return not (pd.api.types.is_numeric_dtype(v) or pd.api.types.is_bool_dtype(v))


def _sweep_rank(v: pd.Series, frame: pd.DataFrame) -> pd.Series:
    """A column to sort by: numbers and flags as they are, words (strategy=thesis,obstacles)
    by the grid point they first appear at: the order they were swept in, the first as typed
    the baseline."""
    if not _is_word(v):
        return v
    first = frame.assign(_v=v.to_numpy()).groupby("_v", sort=False)["point"].min()
    return v.map(first)


def _in_order(g: pd.DataFrame, key: str) -> list:
    """The values of `key` in `g`: numbers and flags sorted, words in the order swept."""
    if not _is_word(g[key]):
        return sorted(g[key].unique())
    return list(g.sort_values("point", kind="stable")[key].drop_duplicates())


def _grid_cell(r, c: str, no_recruit: dict | None) -> str:
    """A grid value in a table's cell: recruit as the summary's Strategy column says it
    (recruit_label), any other as the command line sets it (_value: 3, not 3.0)."""
    return recruit_label(r[c], _note(r, no_recruit)) if c == "recruit" else _value(c, r[c])


def format_by_key(s: pd.DataFrame, key: str, no_recruit: dict | None = None) -> str:
    """by_key's table as text: success with its Wilson interval, mean transport time and
    path efficiency with their t intervals, per value of `key`; recruit in the summary's words
    (recruit_label, with no_recruit as format_summary's)."""
    series = [c for c in summary_grid_columns(s) if c != key and s[c].nunique() > 1]
    rows = [
        [*series, key, "Success", "95 % CI", "Transport time (s)", "95 % CI", "Path efficiency", "95 % CI"],
        [*[""] * (len(series) + 1), "", "", "mean", "of mean", "mean", "of mean"],
    ]
    for _, r in s.iterrows():
        rows.append(
            [
                *[_grid_cell(r, c, no_recruit) for c in [*series, key]],
                f"{r['n_success']}/{r['n_trials']} ({100 * r['success_rate']:.0f}%)",
                _ci(r["success_ci_lo"], r["success_ci_hi"], ".0f", 100, "%"),
                _f(r["transport_time_mean_s"], ".1f"),
                _ci(r["transport_time_ci_lo_s"], r["transport_time_ci_hi_s"], ".1f"),
                _f(r["path_efficiency"], ".3f"),
                _ci(r["path_efficiency_ci_lo"], r["path_efficiency_ci_hi"], ".3f"),
            ]
        )
    return "\n".join(
        [
            f"Along {key} (95 % CI: Wilson for success, Student t for the means over successful trials):",
            *_table(rows),
        ]
    )


# ---- have I run enough trials? ---------------------------------------------------------

SUCCESS_TARGET = 0.05  # a success-rate interval of +-5 percentage points
TIME_TARGET = 0.05  # a mean-time interval of +-5 % of the mean


def _label(row, cols, note: str | None = None) -> str:
    """Grid values as the command line sets them, 'prey_mass=3, recruit=on'; recruit with what is
    known of it where its point has a no_recruitment `note`: 'recruit=on (recruitment unknown)'."""
    return (
        ", ".join(
            recruit_label(row[c], note, short=True) if c == "recruit" and note else _kv(c, row[c])
            for c in cols
        )
        or "all trials"
    )


def adequacy(
    trials: pd.DataFrame, confidence: float = stats.CONFIDENCE, no_recruit: dict | None = None
) -> dict:
    """Whether more trials would change the answer. Trial k's seed depends only on the
    master seed and k, so a run's first n trials of each point are exactly the run with
    trials=n: the estimates on nested subsets n = 5, 10, 20, ... show how the intervals
    narrow as trials grow. Returns

      growth       per point and n: success rate with its Wilson interval, mean transport
                   time with its t interval (over the successful ones of the n trials)
      needed       per point: trials for a +-5 pp success interval and for a mean-time
                   interval of +-5 % (from the rates and spreads seen so far)
      comparisons  paired_effect of every swept key with all trials and with the first
                   half: `resolved` (the interval excludes 0), `settled` (half the trials
                   gave the same sign and the same resolved-or-not), `pairs_to_resolve`
                   (pairs for 80 % power at a true difference of the size seen)
      swept        the swept grid columns (the labels of the points)
      merged       whether the trials hold several master seeds (a merged dataset: its
                   first n trials are trial 0 of every seed, then trial 1, ...)
      master_seeds those seeds, sorted ([] for a single run's trials)
      no_recruit   the notes given (no_recruitment), whose points the report labels so
    The points of `no_recruit` (no_recruitment) with strategies without recruitment are left
    out of the recruit comparisons, as of recruit_effect: recruit=on and off run the same
    controller there, so there is no difference to resolve (an unknown strategy's stay).
    """
    grid = grid_columns(trials)
    swept = varying_columns(trials)
    growth, needed = [], []
    order = ["trial", MASTER_SEED] if MASTER_SEED in trials else ["trial"]
    for point, g in trials.groupby("point", sort=True):
        g = g.sort_values(order, kind="stable")  # trial k of every seed before trial k + 1
        base = {"point": int(point), **{c: g[c].iloc[0] for c in grid}}
        for n in stats.nested_sizes(len(g)):
            st = _point_stats(g.iloc[:n], confidence)
            growth.append(
                {
                    **base,
                    "n": n,
                    **{
                        k: st[k]
                        for k in (
                            "n_success",
                            "success_rate",
                            "success_ci_lo",
                            "success_ci_hi",
                            "transport_time_mean_s",
                            "transport_time_ci_lo_s",
                            "transport_time_ci_hi_s",
                        )
                    },
                }
            )
        st = _point_stats(g, confidence)
        n, k = st["n_trials"], st["n_success"]
        n_success = stats.n_for_wilson_halfwidth(st["success_rate"], SUCCESS_TARGET, confidence)
        # successful trials for the mean-time target, then trials at this success rate
        n_ok = (
            stats.n_for_halfwidth(
                st["transport_time_sd_s"], TIME_TARGET * st["transport_time_mean_s"], confidence
            )
            if k > 1
            else math.nan
        )
        n_time = math.ceil(n_ok / st["success_rate"]) if math.isfinite(n_ok) else math.nan
        needed.append(
            {
                **base,
                "n_trials": n,
                "n_success": k,
                "success_halfwidth": (st["success_ci_hi"] - st["success_ci_lo"]) / 2,
                "time_halfwidth_s": (st["transport_time_ci_hi_s"] - st["transport_time_ci_lo_s"]) / 2,
                "trials_for_success_target": n_success,
                "trials_for_time_target": n_time,
            }
        )
    comps = []
    ranked = trials.sort_values(["point", *order], kind="stable")
    half = ranked[
        ranked.groupby("point").cumcount() < ranked.groupby("point")["trial"].transform("count") // 2
    ]
    for key in varying_columns(trials):
        of, of_half = trials, half
        if key == "recruit" and no_recruit:
            of = trials[~trials["point"].isin(_no_effect(no_recruit))]
            of_half = half[~half["point"].isin(_no_effect(no_recruit))]
        full = paired_effect(of, key, confidence=confidence)
        if full.empty:
            continue
        part = paired_effect(of_half, key, confidence=confidence) if len(of_half) else pd.DataFrame()
        where = [c for c in full.columns if c not in PAIRED_COLUMNS]
        halves = {tuple(h[c] for c in [*where, "from", "to"]): h for _, h in part.iterrows()}
        for _, r in full.iterrows():
            row = r.to_dict()
            h = halves.get(tuple(r[c] for c in [*where, "from", "to"]))
            for c in ("n_pairs", "diff_mean", "diff_ci_lo", "diff_ci_hi", "a_slower", "a_magnitude"):
                row[f"half_{c}"] = h[c] if h is not None else math.nan
            row["where"] = _label(r, [c for c in where if c in swept], _pair_note(r, no_recruit))
            row["resolved"] = bool(r["diff_ci_lo"] > 0 or r["diff_ci_hi"] < 0)
            # settled: half the trials gave the same answer (the sign, resolved or not)
            row["settled"] = bool(
                h is not None
                and np.sign(h["diff_mean"]) == np.sign(r["diff_mean"])
                and bool(h["diff_ci_lo"] > 0 or h["diff_ci_hi"] < 0) == row["resolved"]
            )
            # pairs whose interval would exclude 0, 8 times in 10, for a true difference of
            # this mean and sd (the paired t test's 80 % power)
            row["pairs_to_resolve"] = (
                stats.n_for_power(r["diff_sd"], r["diff_mean"], confidence) if r["n_pairs"] > 1 else math.nan
            )
            comps.append(row)
    return {
        "swept": swept,
        "merged": MASTER_SEED in trials,
        "master_seeds": seeds_in(trials),
        "growth": pd.DataFrame(growth),
        "needed": pd.DataFrame(needed),
        "comparisons": pd.DataFrame(comps),
        "no_recruit": dict(no_recruit or {}),
    }


def format_adequacy(rep: dict) -> str:
    """adequacy's report as text; recruit at a point of its no_recruit as the summary's labels
    say it (recruit_label: 'recruit=on (recruitment unknown)')."""
    growth, needed, comps, swept = rep["growth"], rep["needed"], rep["comparisons"], rep["swept"]
    no_recruit = rep.get("no_recruit")
    nested = (
        "the first n trials of each point, taken trial by trial across its master seeds "
        "(trial 0 of every seed, then trial 1, ...)"
        if rep.get("merged")
        else "the first n trials of each point (the run with trials=n: a trial's seed depends "
        "only on the master seed and its index)"
    )
    lines = [f"Have I run enough trials? Estimates on {nested}; 95 % intervals.", ""]
    rows = [["point", "", "n", "success", "95 % CI", "mean time (s)", "95 % CI"]]
    for _, r in growth.iterrows():
        rows.append(
            [
                str(int(r["point"])),
                _label(r, swept, _note(r, no_recruit)),
                str(int(r["n"])),
                f"{100 * r['success_rate']:.0f}%",
                _ci(r["success_ci_lo"], r["success_ci_hi"], ".0f", 100, "%"),
                _f(r["transport_time_mean_s"], ".1f"),
                _ci(r["transport_time_ci_lo_s"], r["transport_time_ci_hi_s"], ".1f"),
            ]
        )
    lines += _table(rows, heads=1)
    lines += [
        "",
        f"Trials per point for a success interval of ±{100 * SUCCESS_TARGET:.0f} pp and "
        f"a mean-time interval of ±{100 * TIME_TARGET:.0f} % (from what this run saw):",
    ]
    for _, r in needed.iterrows():
        k = int(r["n_success"])
        # a mean time's interval needs two transported trials ('±- s' and '~-' before)
        time_now = (
            f"±{r['time_halfwidth_s']:.1f} s"
            if not _missing(r["time_halfwidth_s"])
            else f"no mean-time interval ({'one transported trial' if k == 1 else 'no transported trials'})"
        )
        time_for = (
            f"~{r['trials_for_time_target']:.0f} for ±{100 * TIME_TARGET:.0f} %"
            if not _missing(r["trials_for_time_target"])
            else f"too few transported trials to estimate how many for ±{100 * TIME_TARGET:.0f} %"
            if k < 2
            else f"no spread in the transport times to estimate how many for ±{100 * TIME_TARGET:.0f} %"
        )
        label = _label(r, swept, _note(r, no_recruit))
        lines.append(
            f"  point {int(r['point'])} ({label}): now ±{100 * r['success_halfwidth']:.0f} pp "
            f"and {time_now} with {int(r['n_trials'])}; "
            f"~{r['trials_for_success_target']:.0f} for ±{100 * SUCCESS_TARGET:.0f} pp, {time_for}"
        )
    if len(comps):
        lines += [
            "",
            "Neighbouring grid points, paired by trial seed (time at the second value "
            "- at the first, over pairs transported in both; A = P(slower at the second "
            "value), never transported = slowest):",
        ]
        for _, r in comps.iterrows():
            if not r["resolved"] and not _missing(r["pairs_to_resolve"]):
                verdict = (
                    f"not resolved: ~{r['pairs_to_resolve']:.0f} pairs would resolve "
                    f"a true difference of this size 8 times in 10"
                )
            elif not r["resolved"]:  # NaN: fewer than 2 pairs, or a mean difference of 0
                verdict = (
                    "not resolved: too few pairs to estimate how many would resolve it"
                    if r["n_pairs"] < 2
                    else "not resolved: no difference seen, so no number of pairs to resolve one"
                )
            elif r["settled"]:
                verdict = "resolved, as with half the trials: more trials are unlikely to change it"
            else:
                verdict = "resolved, but not with half the trials: more trials may change it"
            at = f" at {r['where']}" if r["where"] != "all trials" else ""
            # no row of the half (e.g. one trial a point: the half has none): its A is NaN
            half_diff = NO_TRANSPORTED if _missing(r["half_diff_mean"]) else f"{r['half_diff_mean']:+.1f} s"
            half = (
                NO_PAIRS
                if _missing(r["half_a_slower"])
                else f"{half_diff}, {_a(r['half_a_slower'], r['half_a_magnitude'])}"
            )
            # recruit off -> on where what it did is not known: said, as the points' labels say it
            unknown = r["key"] == "recruit" and recruitment_unknown(_pair_note(r, no_recruit))
            lines.append(
                f"  {r['key']} {_value(r['key'], r['from'])} -> {_value(r['key'], r['to'])}"
                f"{f' ({RECRUITMENT_UNKNOWN})' if unknown else ''}{at}: "
                f"{_diff(r['diff_mean'], r['diff_ci_lo'], r['diff_ci_hi'], r['n_pairs'])}, "
                f"{_a(r['a_slower'], r['a_magnitude'])}; half: {half}"
                f" -> {verdict}"
            )
    return "\n".join(lines)


# ---- the command -----------------------------------------------------------------------


def _one_seed_head(manifest: dict | None, trials: pd.DataFrame, seed: int) -> str:
    """The line above what analysis prints of one master seed of a merged dataset (naming the
    grid points it has no trials at: they have no row); '' for a run that is not merged."""
    if not (manifest or {}).get("master_seeds"):
        return ""
    missing = points_without_trials(manifest, at_seed(trials, seed))
    lacks = (
        f"; grid point{'s' if len(missing) > 1 else ''} {spans(missing)}: no trials under it, so no row"
        if missing
        else ""
    )
    return (
        f"Master seed {seed} only (--master-seed), of this merged dataset's master seeds "
        f"{_listed(master_seeds(manifest))}{lacks}"
    )


def headed(head: str, text: str) -> str:
    """`text` under the line `head` (pooled_seeds: the command's and the notebook's), alone when ''."""
    return f"{head}\n{text}" if head else text


def main(argv: list[str] | None = None) -> int:
    ap = cli.Parser(
        prog=PROG,
        description="The thesis-style summary of a results directory with 95 % "
        "intervals; optionally along one swept key (table and plots) and a trial-count report.",
    )
    ap.add_argument("out", help="results directory of a sweep")
    ap.add_argument(
        "--by",
        metavar="KEY",
        help="a grid column (e.g. n_robots, prey_mass, "
        "robot.motor.gear_ratio): print the table along it and plot the metrics "
        "against it with 95 %% error bars (OUT/figures/by-KEY.FORMAT)",
    )
    ap.add_argument(
        "--adequacy",
        action="store_true",
        help="report whether more trials would "
        "change the answer, and plot the interval widths against the trials",
    )
    ap.add_argument(
        "--dest",
        type=cli.path,
        help="where to write figures (default OUT/figures; OUT/figures-seed{S} with --master-seed)",
    )
    ap.add_argument("--format", default="png", choices=("png", "pdf", "svg"))
    ap.add_argument("--dpi", type=cli.dpi, default=200, help="raster resolution (default 200)")
    ap.add_argument(
        "--master-seed",
        type=int,
        metavar="S",
        help="of a merged dataset, read only master seed S's trials (default: every seed's, pooled)",
    )
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return int(e.code or 0)
    try:
        trials, _ = load(args.out)
        try:
            manifest = load_manifest(args.out)
        except ResultsError as e:  # tables without a (readable) manifest: the grid columns alone
            manifest = None
            if (Path(args.out) / io.MANIFEST).exists():  # say so: it was taken for none, silently
                why = f"{e}; the tables are read on their grid columns alone"
                print(note_line(PROG, why), file=sys.stderr)
        head, shown = "", None
        if args.master_seed is not None:
            check_master_seed(manifest or {}, args.master_seed)
            head = _one_seed_head(manifest, trials, args.master_seed)
            # one seed of a merged dataset: its figures' titles name it, as plots' do
            shown = args.master_seed if (manifest or {}).get("master_seeds") else None
            # without the column the seed's trials read as its own run's (one seed: no spread)
            trials = at_seed(trials, args.master_seed).drop(columns=MASTER_SEED, errors="ignore")
        if args.by is not None:
            check_key(trials, args.by, "--by")
        dest, where = figure_dest(args.out, args.dest, manifest, args.master_seed)
        # before the tables are printed: a failure after them reads as a finished report
        if args.dest or args.by is not None or args.adequacy:
            cli.check_dest(dest, where)
    except ResultsError as e:
        print(error_line(PROG, e), file=sys.stderr)
        return 2
    no_recruit = no_recruitment(manifest or {}, trials)
    if head:
        print(head + "\n")
    print(format_summary(summary(trials, manifest=manifest), no_recruit))
    effect = format_recruit_effect(recruit_effect(trials, no_recruit=no_recruit), no_recruit)
    if effect:
        print("\n" + effect)
    if args.by is None and not args.adequacy:
        return 0
    from . import plots  # matplotlib only when a figure is asked for

    pooled = pooled_seeds(trials)  # a merged dataset's seeds pooled: said above each
    try:
        if args.by is not None:
            s = by_key(trials, args.by, manifest=manifest)
            print("\n" + headed(pooled, format_by_key(s, args.by, no_recruit)))
            fig = plots.fig_by_key(s, args.by, no_recruit, seed=shown)
            print(plots.save(fig, dest, f"by-{args.by}", args.format, args.dpi))
        if args.adequacy:
            rep = adequacy(trials, no_recruit=no_recruit)
            print("\n" + headed(pooled, format_adequacy(rep)))
            fig = plots.fig_adequacy(rep, no_recruit, seed=shown)
            print(plots.save(fig, dest, "adequacy", args.format, args.dpi))
    except OSError as e:
        print(error_line(PROG, f"{where}: cannot write the figure ({e.strerror or e})"), file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
