"""The strategies against the thesis's, paired by trial seed: success with Wilson intervals,
transport time with paired differences and t intervals; a markdown table and a figure.

    python experiments/compare_strategies.py [--trials 40] [--masses 3,4.5] [--seed 0]
        [--arms thesis,thesis_off,occlusion,stagnation,decide_recruit]
        [--scenarios thesis,obstacles,polygon,large:20] [--out DIR]

Every arm (a strategy file with its recruit setting) runs the same trials: trial k of every
arm and prey mass has the same seed (rng.derive_trial_seed(seed, k)), hence the same start
poses, so differences between arms are paired trial by trial. The reference arm is the
thesis's strategy with recruitment (the thesis's own set-up); for each other arm and cell:

- success: transported within the time limit (thesis 4.3.1), k/n with the Wilson interval,
  and the paired difference in success rate (mean of the per-seed differences of the 0/1
  outcomes, with its t interval);
- transport time of the trials that succeeded, mean with its t interval, and the paired
  difference (arm - reference) over the seeds where both succeeded, with its t interval.

--scenarios takes names of the `scenario` config group (each scenario's arms form one block
of the table), each optionally with its own number of trials, NAME:TRIALS (a large swarm's
trials cost far more); without it only the thesis arena runs. A scenario whose file sets its
own `prey_mass` (`large`: 9 kg, a prey that needs more pushers) runs at that mass, the
others at --masses.
While it runs, each arm's trials are saved as they finish under OUT/runs/SCENARIO/ARM: a
comparison stopped midway (Ctrl-C, a kill) and run again with the same arguments resumes
where it stopped, losing nothing computed; OUT/runs is deleted once the tables are written.
Writes OUT/trials.parquet (every trial of every arm), OUT/summary.csv, OUT/table.md and
OUT/figure.png; OUT is results/compare_strategies unless --out says otherwise, never the
committed study by default. The committed study is regenerated with

    python experiments/compare_strategies.py --trials 100 --scenarios thesis,obstacles,polygon,large:10 \
        --out experiments/studies/compare_strategies
"""

from __future__ import annotations

import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import swarmvec
from swarmvec import cli, stats
from swarmvec.config import conf_dir
from swarmvec.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
# where a run writes without --out (as the study scripts': results/NAME); the committed study,
# experiments/studies/compare_strategies, only when --out names it
DEFAULT_OUT = Path("results") / "compare_strategies"
# OUT/runs/SCENARIO/ARM: each arm's run while the comparison runs (an interrupted comparison
# resumes from them); deleted once OUT's tables are written
RUNS = "runs"
# label -> overrides; the first arm is the reference
ARMS = {
    "thesis": ["strategy=thesis", "recruit=on"],
    "thesis_off": ["strategy=thesis", "recruit=off"],
    "occlusion": ["strategy=occlusion"],
    "stagnation": ["strategy=stagnation"],
    "decide_recruit": ["strategy=decide_recruit", "recruit=on"],
}
ABOUT = {
    "thesis": "thesis ch. 3, recruitment on",
    "thesis_off": "thesis ch. 3, recruitment off",
    "occlusion": "occlusion-based (Chen et al. 2015)",
    "stagnation": "stagnation recovery (Kube & Bonabeau 2000)",
    "decide_recruit": "decide to recruit (thesis 5.2)",
}


def own_mass(scenario: str) -> float | None:
    """The prey mass a scenario's file sets (None: it leaves the mass to the sweep)."""
    from omegaconf import OmegaConf

    return OmegaConf.load(conf_dir() / "scenario" / f"{scenario}.yaml").get("prey_mass")


def run_arm(
    overrides: list[str], trials: int, seed: int, keep: Path | None = None
) -> tuple[pd.DataFrame, bool]:
    """One arm's trials (one batch), and whether they were found saved. With `keep`, its
    run's directory: the trials are saved there as they finish, so a comparison stopped
    midway and run again with the same arguments resumes the arm (swarmvec's resume), and
    an arm that finished there is read back, not run again (when its run is this one: the
    same configs, trials, seed and code, api.finished_here; another is refused in one
    line)."""
    if keep is None:
        return swarmvec.run(overrides, trials=trials, seed=seed)[0], False
    from swarmvec import api

    plan = api.plan_of(overrides)
    settings = api.settle(plan, {"trials": trials, "seed": seed, "out": str(keep)}, defaults={"quiet": True})
    done = api.finished_here(plan, settings)
    if done is not None:
        return done[0], True
    earlier = keep.exists()
    try:
        return api.execute(plan, settings, read_back="trials").trials, False
    except ConfigError as e:
        if not earlier:
            raise
        raise ConfigError(
            f"{e} (it is an earlier comparison's, of other arguments or code: delete "
            f"{keep.parent.parent} to start afresh, or give another --out)"
        ) from None


def run_arms(
    arms: list[str],
    masses: list[float],
    trials: int,
    seed: int,
    scenarios: list[tuple[str | None, int]],
    keep: Path | None = None,
) -> pd.DataFrame:
    """Every trial of every arm, scenario and mass (one batch per arm and scenario);
    scenarios: (name or None for the thesis arena, trials per cell); keep: a directory for
    each arm's run (keep/SCENARIO/ARM, run_arm), None to keep nothing."""
    frames = []
    for sc, n in scenarios:
        own = own_mass(sc) if sc is not None else None
        for arm in arms:
            ov = list(ARMS[arm])
            if own is None:
                ov.append("prey_mass=" + ",".join(f"{m:g}" for m in masses))
            if sc is not None:
                ov.append(f"scenario={sc}")
            t0 = time.perf_counter()
            tr, kept = run_arm(ov, n, seed, None if keep is None else keep / (sc or "thesis") / arm)
            took = "saved by an earlier run" if kept else f"in {time.perf_counter() - t0:.0f} s"
            print(f"  {sc or 'thesis arena'} / {arm}: {len(tr)} trials {took}", file=sys.stderr)
            tr = tr.drop(columns=[c for c in tr.columns if c.startswith("occ_")])
            tr.insert(0, "arm", arm)
            tr.insert(1, "scenario", sc or "thesis")
            frames.append(tr)
    return pd.concat(frames, ignore_index=True)


def summarise(t: pd.DataFrame, ref: str) -> pd.DataFrame:
    """One row per scenario, mass and arm; paired against arm `ref` on the same seeds."""
    rows = []
    for (sc, m), cell in t.groupby(["scenario", "prey_mass"], sort=False):
        base = cell[cell["arm"] == ref].set_index("seed")
        for arm, a in cell.groupby("arm", sort=False):
            a = a.set_index("seed")
            k, n = int(a["success"].sum()), len(a)
            lo, hi = stats.wilson(k, n)
            ok = a.loc[a["success"], "transport_time_s"]
            _, tm, tlo, thi = stats.mean_ci(ok)
            seeds = a.index.intersection(base.index)
            ds = a.loc[seeds, "success"].astype(float) - base.loc[seeds, "success"].astype(float)
            _, dsm, dslo, dshi = stats.mean_ci(ds)
            both = seeds[a.loc[seeds, "success"].to_numpy() & base.loc[seeds, "success"].to_numpy()]
            dt = a.loc[both, "transport_time_s"] - base.loc[both, "transport_time_s"]
            nd, dtm, dtlo, dthi = stats.mean_ci(dt)
            rows.append(
                {
                    "scenario": sc,
                    "prey_mass": m,
                    "arm": arm,
                    "trials": n,
                    "successes": k,
                    "success_rate": k / n,
                    "success_lo": lo,
                    "success_hi": hi,
                    "d_success": dsm,
                    "d_success_lo": dslo,
                    "d_success_hi": dshi,
                    "time_mean_s": tm,
                    "time_lo_s": tlo,
                    "time_hi_s": thi,
                    "pairs_both_succeeded": nd,
                    "d_time_s": dtm,
                    "d_time_lo_s": dtlo,
                    "d_time_hi_s": dthi,
                    "recruitments_mean": float(a["recruitments"].mean()),
                    "mean_pushers": float(a["mean_pushers"].mean()),
                }
            )
    return pd.DataFrame(rows)


def _ci(m, lo, hi, fmt="{:.0f}", signed=False) -> str:
    if not np.isfinite(m):
        return "–"

    def f(v):
        t = fmt.format(v)
        if t.lstrip("-").strip("0.") == "":  # rounds to zero: no sign
            return t.lstrip("-")
        return ("+" + t) if signed and v > 0 else t

    if not (np.isfinite(lo) and np.isfinite(hi)):
        return f(m)
    return f"{f(m)} [{f(lo)}, {f(hi)}]"


def markdown(s: pd.DataFrame, ref: str, trials: int, seed: int) -> str:
    lines = [
        f"Strategies compared on the same trial seeds in every cell (master seed {seed}; "
        f"{trials} trials per cell unless the success column says otherwise), "
        f"paired against `{ref}`; 95 % intervals: Wilson for success, t for means and paired "
        f"differences. Time: transport time of the successful trials; Δ time over the seeds "
        f"where both the arm and `{ref}` succeeded (n pairs).",
        "",
    ]
    for (sc, m), cell in s.groupby(["scenario", "prey_mass"], sort=False):
        lines += [
            f"### scenario {sc}, prey {m:g} kg",
            "",
            "| arm | strategy | success | Δ success vs " + ref + " | time (s) | Δ time (s), n pairs "
            "| recruitments | pushers |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for _, r in cell.iterrows():
            succ = f"{r.successes}/{r.trials} = {r.success_rate:.2f} [{r.success_lo:.2f}, {r.success_hi:.2f}]"
            dsucc = "–" if r.arm == ref else _ci(r.d_success, r.d_success_lo, r.d_success_hi, "{:.2f}", True)
            dt = _ci(r.d_time_s, r.d_time_lo_s, r.d_time_hi_s, "{:.0f}", True)
            dtime = "–" if r.arm == ref else f"{dt}, n = {r.pairs_both_succeeded}"
            lines.append(
                f"| `{r.arm}` | {ABOUT.get(r.arm, r.arm)} | {succ} | {dsucc} | "
                f"{_ci(r.time_mean_s, r.time_lo_s, r.time_hi_s)} | {dtime} | "
                f"{r.recruitments_mean:.2f} | {r.mean_pushers:.2f} |"
            )
        lines.append("")
    return "\n".join(lines)


def figure(s: pd.DataFrame, ref: str, dest: Path) -> None:
    """Per cell (columns): success with Wilson intervals; transport time of the successes;
    the paired time difference against `ref`, with t intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = list(s.groupby(["scenario", "prey_mass"], sort=False))
    fig, axes = plt.subplots(3, len(cells), figsize=(4.2 * len(cells), 8.6), squeeze=False, sharex=True)

    def bars(ax, x, m, lo, hi, **kw):
        ax.errorbar(x, m, yerr=[m - lo, hi - m], fmt=kw.pop("fmt", "o"), capsize=3, **kw)

    for j, ((sc, m), cell) in enumerate(cells):
        x = np.arange(len(cell))
        ax = axes[0, j]
        bars(ax, x, cell["success_rate"], cell["success_lo"], cell["success_hi"])
        ax.set_ylim(min(0.5, float(cell["success_lo"].min()) - 0.05), 1.02)
        ax.set_title(f"scenario {sc}, prey {m:g} kg")
        ax.set_ylabel("success rate\n(Wilson 95 %)")
        bars(axes[1, j], x, cell["time_mean_s"], cell["time_lo_s"], cell["time_hi_s"], fmt="s", color="C1")
        axes[1, j].set_ylabel("transport time of\nsuccesses, s (t 95 %)")
        ax = axes[2, j]
        other = (cell["arm"] != ref).to_numpy()
        pairs = cell["pairs_both_succeeded"].to_numpy()
        paired = other & (pairs >= 2)  # a t interval needs two pairs
        bars(
            ax,
            x[paired],
            cell.loc[paired, "d_time_s"],
            cell.loc[paired, "d_time_lo_s"],
            cell.loc[paired, "d_time_hi_s"],
            fmt="D",
            color="C2",
        )
        single = other & (pairs == 1)
        if single.any():  # one pair: its difference, hollow, without an interval
            ax.plot(
                x[single],
                cell.loc[single, "d_time_s"],
                "D",
                mfc="none",
                color="C2",
                label="one pair, no interval",
            )
            ax.legend(fontsize=7, loc="best")
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_ylabel(f"paired time difference\nvs {ref}, s (t 95 %)")
        ax.set_xticks(x, cell["arm"], rotation=30, ha="right")
    fig.tight_layout()
    fig.savefig(dest, dpi=120)
    plt.close(fig)


def parse_masses(text: str) -> tuple[list[float], str | None]:
    """The prey masses of --masses ("3,4.5"), and what is wrong with the text (None: nothing)."""
    masses = []
    for item in text.split(","):
        try:
            m = float(item)
        except ValueError:
            m = math.nan
        if not (math.isfinite(m) and m > 0):
            return [], f"{item.strip() or repr(item)} is not a prey mass in kg"
        masses.append(m)
    return masses, None


def main(argv=None) -> int:
    ap = cli.ScriptParser(__file__, description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=cli.whole(1), default=40)
    ap.add_argument("--masses", default="3,4.5")
    ap.add_argument("--seed", type=cli.SEED, default=0)
    ap.add_argument("--arms", default=",".join(ARMS))
    ap.add_argument(
        "--scenarios", default=None, help="names of the scenario config group (default: the thesis arena)"
    )
    ap.add_argument(
        "--out",
        default=str(DEFAULT_OUT),
        help=f"default: {DEFAULT_OUT}; the committed study: --out experiments/studies/compare_strategies",
    )
    a = ap.parse_args(argv)
    arms = a.arms.split(",")
    bad = [x for x in arms if x not in ARMS]
    if bad:
        return ap.fail(f"--arms {bad[0]}: unknown; arms: {', '.join(ARMS)}")
    masses, why = parse_masses(a.masses)
    twice = next((x for i, x in enumerate(arms) if x in arms[:i]), None)
    for wrong, text in [
        (why is not None, f"--masses {a.masses}: {why}"),
        (twice is not None, f"--arms {a.arms}: {twice} is given twice"),
    ]:
        if wrong:  # one line, before anything runs or is written
            return ap.fail(text)
    scenarios: list[tuple[str | None, int]] = [(None, a.trials)]
    if a.scenarios:
        if not (conf_dir() / "scenario").is_dir():
            return ap.fail("--scenarios: this checkout has no scenario config group (conf/scenario/)")
        known = sorted(f.stem for f in (conf_dir() / "scenario").glob("*.yaml"))
        scenarios = []
        for item in a.scenarios.split(","):
            name, _, n = item.partition(":")
            if name not in known:
                return ap.fail(f"--scenarios {name}: unknown scenario; known: {', '.join(known)}")
            if n and not (n.isdigit() and int(n) > 0):
                return ap.fail(f"--scenarios {item}: trials must be a whole number > 0 (NAME:TRIALS)")
            scenarios.append((name, int(n) if n else a.trials))
    out = Path(a.out)
    keep = out / RUNS
    try:
        t = run_arms(arms, masses, a.trials, a.seed, scenarios, keep)
        out.mkdir(parents=True, exist_ok=True)
        s = summarise(t, arms[0])
        t.to_parquet(out / "trials.parquet", index=False)
        s.to_csv(out / "summary.csv", index=False)
        text = markdown(s, arms[0], a.trials, a.seed)
        given = argv if argv is not None else sys.argv[1:]
        cmd = "python experiments/compare_strategies.py " + " ".join(given)
        (out / "table.md").write_text(f"<!-- {cmd.strip()} -->\n" + text + "\n")
        figure(s, arms[0], out / "figure.png")
    except ConfigError as e:  # what the simulator refuses (one line, as the sweep's)
        return ap.fail(e)
    except KeyboardInterrupt:  # Ctrl-C: every trial finished so far is kept under OUT/runs
        saved = f"the finished trials are kept in {keep}" if keep.exists() else "nothing saved"
        print(f"compare_strategies: interrupted; {saved}; run the same command to resume", file=sys.stderr)
        return 130
    shutil.rmtree(keep, ignore_errors=True)  # trials.parquet holds them all now
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
