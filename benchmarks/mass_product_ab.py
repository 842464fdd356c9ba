"""A/B timing of the mass product inside the time loop: zero-free rows against the full band.

Runs the EN 50318 case's time loop for 1000 steps with each variant of ``M x`` in turn, 15 times
interleaved (the machine's speed drifts), and prints the best and median time per step of each.
The full-band variant is the same operator with its zero-free run emptied, which makes
``mass_product`` call :func:`band_matvec` on the whole band (the product used before).

Run: ``python benchmarks/mass_product_ab.py``
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from pantocat.dynamics import _kernels as kernels
from pantocat.dynamics.simulate import _initial_state, _recorder, _workspace, prepare
from pantocat.io.case_file import load_case

STEPS = 1000


def time_per_step(prepared: object, operator: kernels.LinearOperator) -> float:
    state, work, rec = _initial_state(prepared), _workspace(prepared), _recorder(prepared)
    kernels.run_steps(operator, prepared.line, prepared.droppers, prepared.pantograph, state,
                      work, rec, 0, 0)
    start = time.perf_counter()
    kernels.run_steps(operator, prepared.line, prepared.droppers, prepared.pantograph, state,
                      work, rec, 0, STEPS)
    return (time.perf_counter() - start) / STEPS * 1e6


def main() -> str:
    prepared = prepare(load_case("en50318-2002"))
    sparse = prepared.operator
    band = sparse._replace(sparse_rows=np.zeros(2, dtype=np.int64))
    times: dict[str, list[float]] = {"zero-free rows": [], "full band": []}
    for _ in range(15):
        times["zero-free rows"].append(time_per_step(prepared, sparse))
        times["full band"].append(time_per_step(prepared, band))
    lines = [f"| {name} | {min(values):.0f} | {statistics.median(values):.0f} |"
             for name, values in times.items()]
    table = "\n".join([
        f"Time per step [µs] of the EN 50318 loop, {len(times['full band'])} interleaved runs of "
        f"{STEPS} steps each:", "", "| mass product M x | best | median |", "| --- | --- | --- |",
        *lines])
    print(table)
    return table


if __name__ == "__main__":
    main()
