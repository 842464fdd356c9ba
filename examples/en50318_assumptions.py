"""Sensitivity of the EN 50318:2002 reconstruction to its assumed masses at the contact wire.

Physical problem: the reference model's definition (reconstructed from secondary sources, see
``pantocat catalog show en50318-2002``) gives no dropper, clamp or steady-arm masses. This script
runs the reference model at 250 and 300 km/h with four choices of those masses and prints every
EN 50318 quantity with its pass/fail mark, so that the effect of each assumption can be read off.
Reference: EN 50318:2002 acceptance ranges (``standards/data/en50318_2002_ranges.toml``).

Run: ``python examples/en50318_assumptions.py`` (about 1.5 minutes on one core).
"""

from __future__ import annotations

from pantocat import simulate
from pantocat.io.case_file import load_case
from pantocat.model.case import replace
from pantocat.signals.statistics import contact_force_statistics
from pantocat.standards.en50318 import check

MASSLESS = {"catenary.droppers.mass_per_length": 0.0,
            "catenary.droppers.clamp_mass_contact_wire": 0.0,
            "catenary.droppers.clamp_mass_messenger_wire": 0.0}
VARIANTS = {
    "massless clamps and steady arm": {**MASSLESS, "catenary.steady_arm.mass": 0.0},
    "benchmark clamps, massless steady arm": {"catenary.steady_arm.mass": 0.0},
    "benchmark clamps, 0.5 kg steady arm (catalog)": {},
    "benchmark clamps, 1 kg steady arm": {"catenary.steady_arm.mass": 1.0},
}


def main() -> list[tuple[str, int, dict[str, float], list[str]]]:
    base = load_case("en50318-2002")
    rows = []
    for name, changes in VARIANTS.items():
        for speed in (250, 300):
            case = replace(base, **{**changes, "run.speed_kmh": float(speed)})
            stats = contact_force_statistics(simulate(case), case.statistics)
            checks = check(stats, speed)
            values = {c.key: c.value for c in checks}
            fails = [c.key for c in checks if not c.passed]
            rows.append((name, speed, values, fails))
            print(f"{name:<46} {speed} km/h  " + "  ".join(
                f"{k.removesuffix('_N').removesuffix('_mm').removesuffix('_pct')}={v:.1f}"
                for k, v in values.items()) + f"  outside: {', '.join(fails) or 'none'}",
                flush=True)
    return rows


if __name__ == "__main__":
    main()
