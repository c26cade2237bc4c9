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
