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
    assert win.attrs["window_spans"] < 10 and win.attrs["window_shifts"] >= 6
    a = contact_force_statistics(full, case.statistics)
    b = contact_force_statistics(win, case.statistics)
    for field in FIELDS:
        # the acceptance: within 1 % of the full model (measured: at most 0.37 %, min)
        assert getattr(b, field) == pytest.approx(getattr(a, field), rel=0.01), field


def test_window_through_an_overlap_within_one_percent_of_the_full_model() -> None:
    # EN 50318's line with a three-span overlap (600-780 m) at 250 km/h, the speed where the
    # window differs most (benchmarks/window.py: 0.25 % on min, 0 at 300 km/h), the run from
    # 420 m (two spans before the statistics; 240 m in the catalog case) to keep the test short
    case = pantocat.replace(pantocat.load_case("en50318-overlap"),
                            {"run.speed_kmh": 250.0, "run.start_position": 420.0})
    full = pantocat.simulate(pantocat.replace(case, {"run.domain": "full"}))
    win = pantocat.simulate(pantocat.replace(case, {"run.domain": "window"}))
    # the window really moved through the overlap (no fall-back to the full model): 8 spans,
    # at most 14 of the 20 where it holds the overlap whole (window.overlap_reach)
    assert win.attrs["domain"] == "window" and "domain_reason" not in win.attrs
    assert win.attrs["window_spans_most"] < 16 and win.attrs["window_shifts"] >= 6
    inside = case.statistics.model_copy(update={"section": (600.0, 780.0)})
    for section in (case.statistics, inside):  # a span each side of the overlap; the overlap
        a = contact_force_statistics(full, section)
        b = contact_force_statistics(win, section)
        for field in FIELDS:
            # the acceptance: within 1 % of the full model
            assert getattr(b, field) == pytest.approx(getattr(a, field), rel=0.01), field
