"""The moving window against the full model (the reference) on EN 50318 at 300 km/h.

The whole acceptance table (250/300 km/h, benchmark-55m, Fokstua, two pantographs, overlap) is
``benchmarks/window.py``'s output in docs/numerics.md, section "Moving window"; this test keeps
the one case that must not drift.
"""

from __future__ import annotations

import pytest

import pantocat
from pantocat.signals.statistics import contact_force_statistics

pytestmark = pytest.mark.slow

FIELDS = ("mean_N", "std_N", "max_N", "min_N", "max_uplift_support_mm")


def test_window_statistics_within_one_percent_of_the_full_model() -> None:
    case = pantocat.load_case("en50318-2002")
    full = pantocat.simulate(pantocat.replace(case, {"run.domain": "full"}))
    win = pantocat.simulate(pantocat.replace(case, {"run.domain": "window"}))
    # the window really moved: 7 of the 20 spans, shifted at every support on the way
    assert win.attrs["window_spans"] < 10 and win.attrs["window_shifts"] >= 8
    a = contact_force_statistics(full, case.statistics)
    b = contact_force_statistics(win, case.statistics)
    for field in FIELDS:
        # the acceptance: within 1 % of the full model (measured: at most 0.37 %, min)
        assert getattr(b, field) == pytest.approx(getattr(a, field), rel=0.01), field
