"""Two pantographs on one train: the trailing one meets the waves the leading one leaves."""

from __future__ import annotations

import pytest

from pantocat import load_case, simulate
from pantocat.model.case import Case, replace
from pantocat.signals.statistics import contact_force_statistics

pytestmark = pytest.mark.slow


def _sigma(case: Case, pantograph: int = 0) -> float:
    return contact_force_statistics(simulate(case), case.statistics, pantograph).std_N


@pytest.fixture(scope="module")
def runs() -> dict[str, float]:
    case = load_case("en50318-two-pantographs")  # 200 m apart at 320 km/h
    result = simulate(case)
    sigma = {f"pair_{p}": contact_force_statistics(result, case.statistics, p).std_N
             for p in (0, 1)}
    # each pantograph alone, over the same positions as in the pair
    sigma["leading_alone"] = _sigma(replace(case, **{"train.pantograph_distances": [0.0]}))
    sigma["trailing_alone"] = _sigma(replace(case, **{
        "train.pantograph_distances": [0.0], "run.start_position": 240.0,
        "run.end_position": 800.0}))
    closer = replace(case, **{"train.pantograph_distances": [0.0, 100.0],
                              "run.start_position": 340.0, "run.end_position": 900.0})
    sigma["trailing_100m"] = _sigma(closer, 1)
    return sigma


def test_trailing_pantograph_meets_the_leading_ones_waves(runs: dict[str, float]) -> None:
    # measured: 68.2 N behind the leading pantograph against 37.4 N alone
    assert runs["pair_1"] > 1.4 * runs["trailing_alone"], runs
    assert runs["pair_1"] > 1.4 * runs["pair_0"], runs


def test_leading_pantograph_barely_feels_the_trailing_one(runs: dict[str, float]) -> None:
    # the trailing pantograph's waves that run ahead reach the leading one weakened by 200 m of
    # line: measured within 2.5 % of the leading pantograph alone
    assert runs["pair_0"] == pytest.approx(runs["leading_alone"], rel=0.05), runs


def test_spacing_changes_what_the_trailing_pantograph_meets(runs: dict[str, float]) -> None:
    # measured: 61.6 N at 100 m, 68.2 N at 200 m
    assert abs(runs["trailing_100m"] - runs["pair_1"]) > 0.05 * runs["pair_1"], runs
