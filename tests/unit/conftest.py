"""Fixtures shared by the unit tests."""

from __future__ import annotations

import pytest

from pantocat.io.case_file import case_from_dict
from pantocat.model.case import Case


@pytest.fixture(scope="session")
def three_span_case() -> Case:
    """Three EN 50318 spans (0.25 m elements): a real kd = 5 catenary with droppers."""
    return case_from_dict({
        "schema_version": 1,
        "base": "en50318-2002",
        "catenary": {"spans": [{"length": 60.0, "repeat": 3, "dropper_positions":
                                [5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0]}]},
        "run": {"start_position": 0.0, "end_position": 180.0},
        "statistics": {"section": [60.0, 120.0]},
    })
