"""experiments/straightness.py: the single-bow bound it argues from, its measurement, and its
committed output."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "experiments" / "studies" / "straightness"


@pytest.fixture
def st(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import straightness

    return straightness


def _length(x, y):
    return float(np.hypot(np.diff(x), np.diff(y)).sum())


@pytest.mark.parametrize("h", [0.25, 1.0, 2.5])
def test_the_parabolic_bow_is_the_arc_length_of_a_parabola(st, h):
    L = st.STRAIGHT_M
    x = np.linspace(0.0, L, 200001)
    y = 4 * h * x * (L - x) / L**2
    assert np.max(y) == pytest.approx(h, rel=1e-6)
    assert st.parabolic_bow(h) == pytest.approx(_length(x, y) / L, rel=1e-9)
    # the first-order excess the docstring quotes: 8 h^2 / (3 L)
    assert (st.parabolic_bow(h) - 1.0) * L == pytest.approx(8 * h * h / (3 * L), rel=0.15)
    assert st.parabolic_bow(0.0) == 1.0


def test_the_measurement_of_one_setting(st):
    rows = st.measure("calibrated", [], trials=2, seed=2001)
    assert [r["prey_mass"] for r in rows] == [3.0, 4.5]
    for r in rows:
        assert r["trials"] == 4 and 0.0 <= r["success"] <= 1.0
        if r["success"]:
            # the path summed every step passes through every 0.1 s sample, so it is at
            # least as long as the polyline through them (the triangle inequality)
            assert r["wiggle_mm"] >= -1e-6
            assert r["efficiency"] >= 1.0 and r["line_dev_median_m"] >= 0.0
            assert 0.0 <= r["wall_share"] <= 1.0


def test_the_committed_table_is_its_data(st):
    df = pd.read_csv(STUDY / "straightness.csv")
    assert [s for s, _ in st.SETTINGS] == list(dict.fromkeys(df.setting))
    seed, trials = 2001, int(df.trials.iloc[0]) // 2
    committed = Path("experiments/studies/straightness")  # the --out that writes the study
    assert st.table(df, trials, seed, committed) + "\n" == (STUDY / "straightness.txt").read_text()
    # the finding the README states: no setting gives straight paths and the band's efficiency
    straight = (df.wall_share < 0.10) & (df.line_dev_median_m < 1.0)
    assert not (straight & (df.efficiency >= 1.10)).any()
    assert (df.efficiency >= 1.0).all() and math.isfinite(df.wiggle_mm.max()) and df.wiggle_mm.max() < 20
