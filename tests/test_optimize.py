"""swarmvec.optimize: search space, objectives, seeds, resume, bad input, and one small
run of the real engine whose best.yaml the sweep takes and reproduces bit for bit.

Most tests inject tests/optim_synthetic.runner (closed-form metrics of the candidate
and the trial seed) so that the optimiser runs without the engine."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import optim_synthetic as syn
import pandas as pd
import pytest
import runs
from conftest import compose

import swarmvec
import swarmvec.optimize as opt
from swarmvec import objectives as O
from swarmvec import search as S
from swarmvec.errors import ConfigError
from swarmvec.rng import derive_trial_seed

ROOT = Path(__file__).resolve().parent.parent
A, W = "controller.prepare.alpha_behind_deg", "controller.recruitment.wait_timeout_s"


# ---- the search space -------------------------------------------------------------------


def test_space_from_dict_text_yaml_and_mapping(tmp_path, cfg):
    text = "{controller.prepare.alpha_behind_deg:[20,60], n_robots:[3,8]}"
    f = tmp_path / "space.yaml"
    f.write_text("controller.prepare.alpha_behind_deg: [20, 60]\nn_robots: [3, 8]\n")
    nested = tmp_path / "nested.yaml"
    nested.write_text("controller:\n  prepare:\n    alpha_behind_deg: [20, 60]\nn_robots: [3, 8]\n")
    for spec in (text, str(f), str(nested), {A: [20, 60], "n_robots": [3, 8]}):
        sp = S.parse(spec, [cfg])
        assert sp.keys == (A, "n_robots")
        assert sp.lo.tolist() == [20.0, 3.0] and sp.hi.tolist() == [60.0, 8.0]
        assert sp.integer.tolist() == [False, True]  # the schema's n_robots: int
        # conf/'s values
        assert sp.x0.tolist() == [cfg["controller"]["prepare"]["alpha_behind_deg"], cfg["n_robots"]]


def test_space_start_is_the_overridden_value():
    sp = S.parse({A: [20, 60]}, [compose(f"{A}=30")])
    assert sp.x0.tolist() == [30.0]


def test_space_values_round_ints_and_configure_validates(cfg):
    sp = S.parse({A: [20, 60], "n_robots": [3, 8]}, [cfg])
    assert sp.values([33.3, 4.6]) == {A: 33.3, "n_robots": 5}
    assert sp.values([99.0, 0.0]) == {A: 60.0, "n_robots": 3}  # clipped into the box
    c = sp.configure(cfg, [33.3, 6.4])
    assert c["controller"]["prepare"]["alpha_behind_deg"] == 33.3
    assert c["n_robots"] == 6 and isinstance(c["n_robots"], int)
    assert cfg["n_robots"] == 5  # the base is not touched


@pytest.mark.parametrize(
    "spec, words",
    [
        ("{controller.prepare.alpha_behnd_deg:[20,60]}", "did you mean controller.prepare.alpha_behind_deg"),
        ("{controller.prepare.alpha_behind_deg:[60,20]}", "bounds reversed"),
        ("{controller.prepare.alpha_behind_deg:[30,30]}", "empty interval"),
        ("{controller.prepare.alpha_behind_deg:[20]}", "two numbers"),
        ("{controller.prepare.alpha_behind_deg:[a,60]}", "two numbers"),
        ("{recruit:[0,1]}", "true/false"),
        ("{robot.sideways:[0,1]}", "a choice of names"),
        ("{strategy:[0,1]}", "not a single number"),
        ("{arena.start_x_m:[1,2]}", "not a single number"),
        ("{controller.prepare:[1,2]}", "a group of keys"),
        ("{trials:[1,5]}", "setting of the run"),
        ("{n_robots:[2.5,8]}", "whole-number bounds"),
        ("{controller.prepare.alpha_behind_deg:[170,175]}", "does not hold the start"),  # conf/: 50
        ("{controller.walk.speed:[0.5,1.5]}", "must be in [0, 1]"),  # a corner the engine refuses
        ("{}", "empty"),
        ("{controller.prepare.alpha_behind_deg:[20,60]", "cannot parse"),
        ("no/such/file.yaml", "neither"),
    ],
)
def test_space_bad_input_names_the_key(cfg, spec, words):
    with pytest.raises(ConfigError) as e:
        S.parse(spec, [cfg])
    assert words in str(e.value) and "\n" not in str(e.value)


def test_space_refuses_a_swept_key(cfg):
    with pytest.raises(ConfigError, match="also swept"):
        S.parse({"prey_mass": [3, 5]}, [cfg], grid_keys=("prey_mass",))


# ---- objectives and intervals -----------------------------------------------------------


def _trials(times, limit=300.0, eff=1.2):
    t = np.asarray(times, dtype=float)
    ok = np.isfinite(t) & (t <= limit)
    return pd.DataFrame(
        {
            "point": 0,
            "trial": np.arange(len(t)),
            "seed": np.arange(len(t)),
            "success": ok,
            "transport_time_s": t,
            "time_limit_s": limit,
            "path_length_m": 13.0,
            "path_efficiency": eff,
        }
    )


def test_per_trial_objectives_closed_form():
    t = _trials([100.0, 200.0, np.nan, 350.0])  # the last two failed (limit 300 s)
    assert O.score("time", [t]) == pytest.approx((100 + 200 + 300 + 300) / 4)
    assert O.score("success", [t]) == pytest.approx(0.5)
    assert O.score("efficiency", [t]) == pytest.approx((1.2 + 1.2 + 2.0 + 2.0) / 4)
    m = O.point_metrics(t)
    assert m["n_success"] == 2 and m["transport_time_mean_s"] == pytest.approx(150.0)
    # two points: the mean over all their trials
    assert O.score("time", [t, _trials([50.0, 50.0, 50.0, 50.0])]) == pytest.approx((900 + 200) / 8)


def test_fit_discrepancy_by_hand():
    t = _trials([180.0, 200.0, 220.0, np.nan])
    target = {"transport_time_s": {"mean": 186.7, "sd": 25.6, "n": 24}, "success": {"k": 24, "n": 25}}
    q = 24.5 / 26
    z_time = (200.0 - 186.7) / (25.6 / math.sqrt(24))
    z_succ = (0.75 - 24 / 25) / math.sqrt(q * (1 - q) / 25)
    assert O.discrepancy([t], [target]) == pytest.approx(z_time**2 + z_succ**2)
    # no successful trial: each mean term counts z = 10
    none = _trials([np.nan, np.nan])
    assert O.z_scores(none, target)["transport_time_s"] == O.MISSING_Z


def test_bounds_are_one_sided_and_agree_with_the_bootstrap_form():
    t = _trials([180.0, 200.0, 220.0, np.nan])
    t["wall_touched"] = [True, False, False, False]  # a share of 0.25
    t["line_dev_max_m"] = [0.5, 0.9, 1.4, 3.0]  # median 1.15
    bounds = O.straightness_bounds(4)
    z = O.z_scores(t, bounds)
    assert z["wall_touched"] == pytest.approx((0.25 - 0.10) / math.sqrt(0.09 / 4))
    assert z["line_dev_max_m"] == pytest.approx((1.15 - 1.0) / 0.1)
    # within the bounds: no cost at all
    t["wall_touched"] = False
    t["line_dev_max_m"] = [0.2, 0.4, 0.6, 3.0]
    assert O.z_scores(t, bounds) == {"wall_touched": 0.0, "line_dev_max_m": 0.0}
    # the resampled form (validation's bootstrap) gives the same at the identity resample
    t["line_dev_max_m"] = [0.5, 0.9, 1.4, 3.0]
    target = {**bounds, "transport_time_s": {"mean": 186.7, "sd": 25.6, "n": 24}}
    got = O._fit_point(t, target, np.arange(4)[None, :])[0]
    assert got == pytest.approx(O.discrepancy([t], [target]))
    with pytest.raises(ConfigError, match="a bound must be"):
        O.load_targets([{"match": {"prey_mass": 3.0}, "wall_touched": {"at_most": 0.1}}])


def test_thesis_targets_and_matching(cfg):
    table = O.thesis_targets()
    assert len(table) == 4
    row = next(r for r in table if r["match"] == {"prey_mass": 4.5, "recruit": False})
    assert row["transport_time_s"] == {"mean": 320.8, "sd": 62.7, "n": 22}
    assert row["success"] == {"k": 22, "n": 25}
    got = O.match_targets(table, [compose("prey_mass=4.5", "recruit=off")], ["p"])
    assert got[0]["path_length_m"]["mean"] == 13.43
    with pytest.raises(ConfigError, match="no target entry"):
        O.match_targets(table, [compose("prey_mass=4")], ["prey_mass=4"])


def test_targets_yaml_and_its_errors(tmp_path):
    f = tmp_path / "t.yaml"
    f.write_text(
        "- match: {prey_mass: 3.0}\n  transport_time_s: {mean: 200, sd: 20, n: 25}\n"
        "  success: {k: 20, n: 25}\n"
    )
    assert O.load_targets(str(f))[0]["success"] == {"k": 20, "n": 25}
    for bad, words in (
        ([{"match": {}}], "needs match"),
        ([{"match": {"prey_mass": 3}, "speed": {"mean": 1}}], "unknown target metric"),
        ([{"match": {"prey_mass": 3}, "success": {"k": 30, "n": 25}}], "0 <= k <= n"),
        ([{"match": {"prey_mass": 3}, "path_length_m": {"mean": 1, "sd": 0, "n": 3}}], "sd: number > 0"),
    ):
        with pytest.raises(ConfigError, match=words):
            O.load_targets(bad)


def test_t_quantile_against_a_table():
    # Student's t, two-sided 95 % (0.975 quantile), from a standard table
    for df, t in (
        (1, 12.706205),
        (2, 4.302653),
        (5, 2.570582),
        (10, 2.228139),
        (30, 2.042272),
        (99, 1.984217),
    ):
        assert O.t_quantile(0.975, df) == pytest.approx(t, abs=2e-6)


def test_intervals_closed_form():
    p, lo, hi = O.wilson(9, 10)
    assert (p, round(lo, 4), round(hi, 4)) == (0.9, 0.5958, 0.9821)  # Wilson 1927, z = 1.96
    m, lo, hi = O.t_interval([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    half = O.t_quantile(0.975, 5) * np.std([1, 2, 3, 4, 5, 6], ddof=1) / math.sqrt(6)
    assert (m, lo, hi) == pytest.approx((3.5, 3.5 - half, 3.5 + half))


def _validation_trials(values: dict, limit=300.0):
    rows = []
    for c, per_point in values.items():
        for p, times in enumerate(per_point):
            t = _trials(times, limit).drop(columns="point")
            t.insert(0, "candidate", c)
            t.insert(1, "grid_point", p)
            rows.append(t)
    return pd.concat(rows, ignore_index=True)


def test_compare_pairs_by_seed():
    rng = np.random.default_rng(1)
    base = 150 + 30 * rng.standard_normal((2, 40))  # per point, per seed
    vt = _validation_trials({"start": list(base), "recommended": list(base - 10 + rng.normal(0, 1, (2, 40)))})
    tab = O.compare(vt, ["start", "recommended"], ["p0", "p1"], "time", None)
    allrow = tab[(tab.candidate == "recommended") & (tab.point == "all")].iloc[0]
    d = np.minimum(
        vt[vt.candidate == "recommended"].transport_time_s.fillna(300).to_numpy(), 300
    ) - np.minimum(vt[vt.candidate == "start"].transport_time_s.fillna(300).to_numpy(), 300)
    per_seed = d.reshape(2, 40).mean(axis=0)
    m, lo, hi = O.t_interval(per_seed)
    assert (allrow.diff_vs_start, allrow.diff_lo, allrow.diff_hi) == pytest.approx((m, lo, hi))
    # paired: far narrower than the spread of either candidate's times
    assert allrow.diff_hi - allrow.diff_lo < 0.2 * (allrow.score_hi - allrow.score_lo)
    assert tab[tab.candidate == "start"].diff_vs_start.isna().all()


def test_compare_fit_point_estimate_is_the_discrepancy():
    rng = np.random.default_rng(2)
    times = list(180 + 25 * rng.standard_normal((1, 30)))
    vt = _validation_trials({"start": times, "recommended": times})
    targets = [{"transport_time_s": {"mean": 186.7, "sd": 25.6, "n": 24}, "success": {"k": 24, "n": 25}}]
    tab = O.compare(vt, ["start", "recommended"], ["p0"], "fit", targets, bootstrap=500)
    one = vt[vt.candidate == "start"].drop(columns=["candidate", "grid_point"])
    assert tab.score.iloc[0] == pytest.approx(O.discrepancy([one], targets))
    assert tab.score_lo.iloc[0] <= tab.score.iloc[0] <= tab.score_hi.iloc[0]
    assert tab.diff_vs_start.iloc[1] == 0 and tab.diff_lo.iloc[1] == tab.diff_hi.iloc[1] == 0


# ---- the optimiser on the synthetic objective -------------------------------------------


def _run(tmp_path=None, name="out", **kw):
    args = dict(
        search=syn.SEARCH,
        popsize=8,
        trials=4,
        generations=25,
        seed=3,
        validation_trials=10,
        runner=syn.runner,
    )
    args.update(kw)
    out = None if tmp_path is None else tmp_path / name
    return opt.optimize(
        kw.pop("overrides", ["prey_mass=3"]), out=out, **{k: v for k, v in args.items() if k != "overrides"}
    )


# the synthetic objective's start, fixed here (conf/'s values are re-fitted from time to time)
START = ["prey_mass=3", f"{A}=45", f"{W}=20"]


def test_finds_the_known_optimum():
    res = _run(overrides=START)
    assert res.best[A] == pytest.approx(37.0, abs=2.0)
    assert res.best[W] == pytest.approx(12.0, abs=3.0)
    assert res.best["n_robots"] == 6 and isinstance(res.best["n_robots"], int)
    v = res.validation.set_index("candidate")
    # the start (a=45, w=20, n=5) is 4 + 2.1 + 30 = 36.1 s slower; the paired interval
    # (the common noise cancels) is tight around it
    r = v.loc["recommended"]
    assert r.diff_vs_start == pytest.approx(-36.1, abs=1.5) and r.diff_hi - r.diff_lo < 3
    assert res.best_overrides[2] == "n_robots=6"


def test_fit_recovers_the_targets(tmp_path, monkeypatch):
    monkeypatch.setenv("FIT", "1")
    f = tmp_path / "targets.yaml"
    f.write_text(
        "- match: {prey_mass: 3.0}\n  transport_time_s: {mean: 200, sd: 20, n: 25}\n"
        "  success: {k: 20, n: 25}\n"
    )
    res = opt.optimize(
        ["prey_mass=3"],
        search={A: [20, 60], W: [5, 60]},
        objective="fit",
        targets=str(f),
        popsize=8,
        trials=40,
        generations=30,
        seed=1,
        validation_trials=50,
        runner=syn.runner,
    )
    assert res.best[A] == pytest.approx(50.0, abs=2.0)  # 4 a = 200 s
    assert res.best[W] == pytest.approx(48.0, abs=6.0)  # w / 60 = 20/25
    assert (res.generations.role == "sample").sum() == 8 * 30


def test_seeds_shared_within_and_fresh_across_generations(tmp_path):
    calls = []

    def recording(cfgs, ids, master):
        calls.append(
            (
                ids.copy(),
                master,
                [(c["n_robots"], c["controller"]["prepare"]["alpha_behind_deg"]) for c in cfgs],
            )
        )
        return syn.runner(cfgs, ids, master)

    res = _run(tmp_path, generations=4, popsize=6, trials=5, noise=True, runner=recording)
    assert len(calls) == 5  # one batch per generation + validation
    search_seeds = set()
    gens = res.generations
    for g, (ids, master, _) in enumerate(calls[:4]):
        assert master == opt.generation_seed(3, g)
        rows = gens[gens.generation == g]
        assert (rows.master_seed == master).all()
        by_cfg = pd.DataFrame(ids, columns=["cfg", "k"]).groupby("cfg")["k"].apply(tuple)
        # samples and the mean: trials 0..4; the re-evaluations (noise=true): trials 5..9
        n_main = 6 + 1
        assert all(by_cfg[c] == (0, 1, 2, 3, 4) for c in range(n_main))
        assert all(by_cfg[c] == (5, 6, 7, 8, 9) for c in range(n_main, len(by_cfg)))
        assert (rows[rows.role == "reeval"].trial_first == 5).all()
        search_seeds.update(derive_trial_seed(master, k) for k in range(10))
    assert len({m for _, m, _ in calls}) == 5  # fresh every generation
    ids, vmaster, _ = calls[4]
    assert vmaster == res.manifest["result"]["validation_master_seed"]
    assert not search_seeds & {derive_trial_seed(vmaster, int(k)) for k in ids[:, 1]}
    # the search's seeds are the engine's: trial k's seed is derive_trial_seed(master, k)
    vt = res.validation_trials
    assert (vt.seed == [derive_trial_seed(vmaster, int(k)) for k in vt.trial]).all()
    assert res.generations.noise_measure.notna().all()


def test_validation_seed_skips_a_collision():
    first = opt.stream_seed(0, 1, 0)
    used = {derive_trial_seed(first, 3)}
    assert opt.validation_seed(0, used, 10) == opt.stream_seed(0, 1, 1)
    assert opt.validation_seed(0, set(), 10) == first


def test_noise_handler_sees_noise_only_when_there_is_some():
    # the synthetic objective's own noise (1 s) dwarfs its differences near the optimum
    noisy = _run(generations=12, popsize=10, noise=True, seed=4)
    search = {opt.generation_seed(4, g) for g in range(12)}

    def same_seeds(cfgs, ids, master):
        # the re-evaluations (trials 4..7) on the seeds of the first evaluation (0..3)
        if master in search:
            ids = np.c_[ids[:, 0], ids[:, 1] % 4]
        return syn.runner(cfgs, ids, master)

    flat = _run(generations=12, popsize=10, noise=True, seed=4, runner=same_seeds)
    # the same seeds and the same candidates: the same scores, no rank changes
    assert flat.generations.noise_measure.max() <= 0
    assert noisy.generations.noise_measure.max() > 0


def test_outputs_and_best_yaml_form(tmp_path, monkeypatch):
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    res = _run(tmp_path, generations=3, popsize=4)
    assert list(cwd.iterdir()) == []  # pycma writes no log files of its own
    out = res.out
    names = {p.name for p in out.iterdir()}
    assert {
        "generations.parquet",
        "best.yaml",
        "validation.csv",
        "validation.txt",
        "convergence.png",
        "optimize.json",
        "validation_trials.parquet",
    } <= names
    assert not [n for n in names if n.startswith(".")]  # no temp files left
    lines = (out / "best.yaml").read_text().splitlines()
    assert lines == [f"{k}: {opt._text(v)}" for k, v in res.best.items()]
    import yaml

    assert yaml.safe_load((out / "best.yaml").read_text()) == res.best
    g = pd.read_parquet(out / "generations.parquet")
    assert len(g) == 3 * (4 + 1) and set(g.role) == {"sample", "mean"}
    assert {"p0.success_rate", "p0.time_score_s", f"raw.{A}", "score", "sigma"} <= set(g.columns)
    assert g["n_robots"].dtype == np.int64
    state = json.loads((out / "optimize.json").read_text())
    assert state["status"] == "done" and state["generations_done"] == 3
    assert pd.read_csv(out / "validation.csv").shape[0] == 3


INF = float("inf")


@pytest.mark.parametrize("v", [3e-05, -4e-07, 1e20, 1.5e-10, 0.5, 2.0, 123456.789, INF, -INF])
def test_best_yaml_values_read_back_as_the_same_float(v):
    import yaml
    from omegaconf import OmegaConf

    line = f"k: {opt._text(v)}"
    for got in (yaml.safe_load(line)["k"], OmegaConf.create(line)["k"]):
        assert isinstance(got, float) and got == v, (line, got)


def test_callable_module_and_progress_lines(capsys):
    assert swarmvec.optimize is opt
    res = swarmvec.optimize(
        ["prey_mass=3"],
        search={A: [20, 60]},
        popsize=3,
        trials=2,
        generations=2,
        validation_trials=2,
        runner=syn.runner,
        quiet=False,
    )
    err = capsys.readouterr().err.splitlines()
    assert [ln.split()[2] for ln in err if "generation" in ln and "/2" in ln] == ["1/2", "2/2"]
    # begun as the sweep's and merge's lines are, "swarmvec.X:" (they began "optimize:")
    assert len(err) == 3 and all(ln.startswith("swarmvec.optimize: ") for ln in err), err
    assert set(res.best) == {A}


# ---- resume -----------------------------------------------------------------------------


def test_resume_after_interruption_continues_identically(tmp_path):
    whole = _run(tmp_path, "whole", generations=6)

    def stop(g):
        if g == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt) as e:
        _run(tmp_path, "cut", generations=6, on_generation=stop)
    assert e.value.done == 3 and e.value.out == tmp_path / "cut"
    state = json.loads((tmp_path / "cut" / "optimize.json").read_text())
    assert (state["status"], state["signal"], state["generations_done"]) == ("interrupted", "SIGINT", 3)
    again = _run(tmp_path, "cut", generations=6)
    for f in ("generations.parquet", "best.yaml", "validation.csv"):
        assert (tmp_path / "cut" / f).read_bytes() == (tmp_path / "whole" / f).read_bytes(), f
    assert again.best == whole.best


@pytest.mark.parametrize("signum, before", [(signal.SIGINT, "running"), (signal.SIGTERM, "failed")])
def test_an_interrupt_while_a_resume_replays_marks_the_run_and_it_resumes_identically(
    tmp_path, monkeypatch, capsys, signum, before, fresh_signals
):
    """A signal while a resume replays the saved generations into pycma (here in the second
    generation's tell) ends as one during new generations does: optimize.json interrupted with
    the signal, the rest of it and generations.parquet as saved; the line names the saved
    generations, and the same command then finishes as an uninterrupted run. The earlier
    status is the one a kill (running) or a failure (failed, with its error) left."""
    whole = _run(tmp_path, "whole", generations=5)

    def stop(g):
        if g == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(tmp_path, "cut", generations=5, on_generation=stop)
    out = tmp_path / "cut"
    state = json.loads((out / "optimize.json").read_text())
    state = {k: v for k, v in state.items() if k != "signal"}
    state.update({"status": before, **({"error": "RuntimeError: worker lost"} if before == "failed" else {})})
    (out / "optimize.json").write_text(json.dumps(state))
    saved = (out / "generations.parquet").read_bytes()

    learn, calls = opt._Run._learn, []

    def signalled(self, *args):
        calls.append(1)
        if len(calls) == 2:  # the replay of generation 2 (of the 3 saved)
            signal.raise_signal(signum)
        return learn(self, *args)

    monkeypatch.setattr(opt._Run, "_learn", signalled)
    monkeypatch.setattr(opt, "engine_runner", syn.runner)  # never reached: the replay runs nothing
    args = ["prey_mass=3", f"search={syn.SEARCH}", "popsize=8", "trials=4", "seed=3"]
    rc = opt.main(args + ["validation_trials=10", "generations=5", "quiet=true", f"out={out}"])
    err = capsys.readouterr().err
    assert rc == 128 + signum and len(calls) == 2
    name = "SIGTERM" if signum == signal.SIGTERM else "interrupted"
    kept = f"3 of 5 generations are saved in {out}; run the same command to resume"
    assert err == f"swarmvec.optimize: {name}; {kept}\n"
    after = json.loads((out / "optimize.json").read_text())
    sig = "SIGTERM" if signum == signal.SIGTERM else "SIGINT"
    assert after == {
        **{k: v for k, v in state.items() if k != "error"},
        "status": "interrupted",
        "signal": sig,
    }
    assert (out / "generations.parquet").read_bytes() == saved
    assert sorted(p.name for p in out.iterdir()) == ["generations.parquet", "optimize.json"]

    monkeypatch.setattr(opt._Run, "_learn", learn)
    again = _run(tmp_path, "cut", generations=5)
    for f in ("generations.parquet", "best.yaml", "validation.csv"):
        assert (out / f).read_bytes() == (tmp_path / "whole" / f).read_bytes(), f
    assert again.best == whole.best


def test_a_finished_run_continued_equals_a_longer_run(tmp_path):
    _run(tmp_path, "long", generations=5)
    _run(tmp_path, "grown", generations=3)
    _run(tmp_path, "grown", generations=5)
    for f in ("generations.parquet", "best.yaml", "validation.csv"):
        assert (tmp_path / "grown" / f).read_bytes() == (tmp_path / "long" / f).read_bytes(), f


def test_interrupt_keeps_saved_generations_and_nothing_before_the_first(tmp_path):
    def stop(g):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt) as e:
        _run(tmp_path / "new", "out", generations=3, on_generation=stop)
    # a generation was saved before the interrupt, so the directory stays (and resumes)
    assert e.value.out is not None

    def boom(cfgs, ids, master):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt) as e:
        _run(tmp_path / "new2", "out", generations=3, runner=boom)
    assert e.value.out is None and not (tmp_path / "new2").exists()


def test_resume_refuses_other_settings_and_finished_runs(tmp_path):
    _run(tmp_path, "a", generations=2)
    with pytest.raises(ConfigError, match="already holds a finished optimisation"):
        _run(tmp_path, "a", generations=2)
    with pytest.raises(ConfigError, match="holds 2 generations already"):
        _run(tmp_path, "a", generations=1)

    def stop(g):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(tmp_path, "b", generations=4, on_generation=stop)
    with pytest.raises(ConfigError, match="differs in popsize"):
        _run(tmp_path, "b", generations=4, popsize=9)


def test_resume_refuses_an_edited_config_or_engine(tmp_path, monkeypatch):
    """The same command after conf/ or a kernel was edited would run the later generations
    on another simulator: refused, naming what differs."""

    def stop(g):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(tmp_path, "b", generations=4, on_generation=stop)
    real_id, real_code = opt.F.config_id, opt.F.code
    monkeypatch.setattr(opt.F, "config_id", lambda c: "edited" + real_id(c)[6:])
    with pytest.raises(ConfigError, match="differs in configs"):
        _run(tmp_path, "b", generations=4)
    monkeypatch.setattr(opt.F, "config_id", real_id)
    monkeypatch.setattr(opt.F, "code", lambda: {**real_code(), "engine_source": "edited"})
    with pytest.raises(ConfigError, match="differs in code"):
        _run(tmp_path, "b", generations=4)
    monkeypatch.setattr(opt.F, "code", real_code)
    _run(tmp_path, "b", generations=4)  # unchanged: it resumes


def test_a_run_pycma_stopped_is_not_offered_more_generations(tmp_path, monkeypatch):
    _run(tmp_path, "a", generations=2)
    state = json.loads((tmp_path / "a" / "optimize.json").read_text())
    state["stop"] = ["tolfun"]
    (tmp_path / "a" / "optimize.json").write_text(json.dumps(state))
    with pytest.raises(ConfigError, match="pycma stopped it: tolfun; more generations would not continue it"):
        _run(tmp_path, "a", generations=5)


def test_one_optimisation_per_out(tmp_path):
    """Another run holding out (the sweep's lock, outdir.hold) refuses a new optimisation
    there and a resumed one alike, with one line naming the holder; nothing is written."""
    from swarmvec import outdir
    from swarmvec.errors import OutInUse

    out = tmp_path / "a"
    out.mkdir()
    other = outdir.hold(out)
    try:
        with pytest.raises(OutInUse, match="another swarmvec run .*pid"):
            _run(tmp_path, "a", generations=2)
        assert sorted(p.name for p in out.iterdir()) == [outdir.LOCK]
    finally:
        other.release()

    def stop(g):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(tmp_path, "b", generations=3, on_generation=stop)  # one generation saved
    other = outdir.hold(tmp_path / "b")
    try:
        with pytest.raises(OutInUse):
            _run(tmp_path, "b", generations=3)
    finally:
        other.release()
    assert len(_run(tmp_path, "b", generations=3).generations["generation"].unique()) == 3


@pytest.mark.parametrize("key, box, start, seed", [(A, [20, 60], 58, 3), ("n_robots", [3, 8], 3, 1)])
def test_a_one_key_search_whose_step_size_grows_runs_and_resumes_identically(tmp_path, key, box, start, seed):
    """A start far from the optimum: sigma (in units of the range) grows past 1/3, where
    pycma would cap the standard deviation at a third of the range, which it cannot do in
    1-D (pycma issue 302: an IndexError in tell with cma 4.6.0). A float and an integer key."""
    kw = dict(overrides=START + [f"{key}={start}"], search={key: box}, seed=seed, generations=10)
    kw.update(popsize=4, trials=2, validation_trials=2)
    whole = _run(tmp_path, "whole", **kw)
    g = whole.generations
    assert g.generation.nunique() == 10 and g.sigma.max() > 1 / 3
    assert box[0] <= whole.best[key] <= box[1]

    def stop(gen):
        if gen == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(tmp_path, "cut", on_generation=stop, **kw)
    _run(tmp_path, "cut", **kw)  # the resume replays the generations past 1/3
    for f in ("generations.parquet", "best.yaml", "validation.csv"):
        assert (tmp_path / "cut" / f).read_bytes() == (tmp_path / "whole" / f).read_bytes(), f


@pytest.mark.slow
def test_resume_after_kill_9_is_bit_identical(tmp_path):
    """A real process killed with SIGKILL mid-run, then the same command again, writes the
    generations.parquet of an uninterrupted run, byte for byte."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    script = [sys.executable, str(ROOT / "tests" / "optim_synthetic.py")]
    # the uninterrupted run in this process: it is the reference, not the process under test
    # (a run's files do not depend on the process: the other resume tests compare in-process
    # runs), and a process of its own spent most of its time importing cma and Hydra
    assert syn.main([str(tmp_path / "whole"), "8"]) == 0
    cut = tmp_path / "cut"
    proc = subprocess.Popen(script + [str(cut), "8", "0.4"], env=env)
    deadline = time.monotonic() + 240
    done = 0
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            done = json.loads((cut / "optimize.json").read_text())["generations_done"]
        except (OSError, ValueError, KeyError):
            done = 0
        if done >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    state = json.loads((cut / "optimize.json").read_text())
    assert state["status"] == "running" and 3 <= state["generations_done"] < 8
    (cut / ".generations.parquet.tmp-99999").write_bytes(b"half a file")  # as a kill leaves
    subprocess.run(script + [str(cut), "8"], env=env, check=True, timeout=300)
    for f in ("generations.parquet", "best.yaml", "validation.csv"):
        assert (cut / f).read_bytes() == (tmp_path / "whole" / f).read_bytes(), f
    assert not [p.name for p in cut.iterdir() if p.name.startswith(".")]


# ---- candidates inside the box that break a rule -----------------------------------------

# scenario=obstacles: the prey's start disc (radius 1 m, at y = 7.5 m) overlaps the pillar at
# (7.0, 6.6) for 6.06 < prey.x_m < 7.94 m, while both ends of prey.x_m:[6,12] are clear, so
# the box passes its corner check and a candidate inside it can still break the rule
OBSTACLES = ["prey_mass=3", "scenario=obstacles", "prey.x_m=7.95"]
SEARCH_X = syn.SEARCH[:-1] + ", prey.x_m:[6,12]}"
PILLAR = "scenario.discs[1]: overlaps the prey's start disc"


def _in_pillar(x) -> bool:
    return 6.06 < x < 7.94


def test_space_names_the_rule_a_point_inside_the_box_breaks():
    base = compose(*OBSTACLES)
    sp = S.parse({"prey.x_m": [6, 12]}, [base])  # every corner passes
    assert sp.broken_rule([base], [7.0]) == PILLAR
    assert sp.broken_rule([base], [9.0]) == ""
    with pytest.raises(ConfigError, match="overlaps the prey's start disc"):
        sp.configure(base, [7.0])
    heavy = compose(*OBSTACLES, "prey_mass=4.5")
    assert sp.broken_rule([heavy, base], [7.0]) == f"grid point 0: {PILLAR}"
    assert opt.rule_key(sp.broken_rule([base], [7.0])) == "scenario.discs[1]"
    assert opt.rule_key("prey.x_m=3.5: must be in [0, 14]") == "prey.x_m"


def test_a_candidate_breaking_a_rule_is_resampled_recorded_and_never_run(tmp_path, capsys):
    from swarmvec.params import get

    ran = []

    def runner(cfgs, ids, master):
        ran.extend(get(c, "prey.x_m") for c in cfgs)
        return syn.runner(cfgs, ids, master)

    res = opt.optimize(
        OBSTACLES,
        search=SEARCH_X,
        popsize=8,
        trials=3,
        generations=3,
        seed=5,
        validation_trials=4,
        out=tmp_path / "o",
        runner=runner,
        quiet=False,
    )
    g = res.generations
    assert ran and not [x for x in ran if _in_pillar(x)]  # none reached the simulator
    drawn = g[g.role == "infeasible"]
    assert len(drawn) > 0 and drawn["prey.x_m"].map(_in_pillar).all() and (drawn.rule == PILLAR).all()
    assert drawn.score.isna().all() and (drawn.trial_count == 0).all() and (drawn["p0.n_trials"] == 0).all()
    assert g.role.value_counts()["sample"] == 3 * 8  # pycma was told a full population each time
    samples = g[g.role == "sample"]
    assert (samples.rule == "").all() and not samples["prey.x_m"].map(_in_pillar).any()
    # the distribution mean can fall in the hole too: recorded with its rule, not run
    mean_out = g[(g.role == "mean") & (g.rule != "")]
    assert len(mean_out) == 1 and mean_out.score.isna().all() and (mean_out.trial_count == 0).all()
    assert np.isfinite(g[g.rule == ""].score).all()
    state = json.loads((tmp_path / "o" / "optimize.json").read_text())
    assert state["status"] == "done"
    assert state["infeasible"] == {
        "resampled": len(drawn),
        "means_not_run": 1,
        "rules": {"scenario.discs[1]": len(drawn) + 1},
    }
    assert pd.read_parquet(tmp_path / "o" / "generations.parquet").equals(g)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "breaking a rule" in ln]
    assert len(lines) == g.loc[g.rule != "", "generation"].nunique()
    assert all(ln.startswith("swarmvec.optimize: generation ") and PILLAR in ln for ln in lines)
    assert any("the mean not run" in ln for ln in lines)


def test_a_final_mean_breaking_a_rule_is_not_recommended():
    res = opt.optimize(
        OBSTACLES,
        search=SEARCH_X,
        popsize=8,
        trials=3,
        generations=1,
        seed=5,
        validation_trials=4,
        runner=syn.runner,
    )
    got = res.manifest["result"]["recommended_from"]
    assert got == f"mean of generation 1 (the final mean broke: {PILLAR})"
    assert res.best["prey.x_m"] == 7.95 and set(res.validation.candidate) >= {"recommended"}


def test_resume_with_resampled_candidates_continues_identically(tmp_path):
    kw = dict(overrides=OBSTACLES, search=SEARCH_X, seed=5, generations=5)
    whole = _run(tmp_path, "whole", **kw)
    assert (whole.generations.role == "infeasible").sum() > 5

    def stop(g):
        if g == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(tmp_path, "cut", on_generation=stop, **kw)
    saved = pd.read_parquet(tmp_path / "cut" / "generations.parquet")
    # the resume replays these rejected draws, too
    assert saved.generation.max() == 2 and (saved.role == "infeasible").any()
    _run(tmp_path, "cut", **kw)
    _run(tmp_path, "again", **kw)  # the same seed: the same run
    for d in ("cut", "again"):
        for f in ("generations.parquet", "best.yaml", "validation.csv"):
            assert (tmp_path / d / f).read_bytes() == (tmp_path / "whole" / f).read_bytes(), (d, f)


# the nest moved to (7, 5): the prey must start more than sim.success_dist_m = 0.8 m from it,
# which in this box only its corners (0.80002 m away) do
HOPELESS = [
    "arena.nest_x_m=7",
    "arena.nest_y_m=5",
    "prey.x_m=7.5657",
    "prey.y_m=5.5657",
    "search={prey.x_m:[6.4343,7.5657], prey.y_m:[4.4343,5.5657]}",
]


def test_every_candidate_breaking_a_rule_is_one_line_exit_2_nothing_written(tmp_path, capsys):
    out = tmp_path / "out"
    rc = opt.main(HOPELESS + ["popsize=4", "trials=2", "quiet=true", f"out={out}"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1, err
    assert err.startswith(
        f"swarmvec.optimize: error: search: generation 1: {opt.MAX_RESAMPLES} candidates in a row "
        f"broke a rule"
    )
    assert "the rule on sim.success_dist_m" in err and "narrow the search box prey.x_m:[6.4343, " in err
    assert not out.exists()


def test_a_generation_that_gives_up_leaves_the_saved_ones_whole(tmp_path, monkeypatch):
    """A later generation that finds no candidate the simulator accepts (here after one draw:
    MAX_RESAMPLES=1) writes nothing of its own: the generations before it stay as saved,
    and the same command fails the same way."""
    monkeypatch.setattr(opt, "MAX_RESAMPLES", 1)
    kw = dict(overrides=["prey_mass=3", "scenario=obstacles", "prey.x_m=10"], search=SEARCH_X, seed=2)
    out = tmp_path / "o"
    with pytest.raises(
        ConfigError, match=r"^search: generation 3: 1 candidates in a row .* the last: scenario"
    ):
        _run(tmp_path, "o", generations=4, **kw)
    from swarmvec.outdir import LOCK

    before = {p.name: p.read_bytes() for p in out.iterdir() if p.name != LOCK}
    assert set(before) == {"generations.parquet", "optimize.json"}  # no best.yaml, no temp file
    state = json.loads(before["optimize.json"])
    # not "running": a reader tells a run that gave up from a live one, and why
    assert state["status"] == "failed" and state["generations_done"] == 2
    assert state["error"].startswith("search: generation 3: 1 candidates in a row broke a rule")
    assert set(pd.read_parquet(out / "generations.parquet").generation) == {0, 1}
    with pytest.raises(ConfigError, match="generation 3") as again:
        _run(tmp_path, "o", generations=4, **kw)
    assert str(again.value) == state["error"]
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.name != LOCK} == before


def test_a_run_that_fails_or_is_stopped_records_it_and_resumes_identically(tmp_path):
    """An error after generations were saved (here the validation's runner fails) marks
    optimize.json failed with the one-line reason, SIGTERM marks it interrupted; only the
    status changes (generations.parquet byte for byte as saved), and the same command then
    finishes the run as an uninterrupted one would. A finished run whose continuation
    fails before saving anything stays done (what is on disk is that finished run)."""
    from swarmvec.sweep import _Terminated

    whole = _run(tmp_path, "whole", generations=3)

    def broken(cfgs, ids, master):
        if len(cfgs) == 3:  # the validation's batch: start, recommended, best sample
            raise RuntimeError("worker lost\nsecond line")
        return syn.runner(cfgs, ids, master)

    with pytest.raises(RuntimeError, match="worker lost"):
        _run(tmp_path, "cut", generations=3, runner=broken)
    out = tmp_path / "cut"
    saved = (out / "generations.parquet").read_bytes()
    state = json.loads((out / "optimize.json").read_text())
    assert state["status"] == "failed" and state["error"] == "RuntimeError: worker lost second line"
    assert state["generations_done"] == 3 and "result" not in state
    _run(tmp_path, "cut", generations=3)
    assert json.loads((out / "optimize.json").read_text())["status"] == "done"
    for f in ("generations.parquet", "best.yaml", "validation.csv"):
        assert (out / f).read_bytes() == (tmp_path / "whole" / f).read_bytes(), f
    assert saved == (tmp_path / "whole" / "generations.parquet").read_bytes()  # all 3, as saved
    assert whole.best == opt.load(out).best

    def term(g):
        raise _Terminated(15)

    with pytest.raises(KeyboardInterrupt) as e:
        _run(tmp_path, "term", generations=3, on_generation=term)
    assert e.value.signum == 15
    state = json.loads((tmp_path / "term" / "optimize.json").read_text())
    assert (state["status"], state["signal"], state["generations_done"]) == ("interrupted", "SIGTERM", 1)

    def boom(cfgs, ids, master):
        raise RuntimeError("no engine")

    done_state = (out / "optimize.json").read_bytes()
    with pytest.raises(RuntimeError, match="no engine"):
        _run(tmp_path, "cut", generations=5, runner=boom)
    assert (out / "optimize.json").read_bytes() == done_state and opt.finished(out)


# ---- the command: bad input -------------------------------------------------------------

GOOD = ["prey_mass=3", "search={controller.prepare.alpha_behind_deg:[20,60]}"]


@pytest.mark.parametrize(
    "args, words",
    [
        (["search={controller.prepare.alpha_behnd_deg:[20,60]}"], "unknown key"),
        (["search={controller.prepare.alpha_behind_deg:[60,20]}"], "bounds reversed"),
        (["search={recruit:[0,1]}"], "only numeric keys"),
        (GOOD + ["popsize=1"], "popsize=1: must be a whole number >= 2"),
        (GOOD + ["popsize=abc"], "popsize=abc: must be a whole number"),
        (GOOD + ["trials=0"], "trials=0: must be a whole number >= 1"),
        (GOOD + ["generations=0"], "generations=0"),
        (GOOD + ["objective=fastest"], "objective=fastest: unknown; one of time, success, efficiency, fit"),
        (GOOD + ["sigma0=2"], "sigma0=2.0: must be a number in (0, 1]"),
        (GOOD + ["noise=maybe"], "noise=maybe: must be true or false"),
        (GOOD + ["record=robots"], "record"),
        (GOOD + ["controller.prepare.nope=1"], "controller.prepare.nope: unknown key"),
        (GOOD + ["targets=t.yaml"], "used only with objective=fit"),
        (GOOD + ["--fast"], "unknown option"),
        (["prey_mass=3"], "search: missing"),
        # empty (an unset shell variable): not the default, which out=null / targets=null ask for
        (GOOD + ["out="], "out=: empty; give a directory, or out=null for a new one under results/"),
        (
            GOOD + ["objective=fit", "targets= "],
            "targets= : empty; give a YAML file, or targets=null for the thesis's tables",
        ),
    ],
)
def test_cli_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, args, words):
    out = tmp_path / "out"
    rc = opt.main(args + [f"out={out}"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("swarmvec.optimize: error: ") and words in err, err
    assert not out.exists()


@pytest.mark.slow
def test_cli_process_help_and_usage_error(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    ok = subprocess.run(
        [sys.executable, "-m", "swarmvec.optimize", "--help"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert ok.returncode == 0 and "search=" in ok.stdout and ok.stderr == ""
    bad = subprocess.run(
        [sys.executable, "-m", "swarmvec.optimize", *GOOD, "popsize=1", f"out={tmp_path / 'o'}"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and not (tmp_path / "o").exists()


# ---- the real engine --------------------------------------------------------------------


@pytest.mark.slow
def test_real_engine_run_and_the_sweep_reproduces_best_yaml(tmp_path):
    """A tiny run on the engine; then the sweep, given best.yaml as its overrides and the
    validation's master seed, reruns the recommended candidate's validation trials: the
    same trials, bit for bit (so best.yaml says exactly what was validated)."""
    out = tmp_path / "opt"
    res = opt.optimize(
        ["prey_mass=3", "recruit=off"],
        search={A: [20, 60]},
        popsize=2,
        trials=2,
        generations=2,
        validation_trials=2,
        seed=11,
        out=out,
    )
    g = res.generations
    assert len(g) == 2 * 3 and np.isfinite(g.score).all() and (g["p0.n_trials"] == 2).all()
    vseed = res.manifest["result"]["validation_master_seed"]
    sweep_out = tmp_path / "sweep"
    cmd = (
        f"{sys.executable} -m swarmvec.sweep $(sed 's/: /=/' {out / 'best.yaml'}) prey_mass=3 "
        f"recruit=off trials=2 seed={vseed} quiet=true out={sweep_out}"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    subprocess.run(["bash", "-c", cmd], check=True, env=env, capture_output=True, timeout=600)
    swept = pd.read_parquet(sweep_out / "trials.parquet")
    mine = res.validation_trials[res.validation_trials.candidate == "recommended"].reset_index(drop=True)
    cols = ["trial", "seed", "success", "transport_time_s", "path_length_m", "path_efficiency"]
    pd.testing.assert_frame_equal(swept[cols], mine[cols], check_exact=True)


# ---- the studies ------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["study_fastest", "study_calibrate"])
def test_studies_run_end_to_end(tmp_path, monkeypatch, name):
    """Each study script, at its reduced size, on the synthetic runner (the engine's speed
    is not the point here: its search box, settings and summary are)."""
    import importlib

    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    monkeypatch.setattr(opt, "engine_runner", syn.runner)
    study = importlib.import_module(name)
    rc = study.studies.main(
        name,
        study.__doc__,
        study.SIZES,
        study.run,
        ["--size", "reduced", "--out", str(tmp_path / "s"), "--quiet"],
    )
    assert rc == 0
    text = (tmp_path / "s" / "summary.txt").read_text()
    assert "Held-out validation" in text and "recommended:" in text
    outs = (
        [tmp_path / "s" / d for d in ("recruit-on", "recruit-off")]
        if name == "study_fastest"
        else [tmp_path / "s"]
    )
    for d in outs:
        assert opt.finished(d) and (d / "best.yaml").is_file()
    # a rerun loads the finished optimisations instead of refusing their directories
    assert (
        study.studies.main(
            name,
            study.__doc__,
            study.SIZES,
            study.run,
            ["--size", "reduced", "--out", str(tmp_path / "s"), "--quiet"],
        )
        == 0
    )


def test_a_candidate_is_the_config_hydra_composes(cfg):
    """Setting values on a copy of the composed config gives what composing with the
    overrides gives (best.yaml's values as overrides, an int key included)."""
    sp = S.parse({A: [20, 60], "n_robots": [3, 8], "robot.motor.resistance_ohm": [15, 35]}, [cfg])
    x = [40.95369753467481, 6.3, 21.000000000000004]
    mine = sp.configure(cfg, x)
    assert mine == compose(*[f"{k}={opt._text(v)}" for k, v in sp.values(x).items()])


@pytest.mark.parametrize("generations", [2, 3])
def test_the_convergence_figure_ticks_whole_generations(generations):
    """A short run's generation axis had ticks at 0.8, 1.2, ... (matplotlib's default
    locator); generations are whole numbers."""
    res = _run(search={"n_robots": [3, 8]}, popsize=4, trials=2, generations=generations, validation_trials=2)
    fig = opt.convergence_fig(res.generations, S.parse({"n_robots": [3, 8]}, [compose()]), "time")
    fig.canvas.draw()
    for ax in fig.axes:  # the axis is shared: the top panel's ticks, unlabelled, too
        ticks = ax.get_xticks()
        assert len(ticks) >= 2 and np.all(ticks == np.round(ticks)), ticks
    labels = [t.get_text() for t in fig.axes[1].get_xticklabels()]
    assert labels and all(t.lstrip("−-").isdigit() for t in labels), labels


def _zigzag_generations(generations: int, keys: int, popsize: int = 6) -> tuple[pd.DataFrame, S.Space]:
    """A generations frame whose lines cross every part of both panels: each key's mean
    swings over its whole range, the scores over theirs, each at its own pace."""
    names = tuple(f"controller.group_{j}.a_rather_long_key_name_{j}_m" for j in range(keys))
    lo, hi = np.arange(keys, dtype=float), np.arange(keys, dtype=float) + 10.0
    rows = []
    for g in range(generations):
        for i in range(popsize):
            rows.append({"generation": g, "role": "sample", "score": 150 + 100 * abs(math.sin(0.9 * g + i))})
        frac = [0.5 + 0.5 * math.sin((0.6 + 0.1 * j) * g + j) for j in range(keys)]
        mean = {k: lo[j] + 10.0 * frac[j] for j, k in enumerate(names)}
        rows.append({"generation": g, "role": "mean", "score": 150 + 100 * abs(math.cos(0.7 * g)), **mean})
    space = S.Space(names, lo, hi, np.zeros(keys, dtype=bool), (lo + hi) / 2)
    return pd.DataFrame(rows), space


@pytest.mark.parametrize("generations, keys", [(1, 1), (3, 1), (25, 3), (60, 8), (120, 20)])
def test_the_convergence_figure_legends_cover_no_data(generations, keys):
    """The lower panel's legend sat in the axes over the lines of the keys' means (matplotlib's
    default place, the best of poor ones when lines fill the panel). Now every legend, drawn
    as saved, covers no point or segment of a line and no sample of either panel, lies inside
    the figure (nothing cut off) and clear of the other legend, and names every series."""
    gens, space = _zigzag_generations(generations, keys)
    fig = opt.convergence_fig(gens, space, "time")
    fig.set_dpi(110)  # convergence_figure's
    fig.canvas.draw()
    legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert sorted(len(leg.get_texts()) for leg in legends) == sorted([4, keys])
    boxes = [leg.get_window_extent() for leg in legends]
    fig_box = fig.bbox
    for box in boxes:
        assert fig_box.x0 <= box.x0 and box.x1 <= fig_box.x1 and fig_box.y0 <= box.y0 and box.y1 <= fig_box.y1
    assert not boxes[0].overlaps(boxes[1])

    def covered(box, pts):
        (x, y), (x0, y0, x1, y1) = pts.T, box.extents
        return (x0 <= x) & (x <= x1) & (y0 <= y) & (y <= y1)

    for ax in fig.axes:
        for line in ax.get_lines():
            xy = ax.transData.transform(line.get_xydata())
            # each segment as 50 points: a segment can cross a box between its ends
            t = np.linspace(0, 1, 50)[:, None, None]
            pts = (xy[:-1] + t * (xy[1:] - xy[:-1])).reshape(-1, 2) if len(xy) > 1 else xy
            for box in boxes:
                assert not covered(box, pts).any(), (line.get_label(), box)
        for coll in ax.collections:
            pts = ax.transData.transform(coll.get_offsets())
            for box in boxes:
                assert not covered(box, pts).any(), ("samples", box)
    import matplotlib.pyplot as plt

    plt.close(fig)


@pytest.mark.slow
def test_a_one_key_integer_search_prints_no_pycma_warning(tmp_path):
    """pycma computes the least standard deviation of the one integer key of a 1-D search as
    1/3 / -0.0: a 'divide by zero' RuntimeWarning on the terminal (and a bound of -inf,
    which test_a_one_key_integer_search_keeps_sampling_more_than_one_value is about)."""
    args = ["search={n_robots:[3,8]}", "popsize=4", "trials=2", "generations=3", "validation_trials=2"]
    args += ["sim.max_steps=300", "seed=1", f"out={tmp_path / 'o'}"]
    p = subprocess.run(
        [sys.executable, "-m", "swarmvec.optimize", *args],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=600,
    )
    assert p.returncode == 0, p.stderr
    assert "Warning" not in p.stderr and "divide by zero" not in p.stderr, p.stderr
    assert sum(ln.startswith("swarmvec.optimize: generation ") for ln in p.stderr.splitlines()) == 3


def test_a_one_key_integer_search_keeps_sampling_more_than_one_value():
    """pycma's integer handling keeps an integer key's standard deviation at least 0.2 so that
    candidates still differ; in a one-key search its bound came out -inf (1/3 / -0.0), the
    distribution shrank onto one value and from generation 8 on all four candidates of every
    generation were n_robots=6. The floor is now applied in optimize (_Run._int_floor)."""
    res = _run(search={"n_robots": [3, 8]}, popsize=4, trials=2, generations=30, validation_trials=2, seed=1)
    s = res.generations[res.generations.role == "sample"]
    distinct = s.groupby("generation")["n_robots"].nunique()
    assert distinct.iloc[8:].max() > 1 and (distinct.iloc[8:] > 1).sum() >= 5, distinct.tolist()
    assert res.best["n_robots"] == 6


K1, K2 = "controller.recruitment.wait_timeout_s", "controller.recruitment.out_timeout_s"


def _scaled_runner(scale: float):
    """Transport time from the searched keys' places in their boxes [5, 5 + 60 scale]: the
    same objective whatever the scale."""

    def runner(cfgs, trial_ids, master_seed):
        rows = []
        for c, k in np.asarray(trial_ids).tolist():
            u = [
                (cfgs[c]["controller"]["recruitment"][key.rsplit(".", 1)[1]] - 5) / (60 * scale)
                for key in (K1, K2)
            ]
            seed = derive_trial_seed(master_seed, k)
            t = (
                150
                + 100 * (u[0] - 0.3) ** 2
                + 100 * (u[1] - 0.6) ** 2
                + 5 * np.random.default_rng(seed).normal()
            )
            rows.append(
                {"point": c, "trial": k, "seed": seed, "success": True, "transport_time_s": t}
                | {"time_limit_s": 300.0, "path_length_m": 11.27, "path_efficiency": 1.0}
                | {"wall_touched": False, "line_dev_max_m": 0.5}
            )
        return pd.DataFrame(rows)

    return runner


@pytest.mark.parametrize("keys", [(K1, K2), (K1,)])
def test_sigma_is_in_units_of_the_ranges_whatever_the_ranges(keys, capsys):
    """The same search over boxes 60 wide and 60,000 wide (a linear rescale): pycma moves
    min(range) into its sigma when every range is over 1000, so the sigma column and the
    progress line read 6000 where the narrow search read 0.1. Both now read sigma0's unit.
    (The candidates stay clear of the bounds, where pycma's bound handling is not scale-free.)"""
    sigmas, places, printed = [], [], []
    for scale in (1, 1000):
        starts = {K1: 5 + 30 * scale, K2: 5 + 27 * scale}
        res = opt.optimize(
            ["prey_mass=3", *(f"{k}={starts[k]}" for k in keys)],
            search={k: [5, 5 + 60 * scale] for k in keys},
            popsize=6,
            trials=2,
            generations=6,
            validation_trials=2,
            seed=2,
            sigma0=0.1,
            runner=_scaled_runner(scale),
            quiet=False,
        )
        g = res.generations[res.generations.role == "sample"]
        sigmas.append(g.groupby("generation")["sigma"].first().to_numpy())
        places.append(((g[[f"raw.{k}" for k in keys]] - 5) / (60 * scale)).to_numpy())
        printed.append(
            [
                ln.split("sigma ")[1].split()[0]
                for ln in capsys.readouterr().err.splitlines()
                if "sigma " in ln
            ]
        )
    assert 0.01 < places[0].min() and places[0].max() < 0.94  # off the bounds' transition zones
    np.testing.assert_allclose(places[1], places[0], rtol=1e-9, atol=1e-12)  # the same search
    assert sigmas[0][0] == 0.1
    np.testing.assert_allclose(sigmas[1], sigmas[0], rtol=1e-9)
    assert printed[1] == printed[0] and len(printed[0]) == 6


def test_numpy_numbers_are_accepted_as_the_settings_they_hold(tmp_path):
    """optimize(...) takes NumPy scalars (a loop over np.arange, a value read from a frame)
    as the numbers they hold, as swarmvec.run does: it refused them with a message that
    contradicted itself ("trials=4: must be a whole number >= 1"); the run and its
    optimize.json are those of the plain numbers."""
    kw = dict(generations=2, validation_trials=4, search=syn.SEARCH, popsize=8, trials=4, seed=3)
    plain = opt.optimize(["prey_mass=3"], runner=syn.runner, out=tmp_path / "plain", sigma0=0.25, **kw)
    numpy = opt.optimize(
        ["prey_mass=3"],
        runner=syn.runner,
        out=tmp_path / "numpy",
        search=syn.SEARCH,
        generations=np.int64(2),
        validation_trials=np.int32(4),
        popsize=np.int64(8),
        trials=np.uint8(4),
        seed=np.uint64(3),
        sigma0=np.float64(0.25),
        noise=np.bool_(False),
    )
    pd.testing.assert_frame_equal(numpy.generations, plain.generations)
    assert numpy.manifest["fingerprint"] == plain.manifest["fingerprint"]
    assert numpy.manifest["fingerprint"]["trials"] == 4  # a number, not the text "4"
    for bad, words in [
        (dict(trials=np.float64(4.0)), "trials=4.0: must be a whole number >= 1"),
        (dict(trials=np.bool_(True)), "trials=True: must be a whole number >= 1"),
        (dict(noise=np.int64(1)), "noise=1: must be true or false"),
    ]:
        with pytest.raises(ConfigError) as e:
            opt.optimize(["prey_mass=3"], runner=syn.runner, **{**kw, **bad})
        assert str(e.value) == words


def test_each_progress_line_reads_its_generation_as_generations_parquet_does(capsys):
    """A generation's progress line gives its samples' best and median score, its mean's
    score and values, and its sigma: all as that generation's rows of generations.parquet
    hold them. The sigma used to be pycma's after the generation was told (the next
    generation's), beside the mean that had been evaluated with the one before."""
    res = _run(overrides=START, popsize=6, trials=3, generations=4, validation_trials=2, quiet=False)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if " generation " in ln and "/4 " in ln]
    assert len(lines) == 4
    g = res.generations
    assert g.groupby("generation")["sigma"].nunique().eq(1).all() and g["sigma"].nunique() > 1
    for gen, ln in enumerate(lines):
        rows = g[g.generation == gen]
        smp, mean = rows[rows.role == "sample"], rows[rows.role == "mean"].iloc[0]
        words = ln.split()
        assert words[words.index("best") + 1] == f"{smp.score.min():.4g}", ln
        assert words[words.index("median") + 1] == f"{smp.score.median():.4g}", ln
        assert words[words.index("mean-point") + 1] == f"{mean.score:.4g}", ln
        assert f"alpha_behind_deg={mean[A]:.4g}" in ln, ln
        assert words[words.index("sigma") + 1] == f"{mean.sigma:.3g}", ln


@pytest.mark.parametrize("name", ["study_fastest", "study_calibrate"])
@pytest.mark.parametrize("change", [["--seed", "1"], ["--size", "timing"]], ids=["seed", "size"])
def test_a_study_rerun_with_other_settings_is_refused(tmp_path, monkeypatch, capsys, name, change):
    """A study's out holding its finished optimisations is read back only by a rerun of the
    same settings: another --seed or --size there is one line, exit 2, the directory as it
    was. It used to load whatever finished optimisation it found and print it as the
    asked-for study ("size=timing seed=0" over the reduced run's numbers)."""
    import importlib

    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    monkeypatch.setattr(opt, "engine_runner", syn.runner)
    study = importlib.import_module(name)
    out = tmp_path / "s"

    def main(*extra):
        args = ["--size", "reduced", "--out", str(out), "--quiet", *extra]
        return study.studies.main(name, study.__doc__, study.SIZES, study.run, args)

    assert main() == 0
    state = sorted(p.read_bytes() for p in out.rglob(opt.STATE))
    capsys.readouterr()
    assert main(*change) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"{name}: error: out={out}"), err
    assert "holds an optimisation with other settings" in err, err
    assert sorted(p.read_bytes() for p in out.rglob(opt.STATE)) == state


# what `python -m swarmvec.optimize ARGS` had imported when it exited
IMPORTED_PROBE = runs.imported_at_exit(
    "swarmvec.optimize", ("numba", "cma", "swarmvec.engine", "swarmvec.api")
)


@pytest.mark.parametrize(
    "args, line",
    [
        (["keys=x"], "keys: unknown key"),
        (["trials=0"], "trials=0: must be a whole number >= 1"),
        (["search={n_robots: [2, 9]}", "prey_mas=3"], "prey_mas"),
    ],
)
def test_a_refused_optimisation_never_imports_numba_pycma_or_the_engine(args, line):
    """Its input is checked before Numba, pycma (which imports scipy.stats and pyplot) and
    the engine are imported: a refusal took 6-11 s and takes about 2.5 s (2026-12-17)."""
    p = runs.python(IMPORTED_PROBE, *args)
    assert p.returncode == 2, p.stderr
    err, probe = p.stderr.strip().splitlines()
    assert err.startswith("swarmvec.optimize: error: ") and line in err, err
    assert probe == "imported: []", probe
