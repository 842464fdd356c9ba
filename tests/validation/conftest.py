"""Shared EN 50318 runs (each takes several seconds; computed once per test session)."""

from __future__ import annotations

import pytest

from pantocat.dynamics.simulate import simulate
from pantocat.io.case_file import load_case
from pantocat.model.case import replace
from pantocat.signals.statistics import contact_force_statistics


@pytest.fixture(scope="session")
def en50318_runs() -> dict[int, tuple[object, object, object]]:
    """(case, result dataset, statistics) of the reference model at 250 and 300 km/h."""
    base = load_case("en50318-2002")
    runs = {}
    for speed in (250, 300):
        case = replace(base, **{"run.speed_kmh": float(speed)})
        result = simulate(case)
        runs[speed] = (case, result, contact_force_statistics(result, case.statistics))
    return runs
