"""The evaluated section lies after the run-in: a longer model or a later section does not change it.

The reference run (20 spans, start at 240 m, section 660-780 m) is compared with (a) a 24-span
model where the start, end and section are all shifted by two spans (more line before the start
and after the end: reflections from the anchored ends and the start transient have more room), and
(b) the next two spans of the same run (720-840 m), which sees the same periodic catenary. Mean and
sigma must agree within 1 %, extreme values within 2 % of the mean force; the uplift at the
supports within 1 % for the longer model and within 3 % for the later section (its supports are
other supports: span-to-span scatter of about 1 mm was measured at 250 km/h).
"""

from __future__ import annotations

import pytest

from pantocat.dynamics.simulate import simulate
from pantocat.model.case import replace
from pantocat.signals.statistics import contact_force_statistics

pytestmark = pytest.mark.slow

SPAN = 60.0


def _assert_same(a: object, b: object, uplift_rtol: float) -> None:
    mean = a.mean_N
    assert abs(a.mean_N - b.mean_N) < 0.01 * mean
    assert abs(a.std_N - b.std_N) < 0.01 * a.std_N
    for key in ("max_N", "min_N", "stat_max_N", "stat_min_N"):
        assert abs(getattr(a, key) - getattr(b, key)) < 0.02 * mean, key
    assert abs(a.max_uplift_support_mm - b.max_uplift_support_mm) < (
        uplift_rtol * a.max_uplift_support_mm)


@pytest.mark.parametrize("speed", [250, 300])
def test_longer_model_gives_the_same_statistics(en50318_runs: dict, speed: int) -> None:
    case, _, reference = en50318_runs[speed]
    shift = 2 * SPAN
    spans = case.catenary.spans[0].model_dump()
    spans["repeat"] += 4
    longer = replace(case, **{
        "catenary.spans": [spans],
        "run.start_position": case.run.start_position + shift,
        "run.end_position": case.run.end_position + shift,
        "statistics.section": [s + shift for s in case.statistics.section],
    })
    _assert_same(reference, contact_force_statistics(simulate(longer), longer.statistics), 0.01)


@pytest.mark.parametrize("speed", [250, 300])
def test_later_section_gives_the_same_statistics(en50318_runs: dict, speed: int) -> None:
    case, _, reference = en50318_runs[speed]
    # the later section of the same run: the full model's whole pass (run.domain = "full"), as
    # the trimmed default stops the pass and cuts the line just after the case's own section
    result = simulate(replace(case, **{"run.domain": "full"}))
    later = replace(case, **{"statistics.section": [s + SPAN for s in case.statistics.section]})
    _assert_same(reference, contact_force_statistics(result, later.statistics), 0.03)
