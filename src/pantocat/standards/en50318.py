"""EN 50318:2002 reference-model validation (clause on the reference model, Annex A ranges).

The acceptance ranges are confirmed from two independent public reproductions (see
``standards/data/en50318_2002_ranges.toml``); the model definition itself is a reconstruction
(catalog entry ``en50318-2002``), whose assumed items ``pantocat catalog show en50318-2002`` lists.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources

from pantocat.model.case import Case, replace
from pantocat.signals.statistics import ContactForceStatistics

REFERENCE_CASE = "en50318-2002"
SPEEDS_KMH = (250, 300)
RESOLUTION = 0.05
"""Half of the last digit (0.1) to which results are compared with the table's bounds."""


def acceptance_ranges() -> dict[int, dict[str, tuple[float, float]]]:
    """Ranges by speed [km/h] and statistics key."""
    text = resources.files("pantocat.standards").joinpath("data/en50318_2002_ranges.toml")
    data = tomllib.loads(text.read_text(encoding="utf-8"))
    return {int(speed): {k: (float(v[0]), float(v[1])) for k, v in rows.items()}
            for speed, rows in data.items()}


@dataclass(frozen=True)
class CheckedQuantity:
    """One statistic against its acceptance range."""

    key: str
    value: float
    lower: float
    upper: float

    @property
    def passed(self) -> bool:
        """Inside the range at the resolution the table states it (whole N, mm and %: a value
        that rounds to the bound to one decimal, e.g. 120.04 N against 120 N, passes)."""
        return self.lower - RESOLUTION <= self.value <= self.upper + RESOLUTION


@dataclass(frozen=True)
class SpeedValidation:
    """Validation at one speed."""

    speed_kmh: int
    statistics: ContactForceStatistics
    checks: tuple[CheckedQuantity, ...]
    simulated_s: float
    wall_s: float

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def to_dict(self) -> dict[str, object]:
        stats = self.statistics
        out: dict[str, object] = {c.key: getattr(stats, c.key) for c in self.checks}
        out.update(simulated_s=self.simulated_s, wall_s=self.wall_s,
                   ranges={c.key: [c.lower, c.upper] for c in self.checks})
        out["pass"] = self.passed
        return out


def check(statistics: ContactForceStatistics, speed_kmh: int) -> tuple[CheckedQuantity, ...]:
    """Compare ``statistics`` with the ranges at ``speed_kmh`` (250 or 300)."""
    ranges = acceptance_ranges()[speed_kmh]
    return tuple(CheckedQuantity(key, float(getattr(statistics, key)), lo, hi)
                 for key, (lo, hi) in ranges.items())


def reference_case(speed_kmh: int, base: Case | None = None) -> Case:
    """The reference case at the given speed."""
    from pantocat.io.case_file import load_case

    case = base if base is not None else load_case(REFERENCE_CASE)
    return replace(case, **{"run.speed_kmh": float(speed_kmh)})


def validate(speeds: tuple[int, ...] = SPEEDS_KMH, base: Case | None = None,
             progress: Callable[[int, int], None] | None = None) -> list[SpeedValidation]:
    """Run the reference model at each speed and check every quantity against its range."""
    from pantocat.dynamics.simulate import simulate
    from pantocat.signals.statistics import contact_force_statistics

    results = []
    for speed in speeds:
        case = reference_case(speed, base)
        result = simulate(case, progress=progress)
        stats = contact_force_statistics(result, case.statistics)
        results.append(SpeedValidation(speed, stats, check(stats, speed),
                                       float(result.attrs["simulated_s"]),
                                       float(result.attrs["wall_s"])))
    return results
