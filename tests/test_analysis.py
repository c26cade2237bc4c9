"""The thesis-table summary (Tables 4.3, 4.4) on hand-made trials with known answers, its
text form, and loading results directories (foreign or corrupt files give clear errors)."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from swarmvec import analysis, io, tables


def make_trials(points: list[dict], times: list[list[float]], limit_per_kg=100.0) -> pd.DataFrame:
    """Trials of grid points `points` (grid values); `times[g]` are transport times (NaN:
    never transported). Path length = 11.27 m + time / 100, so every column is known."""
    rows = []
    for g, (grid, ts) in enumerate(zip(points, times)):
        for k, t in enumerate(ts):
            limit = limit_per_kg * grid["prey_mass"]
            path = 11.27 + (0.0 if math.isnan(t) else t / 100)
            rows.append({"point": g, "trial": k, "seed": 1000 + k, **grid,
                         "success": bool(t <= limit), "transported": not math.isnan(t),
                         "transport_time_s": t, "time_limit_s": limit, "path_length_m": path,
                         "path_efficiency": path / 11.27, "steps": 100, "sim_time_s": 1.0,
                         "first_discovery_s": 5.0, "recruitments": 0, "mean_pushers": 1.0,
                         "final_nest_dist_m": 0.5, "status": "ok",
                         **{c: 0.1 for c in tables.OCC_COLUMNS}})
    return pd.DataFrame(rows)


THESIS_GRID = [{"prey_mass": 3.0, "recruit": True, "n_robots": 5},
               {"prey_mass": 3.0, "recruit": False, "n_robots": 5},
               {"prey_mass": 4.5, "recruit": True, "n_robots": 5},
               {"prey_mass": 4.5, "recruit": False, "n_robots": 5}]
TIMES = [[100.0, 200.0, 400.0, math.nan],    # 400 s is over the 300 s limit at 3 kg
         [150.0, 150.0, 150.0, 150.0],
         [300.0, math.nan, 440.0, 460.0],     # 460 s is over 450 s
         [math.nan, math.nan, math.nan, math.nan]]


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
    grid = [{"prey_mass": 2.0, "recruit": True, "n_robots": 5},
            {"prey_mass": 3.0, "recruit": True, "n_robots": 8},
            {"prey_mass": 3.0, "recruit": True, "n_robots": 5, "controller.strategy": "random_walk"}]
    s = analysis.summary(make_trials(grid, [[10.0]] * 3))
    assert s["thesis_success"].isna().all() and s["thesis_transport_time_mean_s"].isna().all()


def test_grid_columns_are_what_is_neither_id_nor_metric():
    t = make_trials([{**THESIS_GRID[0], "robot.motor.gear_ratio": 25.0}], [[1.0]])
    assert analysis.grid_columns(t) == ["prey_mass", "recruit", "n_robots", "robot.motor.gear_ratio"]


def test_format_summary_is_the_thesis_layout_with_reference_lines(trials):
    text = analysis.format_summary(analysis.summary(trials))
    lines = text.splitlines()
    assert "Success" in lines[0] and "Path length (m)" in lines[0] and "Transport time (s)" in lines[0]
    assert "mean ± sd" in lines[1] and "min" in lines[1] and "max" in lines[1]
    assert any(ln.startswith("m = 3 kg") and "with recruitment" in ln and "2/4 (50%)" in ln
               and "150.0 ± 70.7" in ln for ln in lines)
    thesis = [ln for ln in lines if "thesis" in ln and "48/50" in ln]
    assert len(thesis) == 2 and "186.7 ± 25.6" in thesis[0] and "133.3" in thesis[0]
    assert any("44/50" in ln and "331.8 ± 84.4" in ln for ln in lines)
    assert "both strategies together" in text


def test_format_summary_shows_swept_keys_beyond_mass_and_strategy():
    grid = [{"prey_mass": 3.0, "recruit": True, "n_robots": n} for n in (4, 6)]
    text = analysis.format_summary(analysis.summary(make_trials(grid, [[10.0], [20.0]])))
    assert "n_robots=4" in text and "n_robots=6" in text and "thesis" not in text.split("\n\n")[0]


# ------------------------------------------------------------------ loading

def write_dir(out, trials, traj=None):
    traj = traj if traj is not None else pd.DataFrame(
        {"point": [0], "trial": [0], "t_s": [0.0], "prey_x": [1.0], "prey_y": [2.0],
         "prey_speed": [0.0]})
    io.write_results(out, {"trials": trials, "trajectories": traj}, {"points": []}, "a: 1\n")


def test_load_returns_both_tables(tmp_path, trials):
    write_dir(tmp_path, trials)
    t, tr = analysis.load(tmp_path)
    pd.testing.assert_frame_equal(t, trials, check_dtype=False)
    assert len(tr) == 1


@pytest.mark.parametrize("damage,fragment", [
    (lambda p: (p / "trials.parquet").unlink(), "no trials.parquet here"),
    (lambda p: pd.DataFrame({"a": [1]}).to_parquet(p / "trials.parquet"), "not one written by swarmvec"),
    (lambda p: (p / "trajectories.parquet").write_bytes(b"garbage"), "not a readable Parquet file"),
    (lambda p: io.write_table(pd.DataFrame({"point": [0]}), p / "trials.parquet", "trials"),
     "missing columns"),
])
def test_load_explains_what_is_wrong(tmp_path, trials, damage, fragment):
    write_dir(tmp_path, trials)
    damage(tmp_path)
    with pytest.raises(io.ResultsError, match=fragment):
        analysis.load(tmp_path)


def test_load_of_a_missing_directory(tmp_path):
    with pytest.raises(io.ResultsError, match="no such results directory"):
        analysis.load(tmp_path / "nope")


def test_analysis_command_prints_the_table(tmp_path, trials, capsys):
    write_dir(tmp_path, trials)
    assert analysis.main([str(tmp_path)]) == 0
    assert "with recruitment" in capsys.readouterr().out
    assert analysis.main([str(tmp_path / "nope")]) == 2


def test_recruit_effect_pairs_trials_by_index():
    rows = []
    for rec, times in ((True, [110.0, 120.0, float("nan")]), (False, [100.0, 100.0, 90.0])):
        for k, t in enumerate(times):
            rows.append(dict(point=int(not rec), trial=k, prey_mass=3.0, recruit=rec, n_robots=5,
                             transport_time_s=t, success=t == t))
    e = analysis.recruit_effect(pd.DataFrame(rows))
    assert len(e) == 1
    r = e.iloc[0]
    assert r["n_pairs"] == 2 and r["time_diff_mean_s"] == pytest.approx(15.0)   # (10 + 20) / 2
    assert r["time_diff_ci95_lo_s"] < 15.0 < r["time_diff_ci95_hi_s"]
    assert (r["success_on"], r["success_off"], r["n_trials"]) == (2, 3, 3)
    text = analysis.format_recruit_effect(e)
    assert "+15.0 s" in text and "over 2 pairs" in text and "success 2/3 with, 3/3 without" in text
    assert analysis.recruit_effect(pd.DataFrame(rows[:3])).empty           # one arm only
