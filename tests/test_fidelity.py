"""experiments/fidelity.py: the exact binomial chances its per-seed check reports, and its
committed output."""

from __future__ import annotations

from pathlib import Path

import pytest
from scipy import stats

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def fid(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "experiments"))
    import fidelity

    return fidelity


def test_binom_beyond_is_the_binomials_two_sided_tail(fid):
    # 44 of 50 at a true 0.964: 0.084 below; nothing can lie 0.084 above (1.048 > 1)
    assert fid.binom_beyond(50, 0.964, 0.084) == pytest.approx(stats.binom.cdf(44, 50, 0.964), rel=1e-12)
    # symmetric at 0.5: both tails, each P(X <= 15) of 50
    assert fid.binom_beyond(50, 0.5, 0.2) == pytest.approx(2 * stats.binom.cdf(15, 50, 0.5), rel=1e-12)
    assert fid.binom_beyond(50, 0.5, 0.0) == pytest.approx(1.0)
    # near 100 % the tail beyond 3 standard errors is several times the normal's 0.0027
    se = (0.964 * 0.036 / 50) ** 0.5
    assert fid.binom_beyond(50, 0.964, 3 * se) > 3 * 0.0027


def test_the_committed_report_gives_the_exact_chance_beside_the_largest_seed_z():
    text = (ROOT / "experiments" / "fidelity_report.txt").read_text()
    assert text.startswith("# python experiments/fidelity.py --seeds 101-110 --trials 50")
    line = next(ln for ln in text.splitlines() if "exact binomial" in ln)
    assert "among the 40 seed-points" in line and "if every seed shares its point's rate" in line
    # Fig. 4.2's second reading stands beside the verdict, not in it
    assert "heavy prey more erratic (more stops per minute" in text
    assert "(beside it: heavy prey stopped a larger share of the transport" in text
    assert (
        text.splitlines()[-1].startswith("FAILS:") and "heavy prey not more erratic" in text.splitlines()[-1]
    )


def test_first_touch_is_the_nest_distance_at_the_first_sample_whose_rim_touches_a_wall(fid):
    """The thesis arena: 14 x 10 m, a prey of radius 1 m, the nest at (1.2, 1.2)."""
    import pandas as pd

    rows = [
        # never touches: 1.02 m from every wall at its nearest
        (1, 0, 0, [(11.5, 7.5), (6.0, 5.0), (2.02, 2.5)]),
        # touches the top wall first (rim 0.5 cm off), then the left one
        (1, 0, 1, [(11.5, 7.5), (9.0, 8.995), (0.99, 3.0)]),
        # touches the bottom wall near the nest: (2.2, 1.0) is 1.0198 m from it
        (2, 1, 0, [(11.5, 7.5), (4.0, 2.5), (2.2, 1.0), (1.5, 1.0)]),
    ]
    tj = pd.DataFrame(
        [dict(seed_master=s, point=p, trial=t, prey_x=x, prey_y=y) for s, p, t, xy in rows for x, y in xy]
    )
    ft = fid.first_touch(tj).set_index(["seed_master", "point", "trial"]).nest_dist_m
    assert len(ft) == 3 and ft.isna().tolist() == [True, False, False]
    assert ft[(1, 0, 1)] == pytest.approx(((9.0 - 1.2) ** 2 + (8.995 - 1.2) ** 2) ** 0.5)
    assert ft[(2, 1, 0)] == pytest.approx((1.0**2 + 0.2**2) ** 0.5)


@pytest.mark.parametrize("h", [0.8, 2.0, 3.2])
def test_bow_needed_is_the_parabola_whose_length_is_the_path(fid, h):
    """A parabola y = 4 h x (L - x) / L^2 over a chord L: its arc length, by quadrature, is the
    path whose bow bow_needed_m gives back, at the thesis's 3 m bows too (where L + 8 h^2 / 3L,
    which the report used, put the bow of a 13.07 m path at 2.75 m instead of 2.94 m)."""
    import numpy as np

    chord = 11.27
    x = np.linspace(0.0, chord, 200_001)
    y = 4.0 * h * x * (chord - x) / chord**2
    arc = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
    assert fid.bow_needed_m(arc, chord) == pytest.approx(h, rel=1e-6)
    assert fid.parabola_length(h, chord) == pytest.approx(arc, rel=1e-9)
    assert fid.bow_needed_m(chord, chord) == 0.0
    assert fid.bow_needed_m(chord - 0.1, chord) == 0.0  # shorter than the chord: no bow


def test_bow_and_side_reads_the_side_of_the_farthest_sample(fid):
    """The thesis arena: from (11.5, 7.5) to the nest at (1.2, 1.2); above the line is to the
    right of that travel (towards the top-left)."""
    import pandas as pd

    rows = [
        # strays 1 m up-left of the line at its middle, then a little below it
        (1, 0, 0, [(11.5, 7.5), (6.35 - 0.52, 4.35 + 0.85), (4.0, 2.7)]),
        # strays below the line (towards the bottom-right)
        (1, 0, 1, [(11.5, 7.5), (6.35 + 0.52, 4.35 - 0.85), (6.0, 4.3)]),
    ]
    tj = pd.DataFrame(
        [dict(seed_master=s, point=p, trial=t, prey_x=x, prey_y=y) for s, p, t, xy in rows for x, y in xy]
    )
    side = fid.bow_and_side(tj).set_index(["seed_master", "point", "trial"]).above
    assert side[(1, 0, 0)] and not side[(1, 0, 1)]
