"""The thesis-table summary (Tables 4.3, 4.4) on hand-made trials with known answers, its
text form, and loading results directories (foreign or corrupt files give clear errors)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import thesis_states as TS

from swarmvec import analysis, io, outdir, stats


def make_trials(points: list[dict], times: list[list[float]], limit_per_kg=100.0) -> pd.DataFrame:
    """Trials of grid points `points` (grid values); `times[g]` are transport times (NaN:
    never transported). Path length = 11.27 m + time / 100, so every column is known."""
    rows = []
    for g, (grid, ts) in enumerate(zip(points, times)):
        for k, t in enumerate(ts):
            limit = limit_per_kg * grid["prey_mass"]
            path = 11.27 + (0.0 if math.isnan(t) else t / 100)
            rows.append(
                {
                    "point": g,
                    "trial": k,
                    "seed": 1000 + k,
                    **grid,
                    "success": bool(t <= limit),
                    "transported": not math.isnan(t),
                    "transport_time_s": t,
                    "time_limit_s": limit,
                    "path_length_m": path,
                    "path_efficiency": path / 11.27,
                    "steps": 100,
                    "sim_time_s": 1.0,
                    "first_discovery_s": 5.0,
                    "recruitments": 0,
                    "mean_pushers": 1.0,
                    "final_nest_dist_m": 0.5,
                    "status": "ok",
                    **{f"occ_{s}": 0.1 for s in TS.STATE_NAMES},
                }
            )
    return pd.DataFrame(rows)


THESIS_GRID = [
    {"prey_mass": 3.0, "recruit": True, "n_robots": 5},
    {"prey_mass": 3.0, "recruit": False, "n_robots": 5},
    {"prey_mass": 4.5, "recruit": True, "n_robots": 5},
    {"prey_mass": 4.5, "recruit": False, "n_robots": 5},
]
TIMES = [
    [100.0, 200.0, 400.0, math.nan],  # 400 s is over the 300 s limit at 3 kg
    [150.0, 150.0, 150.0, 150.0],
    [300.0, math.nan, 440.0, 460.0],  # 460 s is over 450 s
    [math.nan, math.nan, math.nan, math.nan],
]


@pytest.fixture
def trials() -> pd.DataFrame:
    return make_trials(THESIS_GRID, TIMES)


def test_summary_counts_successes_within_the_time_limit(trials):
    s = analysis.summary(trials)
    assert s["n_trials"].tolist() == [4, 4, 4, 4]
    assert s["n_success"].tolist() == [2, 4, 2, 0]
    assert s["success_rate"].tolist() == [0.5, 1.0, 0.5, 0.0]


def test_summary_statistics_are_over_successful_trials(trials):
    s = analysis.summary(trials).set_index("point")
    ok = np.array([100.0, 200.0])
    assert s.at[0, "transport_time_mean_s"] == pytest.approx(150.0)
    assert s.at[0, "transport_time_sd_s"] == pytest.approx(np.std(ok, ddof=1))
    assert (s.at[0, "transport_time_min_s"], s.at[0, "transport_time_max_s"]) == (100.0, 200.0)
    assert s.at[0, "path_length_mean_m"] == pytest.approx(11.27 + 1.5)
    assert s.at[0, "path_length_sd_m"] == pytest.approx(np.std(ok / 100, ddof=1))
    assert s.at[0, "path_efficiency"] == pytest.approx((11.27 + 1.5) / 11.27)
    assert s.at[1, "transport_time_sd_s"] == 0.0
    assert math.isnan(s.at[3, "transport_time_mean_s"]) and math.isnan(s.at[3, "path_length_mean_m"])


def test_summary_carries_the_thesis_numbers_for_matching_points(trials):
    s = analysis.summary(trials).set_index("point")
    assert s.at[0, "thesis_transport_time_mean_s"] == 186.7
    assert s.at[1, "thesis_path_length_mean_m"] == 13.161
    assert s.at[2, "thesis_transport_time_max_s"] == 446.0
    assert s.at[3, "thesis_path_efficiency"] == 1.191
    assert s["thesis_success"].tolist() == ["48/50", "48/50", "44/50", "44/50"]


def test_no_thesis_numbers_where_the_set_up_differs():
    grid = [
        {"prey_mass": 2.0, "recruit": True, "n_robots": 5},
        {"prey_mass": 3.0, "recruit": True, "n_robots": 8},
        {"prey_mass": 3.0, "recruit": True, "n_robots": 5, "strategy": "random_walk"},
    ]
    s = analysis.summary(make_trials(grid, [[10.0]] * 3))
    assert s["thesis_success"].isna().all() and s["thesis_transport_time_mean_s"].isna().all()


def test_the_thesis_numbers_follow_each_points_config_in_the_manifest(trials):
    """A strategy or robot given one value is no grid column, yet not the thesis set-up: the
    manifest's differs_from_default decides; a point it says nothing of (an older manifest)
    keeps the grid-column rule."""
    man = {
        "points": [
            {"point": 0, "differs_from_default": ["sim.max_steps", "strategy"]},
            {"point": 1, "differs_from_default": ["prey_mass", "recruit", "sim.max_steps"]},
            {"point": 2, "differs_from_default": ["robot.motor.gear_ratio"]},
            {"point": 3},
        ]
    }
    s = analysis.summary(trials, manifest=man)
    assert s["thesis_success"].notna().tolist() == [False, True, False, True]
    assert s.at[1, "thesis_success"] == "48/50" and s.at[3, "thesis_success"] == "44/50"
    lines = analysis.format_summary(s).splitlines()
    assert lines[3].startswith("m = 3 kg") and "thesis" not in lines[4] and "thesis" in lines[5]
    assert analysis.summary(trials, manifest={"points": [{"point": 0}]})["thesis_success"].notna().all()
    assert analysis.by_key(trials, "prey_mass", manifest=man)["thesis_success"].isna().sum() == 2


def test_grid_columns_are_what_is_neither_id_nor_metric():
    t = make_trials([{**THESIS_GRID[0], "robot.motor.gear_ratio": 25.0}], [[1.0]])
    assert analysis.grid_columns(t) == ["prey_mass", "recruit", "n_robots", "robot.motor.gear_ratio"]


def test_format_summary_is_the_thesis_layout_with_reference_lines(trials):
    text = analysis.format_summary(analysis.summary(trials))
    lines = text.splitlines()
    assert "Success" in lines[0] and "Path length (m)" in lines[0] and "Transport time (s)" in lines[0]
    assert "mean ± sd" in lines[1] and "min" in lines[1] and "max" in lines[1]
    assert any(
        ln.startswith("m = 3 kg") and "with recruitment" in ln and "2/4 (50%)" in ln and "150.0 ± 70.7" in ln
        for ln in lines
    )
    thesis = [ln for ln in lines if "thesis" in ln and "48/50" in ln]
    assert len(thesis) == 2 and "186.7 ± 25.6" in thesis[0] and "133.3" in thesis[0]
    assert any("44/50" in ln and "331.8 ± 84.4" in ln for ln in lines)
    assert "both strategies together" in text


def test_format_summary_shows_swept_keys_beyond_mass_and_strategy():
    grid = [{"prey_mass": 3.0, "recruit": True, "n_robots": n} for n in (4, 6)]
    text = analysis.format_summary(analysis.summary(make_trials(grid, [[10.0], [20.0]])))
    assert "n_robots=4" in text and "n_robots=6" in text and "thesis" not in text.split("\n\n")[0]


# ------------------------------------------------------------------ strategies without recruitment


def _strategy_spec(name: str) -> dict:
    from omegaconf import OmegaConf

    from swarmvec.config import conf_dir

    return OmegaConf.to_container(OmegaConf.load(conf_dir() / "strategy" / f"{name}.yaml"))


def _manifest_of(strategies: list[str | None]) -> dict:
    """A manifest whose point g ran strategies[g] (None: the default, no strategy= override)."""
    return {
        "points": [
            {
                "point": g,
                "overrides": [] if name is None else [f"strategy={name}"],
                "grid": {},
                "config": {"strategy": _strategy_spec(name or "thesis")},
            }
            for g, name in enumerate(strategies)
        ]
    }


def test_the_strategies_where_recruit_has_no_effect_are_named():
    man = _manifest_of([None, "thesis", "decide_recruit", "random_walk", "occlusion", "stagnation"])
    assert analysis.no_recruitment(man) == {
        3: "random_walk has no recruitment",
        4: "occlusion has no recruitment",
        5: "stagnation has no recruitment",
    }
    # a strategy swept: its name from the grid; the states changed by overrides: unnamed
    q = {
        "point": 0,
        "grid": {"strategy": "random_walk"},
        "config": {"strategy": _strategy_spec("random_walk")},
    }
    assert analysis.recruitment_note(q) == "random_walk has no recruitment"
    assert analysis.recruitment_note({**q, "grid": {}}) == "its strategy has no recruitment"
    # recruitment states entered whatever recruit says: recruit has no effect, yet it recruits
    spec = _strategy_spec("random_walk")
    spec["states"]["avoid"]["recruitment"] = True
    assert analysis.recruitment_note({**q, "config": {"strategy": spec}}) == "random_walk ignores recruit"
    assert analysis.no_recruitment({"points": []}) == {}


def test_rows_of_a_strategy_without_recruitment_do_not_claim_recruitment(trials):
    """The summary's Strategy column, point labels (figures, lists) and the recruitment
    effect of a strategy that ignores recruit (random_walk) say so; thesis rows keep theirs."""
    no = {0: "random_walk has no recruitment", 1: "random_walk has no recruitment"}
    text = analysis.format_summary(analysis.summary(trials), no)
    rows = [ln for ln in text.splitlines() if ln.startswith("m = ")]
    assert "recruit=on (no effect: random_walk has no recruitment)" in rows[0]
    assert "recruit=off (no effect: random_walk has no recruitment)" in rows[1]
    assert "recruitment" not in rows[0].replace("no recruitment", "")
    assert "with recruitment" in rows[2] and "without recruitment" in rows[3]
    s = analysis.summary(trials)
    assert analysis.point_label(s.iloc[0], ["prey_mass", "recruit"], no) == ("3 kg, recruit=on (no effect)")
    assert analysis.point_label(s.iloc[2], ["prey_mass", "recruit"], no) == "4.5 kg, with recruitment"
    assert analysis.point_label(s.iloc[0], ["prey_mass", "recruit"]) == "3 kg, with recruitment"
    # --adequacy: no recruit comparison where recruit changes nothing (it would read 0)
    comps = analysis.adequacy(trials)["comparisons"]
    assert set(comps.loc[comps["key"] == "recruit", "prey_mass"]) == {3.0, 4.5}
    comps = analysis.adequacy(trials, no_recruit=no)["comparisons"]
    assert set(comps.loc[comps["key"] == "recruit", "prey_mass"]) == {4.5}
    # no recruitment effect where there is no recruitment: only the 4.5 kg pair is left
    e = analysis.recruit_effect(trials, no_recruit=no)
    assert e["prey_mass"].tolist() == [4.5]
    assert analysis.recruit_effect(trials, no_recruit={g: "x" for g in range(4)}).empty
    assert analysis.recruit_effect(trials)["prey_mass"].tolist() == [3.0, 4.5]


def test_a_point_whose_strategy_is_not_recorded_says_recruitment_unknown(tmp_path, trials, capsys):
    """A manifest without configs (an older or a foreign one; a directory of tables without a
    readable one) gave no_recruitment nothing, so every point read "with recruitment" /
    "without recruitment": what recruit did, guessed from what it was set to. Such a point now
    says what is known, recruit=on/off, and that its recruitment is unknown; its trials stay
    in the recruitment effect and the comparisons (a difference there is measured, not assumed
    away, as it is for a strategy known to have no recruitment)."""
    unknown = "recruitment unknown: its manifest records no strategy of this point"
    man = {
        "points": [{"point": g, "grid": dict(grid), "overrides": []} for g, grid in enumerate(THESIS_GRID)]
    }
    no = analysis.no_recruitment(man)
    assert no == {g: unknown for g in range(4)}
    assert analysis.recruitment_note({"point": 0, "config": {"n_robots": 5}}) == unknown
    text = analysis.format_summary(analysis.summary(trials), no)
    rows = [ln for ln in text.splitlines() if ln.startswith("m = ")]
    assert [re.split(r"\s{2,}", ln)[1] for ln in rows] == [
        f"recruit={v} ({unknown})" for v in ("on", "off") * 2
    ]
    assert "with recruitment" not in text and "without recruitment" not in text
    s = analysis.summary(trials)
    assert (
        analysis.point_label(s.iloc[1], ["prey_mass", "recruit"], no)
        == "3 kg, recruit=off (recruitment unknown)"
    )
    pd.testing.assert_frame_equal(
        analysis.recruit_effect(trials, no_recruit=no), analysis.recruit_effect(trials)
    )
    comps = analysis.adequacy(trials, no_recruit=no)["comparisons"]
    assert set(comps.loc[comps["key"] == "recruit", "prey_mass"]) == {3.0, 4.5}
    # the trials' points no manifest lists (write_dir's lists none; an unreadable one: none)
    absent = "recruitment unknown: no manifest describes this point"
    assert analysis.no_recruitment({"points": []}, trials) == {g: absent for g in range(4)}
    assert analysis.no_recruitment(_manifest_of([None, "random_walk"]), trials) == {
        1: "random_walk has no recruitment",
        2: absent,
        3: absent,
    }
    write_dir(tmp_path, trials)
    for _ in range(2):
        assert analysis.main([str(tmp_path)]) == 0
        out = capsys.readouterr().out
        cells = [re.split(r"\s{2,}", ln)[1] for ln in out.splitlines() if ln.startswith("m = ")]
        assert cells == [f"recruit={v} ({absent})" for v in ("on", "off") * 2], out
        (tmp_path / io.MANIFEST).write_text("{")  # unreadable: the tables alone


def test_the_recruitment_effect_and_adequacy_say_where_recruitment_is_unknown(tmp_path, trials, capsys):
    """Where the summary reads "recruit=on (recruitment unknown: ...)", the recruitment effect
    below it still said "time with - without", "A = P(slower with recruitment)" and "success 2/4
    with, 4/4 without", and --adequacy labelled the same points plain "recruit=on": what
    recruit did, where only what it was set to is known. They now say recruit=on / off and mark
    the pairs and points whose recruitment is unknown; known strategies read as before."""
    write_dir(tmp_path / "r", trials)  # a manifest listing no points: every point unknown
    assert analysis.main([str(tmp_path / "r"), "--adequacy", "--dest", str(tmp_path / "f")]) == 0
    out = capsys.readouterr().out
    effect = out.split("Recruitment effect")[1].split("\n\n")[0].splitlines()
    assert effect[0] == (
        ", paired by trial seed (time at recruit=on - at recruit=off, over trials transported in both; "
        "95 % t interval; A = P(slower at recruit=on)); recruitment unknown where marked (no manifest "
        "describes this point):"
    )
    assert effect[1].startswith("  prey_mass=3, n_robots=5 (recruitment unknown): +83.3 s")
    assert effect[1].endswith("; success 2/4 at recruit=on, 4/4 at recruit=off")
    assert "with" not in "\n".join(effect), effect
    rows = out.split("Have I run enough trials?")[1].splitlines()[4:8]
    assert [re.split(r"\s{2,}", r)[1] for r in rows] == [
        f"prey_mass={m}, recruit={v} (recruitment unknown)" for m in (3, 4.5) for v in ("on", "off")
    ]
    assert "  point 1 (prey_mass=3, recruit=off (recruitment unknown)): now ±" in out
    assert "  recruit off -> on (recruitment unknown) at prey_mass=4.5: " in out
    assert "  prey_mass 3 -> 4.5 at recruit=on (recruitment unknown): " in out
    # points 0 and 1 of a thesis strategy, 2 and 3 in no manifest: only the 4.5 kg pair is unknown
    no = analysis.no_recruitment(_manifest_of([None, None]), trials)
    effect = analysis.format_recruit_effect(analysis.recruit_effect(trials, no_recruit=no), no).splitlines()
    assert effect[1].startswith("  prey_mass=3, n_robots=5: +83.3 s")
    assert effect[1].endswith("; success 2/4 at recruit=on, 4/4 at recruit=off")
    assert effect[2].startswith("  prey_mass=4.5, n_robots=5 (recruitment unknown): ")
    report = analysis.format_adequacy(analysis.adequacy(trials, no_recruit=no))
    assert "  point 0 (prey_mass=3, recruit=on): now" in report
    assert "  point 2 (prey_mass=4.5, recruit=on (recruitment unknown)): now" in report
    assert "  recruit off -> on at prey_mass=3: " in report
    assert "  recruit off -> on (recruitment unknown) at prey_mass=4.5: " in report
    # every strategy known: as before
    known = analysis.no_recruitment(_manifest_of([None] * 4), trials)
    assert known == {}
    plain = analysis.format_recruit_effect(analysis.recruit_effect(trials, no_recruit=known), known)
    assert plain == analysis.format_recruit_effect(analysis.recruit_effect(trials))
    assert "(time with - without, " in plain and "success 2/4 with, 4/4 without" in plain
    assert "recruitment unknown" not in analysis.format_adequacy(analysis.adequacy(trials, no_recruit=known))


# ------------------------------------------------------------------ loading


def write_dir(out, trials, traj=None):
    out.mkdir(parents=True, exist_ok=True)
    traj = (
        traj
        if traj is not None
        else pd.DataFrame(
            {"point": [0], "trial": [0], "t_s": [0.0], "prey_x": [1.0], "prey_y": [2.0], "prey_speed": [0.0]}
        )
    )
    manifest = {"format": io.FORMAT, "points": []}  # a manifest of no grid point
    io.write_results(out, {"trials": trials, "trajectories": traj}, manifest, "a: 1\n")


def test_load_returns_both_tables(tmp_path, trials):
    write_dir(tmp_path, trials)
    t, tr = analysis.load(tmp_path)
    pd.testing.assert_frame_equal(t, trials, check_dtype=False)
    assert len(tr) == 1


@pytest.mark.parametrize(
    "damage,fragment",
    [
        (lambda p: (p / "trials.parquet").unlink(), "no trials.parquet here"),
        (lambda p: pd.DataFrame({"a": [1]}).to_parquet(p / "trials.parquet"), "not one written by swarmvec"),
        (lambda p: (p / "trajectories.parquet").write_bytes(b"garbage"), "not a readable Parquet file"),
        (
            lambda p: io.write_table(pd.DataFrame({"point": [0]}), p / "trials.parquet", "trials"),
            "missing columns",
        ),
    ],
)
def test_load_explains_what_is_wrong(tmp_path, trials, damage, fragment):
    write_dir(tmp_path, trials)
    damage(tmp_path)
    with pytest.raises(io.ResultsError, match=fragment):
        analysis.load(tmp_path)


def test_load_of_a_missing_directory(tmp_path):
    with pytest.raises(io.ResultsError, match="no such results directory"):
        analysis.load(tmp_path / "nope")


def test_a_file_given_for_the_results_directory_is_said_to_be_one_by_every_reading_command(
    tmp_path, trials, capsys
):
    """OUT/trials.parquet given for OUT: every command reading a results directory says it is
    a file and names OUT (it had said "no such results directory")."""
    from swarmvec import merge, plots, replay, view

    out = tmp_path / "r"
    write_dir(out, trials)
    part = out / "trials" / "point=0" / "part-0.parquet"  # a dataset's part: the run two levels up
    part.parent.mkdir(parents=True)
    part.write_bytes(b"")
    (tmp_path / "loose.parquet").write_bytes(b"")
    readers = [
        (analysis.main, []),
        (plots.main, ["--dest", str(tmp_path / "figs")]),
        (replay.main, ["--trial", "0", "--quiet"]),
        (view.main, ["--out", str(tmp_path / "v.html")]),
    ]

    def every_reader_says(path, want, readers):
        with pytest.raises(io.ResultsError, match="^" + re.escape(want)):
            analysis.load(path)
        for main, rest in readers:
            assert main([str(path), *rest]) == 2
            err = capsys.readouterr().err.strip()
            assert len(err.splitlines()) == 1 and f": error: {want}" in err, err

    for f, want in (
        (out / "trials.parquet", f"{out / 'trials.parquet'}: a file; give the results directory ({out})"),
        (part, f"{part}: a file; give the results directory ({out})"),
        (tmp_path / "loose.parquet", f"{tmp_path / 'loose.parquet'}: a file, not a results directory"),
    ):
        every_reader_says(f, want, [*readers, (merge.main, ["--into", str(tmp_path / "m")])])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loose.parquet", "r"]  # nothing written
    # a directory of the run given for it: said so, naming the run (it had said "not a swarmvec
    # results directory")
    for d in (out / "trials", part.parent):
        every_reader_says(
            d, f"{d}: a directory inside a results directory; give the results directory ({out})", readers
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loose.parquet", "r"]


def test_a_run_before_its_first_saved_trial_is_an_incomplete_run_and_a_live_one_says_so(tmp_path, capsys):
    """A sweep compiling the engine or on its first chunk has run.json and its lock, no
    table yet: analysis says it is that run (and, while it is live, to wait for it), not
    "not a swarmvec results directory"."""
    out = tmp_path / "run"
    out.mkdir()
    (out / io.RUN_STATE).write_text('{"n_trials": 600}')
    assert analysis.main([str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not a swarmvec" not in err, err
    assert "an incomplete run (0 of 600 trials done, no manifest.json), run the same sweep command" in err
    live = outdir.hold(out)  # the sweep's own lock, as a live run holds it
    try:
        assert analysis.main([str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "still being written by a live run (pid " in err, err
        assert "wait for it to finish" in err and "run the same sweep command" not in err
    finally:
        live.release()
    with pytest.warns(UserWarning), pytest.raises(io.ResultsError, match="no trial saved yet; nothing"):
        analysis.load(out, partial=True)
    assert sorted(p.name for p in out.iterdir()) == [io.RUN_STATE]  # nothing written


def test_analysis_command_prints_the_table(tmp_path, trials, capsys):
    write_dir(tmp_path, trials)
    assert analysis.main([str(tmp_path)]) == 0
    assert re.search(r"^m = 3 kg +recruit=on \(", capsys.readouterr().out, re.M)  # the table
    assert analysis.main([str(tmp_path / "nope")]) == 2


def test_recruit_effect_pairs_trials_by_index():
    rows = []
    for rec, times in ((True, [110.0, 120.0, float("nan")]), (False, [100.0, 100.0, 90.0])):
        for k, t in enumerate(times):
            rows.append(
                dict(
                    point=int(not rec),
                    trial=k,
                    prey_mass=3.0,
                    recruit=rec,
                    n_robots=5,
                    transport_time_s=t,
                    success=t == t,
                )
            )
    e = analysis.recruit_effect(pd.DataFrame(rows))
    assert len(e) == 1
    r = e.iloc[0]
    assert r["n_pairs"] == 2 and r["time_diff_mean_s"] == pytest.approx(15.0)  # (10 + 20) / 2
    assert r["time_diff_ci95_lo_s"] < 15.0 < r["time_diff_ci95_hi_s"]
    assert (r["success_on"], r["success_off"], r["n_trials"]) == (2, 3, 3)
    text = analysis.format_recruit_effect(e)
    assert "+15.0 s" in text and "over 2 pairs" in text and "success 2/3 with, 3/3 without" in text
    assert analysis.recruit_effect(pd.DataFrame(rows[:3])).empty  # one arm only


def test_one_transported_trial_or_pair_is_said_in_words_not_as_a_dash():
    """One trial transported at recruit=on, one pair in all (none in the first half): the
    reports printed "± -", "±- s", "~-", "- s," and "[95 % CI -, -]"; they say what is missing."""
    grid = [{"prey_mass": 3.0, "recruit": r, "n_robots": 5} for r in (True, False)]
    trials = make_trials(grid, [[math.nan, math.nan, 50.0, math.nan], [math.nan, 60.0, 70.0, math.nan]])
    summary = analysis.format_summary(analysis.summary(trials))
    effect = analysis.format_recruit_effect(analysis.recruit_effect(trials))
    adequacy = analysis.format_adequacy(analysis.adequacy(trials))
    for text in (summary, effect, adequacy):
        for bit in (" ± - ", "~-", "±-", "nan", "- s", "CI -,"):
            assert bit not in text, (bit, text)
    (on,) = [ln for ln in summary.splitlines() if "with recruitment" in ln]
    assert "50.0 (one trial)" in on and "11.77 (one trial)" in on
    assert "  prey_mass=3, n_robots=5: -20.0 s over 1 pair, too few for an interval; A = " in effect
    assert (
        "now ±33 pp and no mean-time interval (one transported trial) with 4; ~286 for ±5 pp, "
        "too few transported trials to estimate how many for ±5 %"
    ) in adequacy
    (comp,) = [ln for ln in adequacy.splitlines() if ln.startswith("  recruit off -> on: ")]
    assert comp.startswith("  recruit off -> on: -20.0 s over 1 pair, too few for an interval, A = ")
    assert "; half: no transported pairs, A = " in comp
    assert comp.endswith("-> not resolved: too few pairs to estimate how many would resolve it")


# ------------------------------------------------------------------ pandas 3 and missing strings


def test_no_nan_thesis_rows_for_points_beside_thesis_ones():
    """pandas 3 (what a fresh install resolves) stores a missing string as NaN, which is
    truthy: a custom point beside a thesis point printed 'thesis nan* (nan%)'."""
    grid = [{"prey_mass": 3.0, "recruit": True, "n_robots": n} for n in (3, 5, 8)]
    s = analysis.summary(make_trials(grid, [[10.0], [20.0], [30.0]]))
    assert s["thesis_success"].isna().tolist() == [True, False, True]
    # both ways a missing string is stored: NaN in pandas' str dtype (pandas 3) and None in
    # an object column (pandas 2), whichever pandas this is
    for col in (s["thesis_success"].astype("str"), s["thesis_success"].astype(object)):
        text = analysis.format_summary(
            s.assign(thesis_success=col.where(col.notna(), None) if col.dtype == object else col)
        )
        assert "nan" not in text.lower()
        assert [ln.split()[0] for ln in text.splitlines() if "thesis" in ln.split()[:1]] == ["thesis"]
        assert text.count("48/50*") == 1


# ------------------------------------------------------------------ intervals


def test_summary_intervals_are_wilson_and_student_t(trials):
    from scipy import stats as sps

    s = analysis.summary(trials).set_index("point")
    ci = sps.binomtest(2, 4).proportion_ci(method="wilson")
    assert (s.at[0, "success_ci_lo"], s.at[0, "success_ci_hi"]) == pytest.approx((ci.low, ci.high))
    ok = np.array([100.0, 200.0])
    lo, hi = sps.t.interval(0.95, 1, loc=ok.mean(), scale=sps.sem(ok))
    assert (s.at[0, "transport_time_ci_lo_s"], s.at[0, "transport_time_ci_hi_s"]) == pytest.approx((lo, hi))
    assert s.at[3, "success_ci_lo"] == 0.0 and s.at[1, "success_ci_hi"] == 1.0
    assert math.isnan(s.at[3, "transport_time_ci_lo_s"])
    text = analysis.format_summary(analysis.summary(trials))
    assert f"{100 * ci.low:.0f}–{100 * ci.high:.0f}%" in text and f"[{lo:.1f}, {hi:.1f}]" in text
    assert "Wilson" in text and "Student t" in text


def paired_rows(on_times, off_times, **grid):
    rows = []
    for rec, times in ((True, on_times), (False, off_times)):
        for k, t in enumerate(times):
            rows.append(
                dict(
                    point=int(not rec),
                    trial=k,
                    prey_mass=3.0,
                    recruit=rec,
                    n_robots=5,
                    transport_time_s=t,
                    success=t == t,
                    **grid,
                )
            )
    return pd.DataFrame(rows)


def test_recruit_effect_interval_is_student_t_at_small_n():
    from scipy import stats as sps

    on, off = [110.0, 125.0, 101.0, float("nan")], [100.0, 100.0, 98.0, 90.0]
    e = analysis.recruit_effect(paired_rows(on, off)).iloc[0]
    d = np.array([10.0, 25.0, 3.0])
    lo, hi = sps.t.interval(0.95, 2, loc=d.mean(), scale=sps.sem(d))  # t(2) = 4.30, not 1.96
    assert (e["time_diff_ci95_lo_s"], e["time_diff_ci95_hi_s"]) == pytest.approx((lo, hi))
    # A over all four pairs, the never-transported one counted as the slowest
    u = sps.mannwhitneyu([110.0, 125.0, 101.0, np.inf], off).statistic
    assert e["a_slower"] == pytest.approx(u / 16) and e["a_magnitude"] == "large"


def test_recruit_effect_names_and_prints_its_intervals_level():
    """At confidence=0.9 the interval is a 90 % one, and its columns and text say so (they
    said ci95 and 95 % at any level)."""
    from scipy import stats as sps

    on, off = [110.0, 125.0, 101.0, 130.0], [100.0, 100.0, 98.0, 90.0]
    e = analysis.recruit_effect(paired_rows(on, off), confidence=0.9)
    d = np.array(on) - np.array(off)
    lo, hi = sps.t.interval(0.9, 3, loc=d.mean(), scale=sps.sem(d))
    r = e.iloc[0]
    assert (r["time_diff_ci90_lo_s"], r["time_diff_ci90_hi_s"]) == pytest.approx((lo, hi))
    assert not any("ci95" in c for c in e.columns)
    text = analysis.format_recruit_effect(e)
    assert "90 % t interval" in text and "90 % CI" in text and "95" not in text
    assert "95 % CI" in analysis.format_recruit_effect(analysis.recruit_effect(paired_rows(on, off)))


def test_a_paired_transport_metric_leaves_out_the_trials_that_never_reached_the_nest():
    """path_efficiency of a trial that never reached the nest is its partial path's, not a
    transport's: the mean difference is over the pairs where both reached it, and A counts
    such a trial as the least efficient (docs/statistics.md), as for the transport time."""
    from scipy import stats as sps

    on, off = [110.0, 125.0, 101.0, float("nan")], [100.0, 100.0, 98.0, 90.0]
    tr = paired_rows(on, off)
    tr["transported"] = tr["transport_time_s"].notna()
    # partial paths of the failed trial: short, so counted as values they would win
    tr["path_efficiency"] = np.where(tr["transported"], 1.0 + tr["transport_time_s"] / 1000, 0.5)
    e = analysis.paired_effect(tr, "recruit", metric="path_efficiency").iloc[0]
    assert (e["n_trials"], e["n_pairs"]) == (4, 3)
    eff_on = np.array([1.110, 1.125, 1.101])
    eff_off = np.array([1.100, 1.100, 1.098])
    # key recruit: from False (off) to True (on)
    assert e["diff_mean"] == pytest.approx((eff_on - eff_off).mean())
    u = sps.mannwhitneyu([*eff_on, np.inf], [*eff_off, 1.090]).statistic
    assert e["a_slower"] == pytest.approx(u / 16)
    # a metric every trial has keeps every pair
    tr["mean_pushers"] = np.arange(len(tr), dtype=float)
    assert analysis.paired_effect(tr, "recruit", metric="mean_pushers").iloc[0]["n_pairs"] == 4


def timed_points(key: str, times: dict, **grid) -> pd.DataFrame:
    """Trials of one grid point per value of `key` (3 kg, recruitment on), with transport
    times `times[value]` (NaN: never transported)."""
    rows = []
    for g, (v, ts) in enumerate(times.items()):
        for k, t in enumerate(ts):
            rows.append(
                {
                    "point": g,
                    "trial": k,
                    "prey_mass": 3.0,
                    "recruit": True,
                    **grid,
                    key: v,
                    "transport_time_s": t,
                    "success": t == t,
                }
            )
    return pd.DataFrame(rows)


def test_a_swept_words_effects_and_table_follow_the_sweeps_order():
    """strategy=thesis,random_walk: the effect is thesis -> random_walk and the table along
    strategy lists thesis first (both were alphabetical: random_walk -> thesis)."""
    times = {"thesis": [200.0, 210.0, 190.0], "random_walk": [300.0, 320.0, 280.0]}
    tr = timed_points("strategy", times, n_robots=5)
    e = analysis.paired_effect(tr, "strategy")
    assert e[["from", "to"]].values.tolist() == [["thesis", "random_walk"]]
    assert e["diff_mean"].iloc[0] == pytest.approx(100.0)
    full = make_trials(
        [
            {"prey_mass": 3.0, "recruit": True, "n_robots": 5, "strategy": s}
            for s in ("thesis", "random_walk")
        ],
        [[200.0, 210.0], [300.0, 320.0]],
    )
    assert analysis.by_key(full, "strategy")["strategy"].tolist() == ["thesis", "random_walk"]


def test_paired_effect_of_a_numeric_key_pairs_neighbouring_values():
    times = {3: [300.0, 280.0, 310.0], 5: [200.0, 190.0, 215.0], 8: [150.0, 150.0, float("nan")]}
    tr = timed_points("n_robots", times)
    e = analysis.paired_effect(tr, "n_robots")
    assert e[["from", "to", "n_trials", "n_pairs"]].values.tolist() == [[3, 5, 3, 3], [5, 8, 3, 2]]
    assert e["diff_mean"].tolist() == pytest.approx([(-100 - 90 - 95) / 3, (-50 - 40) / 2])
    assert e["a_slower"].iloc[0] == 0.0 and e["success_to"].tolist() == [3, 2]
    assert analysis.paired_effect(tr, "prey_mass").empty  # one value only


@pytest.mark.parametrize(
    "key,metric,fragment",
    [
        # a typo was an empty frame, as if the key had one value
        ("n_robot", "transport_time_s", "key n_robot: not a grid column of this run; its grid columns are "),
        # a metric is no key: an "effect of success" was computed
        ("success", "transport_time_s", "key success: not a grid column"),
        ("n_robots", "transport_tim", "metric transport_tim: not a numeric metric of the trials; one of "),
        ("n_robots", "success", "metric success: not a numeric metric"),  # bool: a TypeError
    ],
)
def test_paired_effect_of_a_key_or_metric_the_run_lacks_names_it_and_what_there_is(key, metric, fragment):
    rows = [
        dict(point=g, trial=k, prey_mass=3.0, recruit=True, n_robots=n, transport_time_s=t, success=True)
        for g, n in enumerate((3, 5))
        for k, t in enumerate((200.0, 210.0))
    ]
    with pytest.raises(io.ResultsError) as e:
        analysis.paired_effect(pd.DataFrame(rows), key, metric=metric)
    msg = str(e.value)
    assert fragment in msg and len(msg.splitlines()) == 1, msg
    # what is allowed: the grid columns for a key, the numeric metrics for a metric
    assert ("prey_mass, recruit, n_robots" if metric == "transport_time_s" else "transport_time_s") in msg


# ------------------------------------------------------------------ --by KEY and adequacy

N_GRID = [{"prey_mass": 3.0, "recruit": r, "n_robots": n} for r in (True, False) for n in (4, 6, 8)]


@pytest.fixture
def swept() -> pd.DataFrame:
    rng = np.random.default_rng(11)
    times = [
        list(np.where(rng.random(20) < 0.1, np.nan, rng.normal(400 / g["n_robots"] * 10, 30, 20)))
        for g in N_GRID
    ]
    return make_trials(N_GRID, times, limit_per_kg=1000.0)


def test_by_key_orders_the_summary_along_the_key(swept):
    s = analysis.by_key(swept, "n_robots")
    assert s[["recruit", "n_robots"]].values.tolist() == [
        [False, 4],
        [False, 6],
        [False, 8],
        [True, 4],
        [True, 6],
        [True, 8],
    ]
    pd.testing.assert_frame_equal(s.sort_values("point").reset_index(drop=True), analysis.summary(swept))
    text = analysis.format_by_key(s, "n_robots")
    assert text.splitlines()[1].split()[:3] == ["recruit", "n_robots", "Success"]
    # from Python the argument is named, not the command's --by (which the command test sees)
    with pytest.raises(io.ResultsError, match="^key gear: not a grid column.*swept: recruit, n_robots"):
        analysis.by_key(swept, "gear")
    with pytest.raises(io.ResultsError, match="^key gear: not a grid column"):
        analysis.check_key(swept, "gear")


def test_adequacy_on_nested_subsets_is_the_summary_of_the_first_n_trials(swept):
    rep = analysis.adequacy(swept)
    g = rep["growth"]
    assert sorted(set(g["n"])) == [5, 10, 20] and len(g) == 6 * 3
    for n in (5, 10, 20):
        first = analysis.summary(swept[swept["trial"] < n]).set_index("point")
        got = g[g["n"] == n].set_index("point")
        for c in ("success_rate", "success_ci_lo", "transport_time_mean_s", "transport_time_ci_hi_s"):
            np.testing.assert_allclose(got[c], first[c])
    need = rep["needed"].set_index("point")
    full = analysis.summary(swept).set_index("point")
    np.testing.assert_allclose(need["success_halfwidth"], (full["success_ci_hi"] - full["success_ci_lo"]) / 2)
    assert (need["trials_for_success_target"] > 20).all()  # +-5 pp takes more than 20
    c = rep["comparisons"]
    assert set(c["key"]) == {"recruit", "n_robots"} and len(c) == 3 + 4
    big = c[(c["key"] == "n_robots") & (c["from"] == 4)]
    assert big["resolved"].all() and (big["diff_mean"] < -100).all() and big["settled"].all()
    assert (big["a_magnitude"] == "large").all()
    text = analysis.format_adequacy(rep)
    assert "n_robots 4 -> 6 at recruit=off" in text and "more trials are unlikely to change it" in text
    assert "(the run with trials=n" in text and not rep["merged"]
    # an unresolved comparison's pairs: 80 % power at the difference and spread seen
    open_ = c[~c["resolved"] & (c["n_pairs"] > 1)]
    assert len(open_)
    for _, r in open_.iterrows():
        assert r["pairs_to_resolve"] == stats.n_for_power(r["diff_sd"], r["diff_mean"])
    # merged seeds: the nested subsets are taken trial by trial across them, and said so
    two = pd.concat([swept.assign(master_seed=0), swept.assign(master_seed=1)], ignore_index=True)
    text2 = analysis.format_adequacy(analysis.adequacy(two))
    assert "trial 0 of every seed, then trial 1" in text2 and "(the run with trials=n" not in text2


def test_the_table_along_a_key_names_recruitment_as_the_summary_does(tmp_path, swept, capsys):
    """--by's table showed recruit as True/False, where the summary's Strategy column says
    "with recruitment" / "without recruitment" (and of a strategy without recruitment what
    recruit=on/off does): the same words now, as a series and as the key itself."""
    s = analysis.by_key(swept, "n_robots")
    rows = analysis.format_by_key(s, "n_robots").splitlines()[4:]
    assert [r.split("  ")[0] for r in rows] == ["without recruitment"] * 3 + ["with recruitment"] * 3
    along = analysis.format_by_key(analysis.by_key(swept, "recruit"), "recruit").splitlines()[4:]
    assert [r.split()[1:3] for r in along] == [["without", "recruitment"], ["with", "recruitment"]] * 3
    note = "random_walk has no recruitment"
    noted = analysis.format_by_key(s, "n_robots", {3: note, 0: note}).splitlines()[4:]
    assert re.split(r"\s{2,}", noted[0])[:2] == [f"recruit=off (no effect: {note})", "4"]
    assert re.split(r"\s{2,}", noted[3])[:2] == [f"recruit=on (no effect: {note})", "4"]
    write_dir(tmp_path / "r", swept)
    assert analysis.main([str(tmp_path / "r"), "--by", "recruit", "--dest", str(tmp_path / "f")]) == 0
    summary, table = capsys.readouterr().out.split("Along recruit")
    cells = {re.split(r"\s{2,}", ln)[1] for ln in table.splitlines()[4:10]}  # its six rows
    assert len(cells) == 2 and "True" not in table and "False" not in table
    assert cells == {re.split(r"\s{2,}", ln)[1] for ln in summary.splitlines() if ln.startswith("m = ")}


def test_the_table_along_a_key_writes_grid_values_as_the_summary_does(tmp_path, trials, capsys):
    """--by's table printed grid values as pandas holds them: prey mass "3.0" where the command
    line said 3 and the summary above it says "m = 3 kg", a swept float series likewise. They
    read as the summary's sensors.ir.range_m=1 cells do (3, 4.5, 1), counts as they are."""

    def cells(text: str) -> list[list[str]]:  # the two first cells of each row under the rule
        return [re.split(r"\s{2,}", ln)[:2] for ln in text.splitlines()[4:]]

    write_dir(tmp_path / "r", trials)
    assert analysis.main([str(tmp_path / "r"), "--by", "prey_mass", "--dest", str(tmp_path / "f")]) == 0
    table = "Along prey_mass" + capsys.readouterr().out.split("Along prey_mass")[1]
    assert [c[1] for c in cells(table)[:4]] == ["3", "4.5", "3", "4.5"], table
    grid = [
        {"prey_mass": 3.0, "recruit": True, "n_robots": n, "sensors.ir.range_m": r}
        for n in (4, 6)
        for r in (0.5, 1.0)
    ]
    s = analysis.by_key(make_trials(grid, [[100.0, 200.0]] * 4), "n_robots")
    assert cells(analysis.format_by_key(s, "n_robots")) == [
        ["0.5", "4"],
        ["0.5", "6"],
        ["1", "4"],
        ["1", "6"],
    ]
    s = analysis.by_key(make_trials(grid, [[100.0, 200.0]] * 4), "sensors.ir.range_m")
    assert [c[1] for c in cells(analysis.format_by_key(s, "sensors.ir.range_m"))] == ["0.5", "1"] * 2


def test_the_trials_a_target_needs_are_whole_numbers_like_the_figures_beside_them(swept):
    """The trials a +-5 pp success interval needs were printed as they came: of trials whose
    grid columns are all numbers (recruit as 0/1) pandas hands each row over as floats, and the
    report read "point 0.0 ... with 20.0; ~141.0 for ±5 pp, ~5 for ±5 %" (its table's point and
    n likewise). They are whole numbers now, as the figures beside them."""
    rep = analysis.adequacy(swept.astype({"recruit": int}))
    text = analysis.format_adequacy(rep)
    need = rep["needed"]
    lines = [ln for ln in text.splitlines() if ln.startswith("  point ")]
    assert len(lines) == len(need) == 6
    for ln, (_, r) in zip(lines, need.iterrows()):
        assert ln.startswith(f"  point {int(r['point'])} (recruit=")
        assert f" with {int(r['n_trials'])}; ~{int(r['trials_for_success_target'])} for ±5 pp, " in ln, ln
    table = [ln.split() for ln in text.splitlines()[4 : 4 + len(rep["growth"])]]
    growth = rep["growth"][["point", "n"]].values
    assert [(t[0], t[3]) for t in table] == [(str(p), str(n)) for p, n in growth]


def test_the_analysis_command_by_key_and_adequacy_writes_the_figures(tmp_path, swept, capsys):
    write_dir(tmp_path / "r", swept)
    rc = analysis.main(
        [
            str(tmp_path / "r"),
            "--by",
            "n_robots",
            "--adequacy",
            "--format",
            "pdf",
            "--dest",
            str(tmp_path / "figs"),
        ]
    )
    out = capsys.readouterr().out
    assert rc == 0 and "Along n_robots" in out and "Have I run enough trials?" in out
    for name in ("by-n_robots.pdf", "adequacy.pdf"):
        assert str(tmp_path / "figs" / name) in out
        assert (tmp_path / "figs" / name).read_bytes()[:5] == b"%PDF-"


@pytest.mark.parametrize(
    "where,asked,fragment",
    [
        ("afile/figs", ["--by", "n_robots"], "cannot write the figures ({afile} is a file, not a directory)"),
        ("afile", ["--by", "n_robots"], "exists and is not a directory; give a directory for the figures"),
        ("afile", ["--adequacy"], "exists and is not a directory"),
        ("afile", [], "exists and is not a directory"),  # given, if unused: said, not ignored
    ],
)
def test_a_dest_that_cannot_be_written_is_named_in_one_line_before_anything_is_printed(
    tmp_path, swept, capsys, where, asked, fragment
):
    write_dir(tmp_path / "r", swept)
    afile = tmp_path / "afile"
    afile.write_text("")
    dest = tmp_path / where
    assert analysis.main([str(tmp_path / "r"), *asked, "--dest", str(dest)]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert len(err.splitlines()) == 1 and f"--dest {dest}: {fragment.format(afile=afile)}" in err, err
    assert cap.out == ""  # not the tables and then the failure
    assert afile.read_text() == "" and sorted(p.name for p in tmp_path.iterdir()) == ["afile", "r"]


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_a_dest_nobody_can_write_is_named_before_anything_is_printed(tmp_path, swept, capsys):
    # /proc takes no new directory, not even root's, though os.access says root may write there
    write_dir(tmp_path / "r", swept)
    dest = "/proc/swarmvec-figures"
    assert analysis.main([str(tmp_path / "r"), "--by", "n_robots", "--dest", dest]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert len(err.splitlines()) == 1 and f"--dest {dest}: cannot write the figures" in err, err
    assert cap.out == ""  # not the tables and then the failure
    # a directory that can be written is left as it was: the probe makes nothing that stays
    figs = tmp_path / "new" / "figs"
    analysis_dest_ok = analysis.main([str(tmp_path / "r"), "--dest", str(figs)])
    assert analysis_dest_ok == 0 and not (tmp_path / "new").exists()


def _bars(ax) -> set[tuple[float, float, float]]:
    """(x, lo, hi) of every error bar an axes draws."""
    from matplotlib.collections import LineCollection

    segs = [seg for c in ax.collections if isinstance(c, LineCollection) for seg in c.get_segments()]
    return {(round(a[0], 6), round(a[1], 6), round(b[1], 6)) for a, b in segs}


def _want(s: pd.DataFrame, key: str, lo: str, hi: str, scale: float = 1.0) -> set:
    ok = s[s[lo].notna() & s[hi].notna()]
    return {
        (round(x, 6), round(a * scale, 6), round(b * scale, 6)) for x, a, b in zip(ok[key], ok[lo], ok[hi])
    }


def _legend(fig) -> list[str]:
    return [t.get_text() for leg in fig.legends for t in leg.get_texts()]


def test_by_key_figure_draws_every_interval_there_is_and_only_promises_those(swept):
    from swarmvec import plots

    s = analysis.by_key(swept, "n_robots")
    # an interval missing between two that exist (too few successes there): its neighbours'
    # are still drawn, where a band between neighbours would draw nothing for the series
    gap = (s["recruit"]) & (s["n_robots"] == 6)
    s.loc[gap, ["transport_time_ci_lo_s", "transport_time_ci_hi_s"]] = np.nan
    fig = plots.fig_by_key(s, "n_robots")
    success, time, eff = fig.axes[:3]
    assert _bars(success) == _want(s, "n_robots", "success_ci_lo", "success_ci_hi", 100.0)
    assert _bars(time) == _want(s, "n_robots", "transport_time_ci_lo_s", "transport_time_ci_hi_s")
    assert len(_bars(time)) == 5 and len(_bars(eff)) == 6
    assert any(
        t.startswith("95 % interval (Wilson for success; Student t for the means)") for t in _legend(fig)
    )
    assert [ax.get_xlabel() for ax in fig.axes[:3]] == ["number of robots"] * 3
    # one value of the key and one series: still its intervals, whole-number ticks, and the
    # series named by its setting (its means are over successful trials, not "all trials")
    one = s[(s["n_robots"] == 4) & s["recruit"]]
    one = one.assign(transport_time_ci_lo_s=np.nan, transport_time_ci_hi_s=np.nan)
    one = one.assign(path_efficiency_ci_lo=np.nan, path_efficiency_ci_hi=np.nan)
    fig = plots.fig_by_key(one, "n_robots")
    fig.canvas.draw()
    assert _bars(fig.axes[0]) == _want(one, "n_robots", "success_ci_lo", "success_ci_hi", 100.0)
    assert not _bars(fig.axes[1]) and not _bars(fig.axes[2])
    texts = _legend(fig)
    assert "all trials" not in texts and "3 kg, with recruitment" in texts
    interval = [t for t in texts if t.startswith("95 % interval")]
    assert interval == [
        "95 % interval (Wilson for success); none for the means: fewer than two successful trials"
    ]
    ticks = [v for v in fig.axes[0].get_xticks() if 3 <= v <= 5]
    assert 4 in ticks and all(float(v).is_integer() for v in ticks)
    # a continuous key gets its unit
    fig = plots.fig_by_key(analysis.by_key(make_trials(THESIS_GRID, TIMES), "prey_mass"), "prey_mass")
    assert fig.axes[0].get_xlabel() == "prey mass (kg)"
    assert plots.key_label("sensors.ir.range_m") == "sensors.ir.range (m)"


def test_the_figure_along_recruit_names_its_ticks_as_the_table_does(swept):
    """The figure along recruit (analysis --by recruit) ticked its axis "False" / "True", where
    the table beside it says "without recruitment" / "with recruitment": its ticks are "without"
    / "with" under the axis "recruitment", and what recruit was set to where some point's
    strategy has no recruitment or is not known."""
    from swarmvec import plots

    s = analysis.by_key(swept, "recruit")
    for no_recruit, want in (
        (None, ["without", "with"]),
        ({0: "random_walk has no recruitment"}, ["recruit=off", "recruit=on"]),
        (
            {1: f"{analysis.RECRUITMENT_UNKNOWN}: no manifest describes this point"},
            ["recruit=off", "recruit=on"],
        ),
    ):
        fig = plots.fig_by_key(s, "recruit", no_recruit)
        for ax in fig.axes[:3]:
            assert ax.get_xlabel() == "recruitment"
            assert [t.get_text() for t in ax.get_xticklabels()] == want
    # another category keeps its values
    assert plots._tick("scenario", "obstacles", True) == "obstacles"


def test_a_by_key_series_whose_points_have_different_notes_says_what_some_are(swept):
    """A series of the figure along a key took its points' note only where all had one and the
    same: one point of recruitment unknown among known ones left the series "with recruitment",
    a claim for a point whose strategy is not known. Such a series now reads recruit as it was
    set and what some of its points are; a series of one note, or none, reads as before."""
    from swarmvec import plots

    unknown = f"{analysis.RECRUITMENT_UNKNOWN}: no manifest describes this point"
    walk = "random_walk has no recruitment"
    s = analysis.by_key(swept, "n_robots")  # series recruit off (points 3..5) and on (0..2)

    def series(no_recruit) -> list[str]:
        return [t for t in _legend(plots.fig_by_key(s, "n_robots", no_recruit)) if "95 %" not in t]

    assert series(None) == ["without recruitment", "with recruitment"]
    assert series({0: unknown, 3: walk}) == [
        "recruit=off (no effect at some points)",
        "recruit=on (recruitment unknown at some points)",
    ]
    assert series({1: unknown, 2: walk}) == [
        "without recruitment",
        "recruit=on (recruitment unknown / no effect at some points)",
    ]
    assert series({0: unknown, 1: unknown, 2: unknown}) == [
        "without recruitment",
        "recruit=on (recruitment unknown)",
    ]
    # no series: the run's one line, named by what every point holds
    on = swept[swept["recruit"]]
    one = analysis.by_key(on, "n_robots")
    (label,) = _legend(plots.fig_by_key(one, "n_robots", {2: unknown}))[:1]
    assert label == "3 kg, recruit=on (recruitment unknown at some points)"
    assert _legend(plots.fig_by_key(one, "n_robots"))[0] == "3 kg, with recruitment"


def test_adequacy_figure_draws_the_slope_it_names(swept):
    from swarmvec import plots

    for trials, slope in ((swept, True), (swept[swept["trial"] < 3], False)):  # n = 5, 10, 20; n = 3
        fig = plots.fig_adequacy(analysis.adequacy(trials))
        dashed = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_linestyle() == "--"]
        named = any("1/√n" in t for t in _legend(fig))
        assert bool(dashed) == slope and named == slope


@pytest.mark.parametrize(
    "args,fragment",
    [
        (["--by", "nope"], "--by nope: not a grid column"),
        (["--dpi", "0"], "argument --dpi: 0: must be in 20..1200"),
    ],
)
def test_the_analysis_command_rejects_bad_options_in_one_line(tmp_path, swept, capsys, args, fragment):
    write_dir(tmp_path / "r", swept)
    assert analysis.main([str(tmp_path / "r"), *args]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and len(cap.err.strip().splitlines()) == 1 and fragment in cap.err


@pytest.mark.parametrize("text", ["{bad", "[1, 2]", '{"format": "other"}'])
def test_the_analysis_command_notes_a_manifest_it_cannot_read(tmp_path, swept, capsys, text):
    """A results directory whose manifest.json is there but unreadable (cut short, edited):
    its tables are summarised on their grid columns alone, as without one, and a note line
    names the file and what is wrong with it. It was taken for no manifest at all, silently
    (every point's recruitment "unknown: no manifest describes this point")."""
    write_dir(tmp_path / "r", swept)
    assert analysis.main([str(tmp_path / "r")]) == 0
    assert capsys.readouterr().err == ""
    (tmp_path / "r" / "manifest.json").write_text(text)
    assert analysis.main([str(tmp_path / "r")]) == 0
    cap = capsys.readouterr()
    (note,) = cap.err.strip().splitlines()
    assert note.startswith(f"swarmvec.analysis: note: {tmp_path / 'r' / 'manifest.json'}: "), note
    assert note.endswith("; the tables are read on their grid columns alone"), note
    assert "no manifest describes this point" in cap.out


# ------------------------------------------------------------------ reading stays light

LIGHT = """
import sys
import swarmvec.analysis as a, swarmvec.plots as p, swarmvec.view as v
t, tr = a.load(sys.argv[1])
s = a.summary(t); a.format_summary(s); a.format_recruit_effect(a.recruit_effect(t))
a.format_by_key(a.by_key(t, "n_robots"), "n_robots"); a.format_adequacy(a.adequacy(t))
p.fig_by_key(a.by_key(t, "n_robots"), "n_robots"); p.fig_adequacy(a.adequacy(t))
heavy = sorted(m for m in sys.modules if m.split(".")[0] in ("numba", "hydra", "omegaconf", "llvmlite")
               or m in ("swarmvec.engine", "swarmvec.api", "swarmvec.config", "swarmvec.tables"))
print(heavy)
"""


def test_reading_results_imports_neither_numba_nor_hydra(tmp_path, swept):
    import subprocess
    import sys
    from pathlib import Path

    write_dir(tmp_path / "r", swept)
    root = Path(__file__).resolve().parent.parent
    p = subprocess.run(
        [sys.executable, "-c", LIGHT, str(tmp_path / "r")],
        capture_output=True,
        text=True,
        timeout=300,
        env={**__import__("os").environ, "PYTHONPATH": str(root)},
    )
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]"


def test_the_light_column_names_are_the_ones_the_engine_writes():
    """columns.py (read without the engine) must list what tables.py writes."""
    import swarmvec
    from swarmvec import columns

    t, _ = swarmvec.run(["sim.max_steps=50"], trials=1)
    occ = [f"{columns.OCC_PREFIX}{s}" for s in TS.STATE_NAMES]
    assert list(t.columns) == [
        *columns.ID_COLUMNS,
        "prey_mass",
        "recruit",
        "n_robots",
        *columns.TRIAL_METRICS,
        *occ,
    ]
    assert analysis.grid_columns(t) == ["prey_mass", "recruit", "n_robots"]


def test_grid_values_that_six_digits_write_alike_are_told_apart():
    """Grid values were written with :g, six significant digits: a sweep over
    sensors.ir.range_m=0.1234561,0.1234562 showed two rows "0.123456" in the summary and --by,
    and the search bounds [0.1234561, 0.1234562] read "[0.123456, 0.123456]"."""
    from swarmvec import search
    from swarmvec.config import compose_one
    from swarmvec.errors import ConfigError

    grid = [{"prey_mass": 3.0, "recruit": True, "sensors.ir.range_m": r} for r in (0.1234561, 0.1234562)]
    s = analysis.summary(make_trials(grid, [[100.0, 200.0]] * 2))
    text = analysis.format_summary(s)
    assert "sensors.ir.range_m=0.1234561" in text and "sensors.ir.range_m=0.1234562" in text, text
    assert analysis.point_label({"prey_mass": 1234567.5}, ["prey_mass"]) == "1234567.5 kg"
    assert analysis._kv("prey_mass", 3.0) == "prey_mass=3"  # whole floats as typed, not 3.0
    with pytest.raises(ConfigError, match=r"\[0\.1234562, 0\.1234561\]: bounds reversed"):
        search.parse({"sensors.ir.range_m": [0.1234562, 0.1234561]}, [compose_one([])])
