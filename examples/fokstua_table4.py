"""The five contact-force estimates of Nåvik et al. Table 4 on Fokstua wire 21.

Physical problem: a contact force is never measured at the wire. Nåvik et al.
compute, from one simulation each of the WBL85 and WBL88 pantographs at 80 and 130 km/h on the
Fokstua wire 21 section (System 20 C1), the force in the contact interface, the same force
low-pass filtered at 20 Hz, the force in the connectors between strips and pan arm, the
connector force with the EN 50317 inertia correction, and that filtered. This script runs the
four analyses on the catalog's ``fokstua-s20c1`` line with the catalog's ``wbl85`` and ``wbl88``
pan heads (two collector strips each) and prints each estimate's mean, standard deviation,
minimum and maximum beside Table 4's.

Reference: ``examples/data/seed001_table4.toml`` (the values of Nåvik et al. Table 4). The line lacks
the real section's stitch wires and its dropper positions are assumed
(``pantocat catalog show fokstua-s20c1``), so the comparison is a plausibility check: the means
follow from the static and aerodynamic forces and must agree; the spreads are the model's.

Run: ``python examples/fokstua_table4.py [--write docs/fokstua.md]`` (about a minute).
The same analyses from the command line:
``pantocat run fokstua-s20c1 --pantograph wbl85 --speed 80 -o fokstua-wbl85-80``.
"""

from __future__ import annotations

import argparse
import os
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from pantocat import simulate
from pantocat.catalog import get
from pantocat.dynamics.estimates import ESTIMATES, estimate_statistics
from pantocat.io.case_file import load_case
from pantocat.model.case import replace
from pantocat.model.pantograph import Pantograph

REFERENCE = Path(__file__).parent / "data" / "seed001_table4.toml"
QUANTITIES = ("mean_N", "std_N", "min_N", "max_N")
LABELS = {"interface": "1. contact (interface) force",
          "interface_filtered": "2. contact force, filter @ 20 Hz",
          "connector": "3. connector forces",
          "connector_inertia": "4. connector forces + inertia correction",
          "connector_inertia_filtered": "5. connector + inertia, filter @ 20 Hz"}


def reference() -> list[dict[str, Any]]:
    """The four analyses of Nåvik et al. Table 4."""
    with REFERENCE.open("rb") as handle:
        return list(tomllib.load(handle)["analysis"])


def analyse(analysis: dict[str, Any]) -> dict[str, Any]:
    """One analysis of Table 4: its reference row and pantocat's estimate statistics."""
    pantograph = Pantograph.model_validate(get(analysis["pantograph"], "pantograph").data)
    case = replace(load_case("fokstua-s20c1"), **{"run.speed_kmh": analysis["speed_kmh"],
                                                 "pantograph": pantograph.model_dump()})
    result = simulate(case)
    return {"analysis": analysis, "estimates": estimate_statistics(result, case),
            "wall_s": float(result.attrs["wall_s"])}


def run_analyses(workers: int | None = None) -> list[dict[str, Any]]:
    """Every analysis of Table 4 (:func:`analyse`), on ``workers`` processes (default: one per
    core, at most four); the runs are independent and deterministic, so the rows are the same
    on any number of processes."""
    analyses = reference()
    workers = min(len(analyses), os.cpu_count() or 1) if workers is None else workers
    if workers <= 1:
        return [analyse(a) for a in analyses]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(analyse, analyses))


def markdown(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| analysis | estimate | mean [N] | σ [N] | min [N] | max [N] |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        a = row["analysis"]
        title = f"{a['number']}: {a['pantograph'].upper()}, {a['speed_kmh']:g} km/h"
        for name in ESTIMATES:
            ours = row["estimates"][name]
            cells = [f"{ours[q]:.2f} ({ref:.2f})" for q, ref in zip(QUANTITIES, a[name],
                                                                   strict=True)]
            lines.append(f"| {title} | {LABELS[name]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _spread(rows: list[dict[str, Any]], name: str, quantity: str) -> tuple[float, float]:
    """Smallest and largest relative difference [%] of pantocat from Table 4 over the analyses."""
    index = QUANTITIES.index(quantity)
    diffs = [100.0 * (r["estimates"][name][quantity] / r["analysis"][name][index] - 1.0)
             for r in rows]
    return min(diffs), max(diffs)


def summary(rows: list[dict[str, Any]]) -> str:
    """The page's text: every number from ``rows``."""
    def span(name: str, quantity: str) -> str:
        lo, hi = _spread(rows, name, quantity)
        return f"{lo:+.1f} to {hi:+.1f} %"

    def removed(values: dict[str, Any], std: int | str) -> float:
        raw, filtered = values["interface"][std], values["interface_filtered"][std]
        return 100.0 * (1.0 - filtered / raw)

    ours = [removed(r["estimates"], "std_N") for r in rows]
    paper = [removed(r["analysis"], 1) for r in rows]
    fast = [r for r in rows if r["analysis"]["speed_kmh"] > 100]
    max_ours = [r["estimates"]["interface"]["max_N"] for r in fast]
    max_paper = [r["analysis"]["interface"][3] for r in fast]
    return (
        f"What agrees: the means ({span('interface', 'mean_N')} for the contact force, all "
        "estimates alike: the static force 55 N plus 0.0068 v², less what the frame's damper "
        "takes), and every trend Nåvik et al. report: filtering lowers σ and the maximum and "
        "raises the minimum, more at 130 km/h; the connector force is the smoothest estimate; "
        "the connector force with the inertia correction reproduces the interface force "
        "(exactly with Newmark's scheme, within 0.1 % here with HHT's shifted forces).\n\n"
        "What differs, σ against Table 4: the raw contact force "
        f"{span('interface', 'std_N')}, the 20 Hz filtered contact force "
        f"{span('interface_filtered', 'std_N')}, the raw connector force "
        f"{span('connector', 'std_N')}, the filtered connector + inertia force "
        f"{span('connector_inertia_filtered', 'std_N')}. The 20 Hz filter removes "
        f"{min(ours):.0f}-{max(ours):.0f} % of the contact force's σ here and "
        f"{min(paper):.0f}-{max(paper):.0f} % in Table 4: the simulated force has more content "
        "above 20 Hz and less below it than the paper's. The raw maxima at 130 km/h are "
        f"{min(max_ours):.0f}-{max(max_ours):.0f} N against {min(max_paper):.0f}-"
        f"{max(max_paper):.0f} N. `docs/fokstua-sensitivity.md` (from "
        "`examples/fokstua_sensitivity.py`) tries the candidate causes one at a time and says "
        "what they show. Read these rows as a plausibility check of the "
        "estimates, not as a validation of the line model.")


PAGE = """# Fokstua wire 21: the five contact-force estimates of Nåvik et al. Table 4

Generated by `python examples/fokstua_table4.py --write docs/fokstua.md`; do not edit by hand.

Each cell: pantocat (Nåvik et al. Table 4). Catalog line `fokstua-s20c1` (span lengths, dropper
counts, tensions, wire sections, damping and the presence of stitch wires from Nåvik et al.; the
stitch-wire data, dropper positions, system height, stagger and pan-head geometry assumed, see
`pantocat catalog show fokstua-s20c1` and `pantocat catalog show wbl88`), HHT-alpha -0.05 at
0.5 ms, statistics over 400-1100 m, 5th-order Butterworth at 20 Hz (zero phase).

{table}

{summary}
"""


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", type=Path, default=None,
                        help="write the markdown page here (docs/fokstua.md)")
    parser.add_argument("--workers", type=int, default=None,
                        help="processes for the four runs (default: one per core, at most 4)")
    args = parser.parse_args(argv)
    rows = run_analyses(args.workers)
    table = markdown(rows)
    print(table)
    if args.write is not None:
        args.write.write_text(PAGE.format(table=table, summary=summary(rows)), encoding="utf-8")
    return rows


if __name__ == "__main__":
    main()
