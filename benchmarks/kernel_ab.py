"""A/B timings of the time loop's kernels: each optimisation against the variant it replaced.

Runs the EN 50318 case's time loop (300 km/h, dt 0.5 ms) for 1000 steps with each variant of the
operator in turn, 15 times interleaved (the machine's speed drifts), and prints the best and
median time per step of each. The variants are the same operator with one field changed:

- solve: the partitioned factor (four independent chains, see ``pantocat.fem.partitioned``)
  against the single-chain sweep of the whole factor (the operator with its parts emptied);
- mass product: the zero-free rows against the full band (the operator with its zero-free run
  emptied, which makes ``mass_product`` use the whole band).

Run: ``python benchmarks/kernel_ab.py``
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from pantocat.dynamics import _kernels as kernels
from pantocat.dynamics.simulate import _initial_state, _recorder, _workspace, prepare
from pantocat.io.case_file import load_case

STEPS = 1000
ROUNDS = 15


def time_per_step(prepared: object, operator: kernels.LinearOperator) -> float:
    state, work, rec = _initial_state(prepared), _workspace(prepared), _recorder(prepared)
    kernels.run_steps(operator, prepared.line, prepared.points, prepared.droppers,
                      prepared.pantograph, state, work, rec, 0, 0)
    start = time.perf_counter()
    kernels.run_steps(operator, prepared.line, prepared.points, prepared.droppers,
                      prepared.pantograph, state, work, rec, 0, STEPS)
    return (time.perf_counter() - start) / STEPS * 1e6


def compare(prepared: object, variants: dict[str, kernels.LinearOperator], title: str) -> str:
    times: dict[str, list[float]] = {name: [] for name in variants}
    for op in variants.values():  # warm-up (compilation or cache load)
        time_per_step(prepared, op)
    for _ in range(ROUNDS):
        for name, op in variants.items():
            times[name].append(time_per_step(prepared, op))
    lines = [f"| {name} | {min(values):.0f} | {statistics.median(values):.0f} |"
             for name, values in times.items()]
    return "\n".join([f"| {title} | best | median |", "| --- | --- | --- |", *lines])


def main() -> str:
    prepared = prepare(load_case("en50318-2002"))
    op = prepared.operator
    empty = np.zeros(0, dtype=np.int64)
    single_chain = op._replace(part_start=empty, part_length=empty)
    full_band = op._replace(sparse_rows=np.zeros(2, dtype=np.int64))
    solve = compare(prepared, {"partitioned, four chains": op,
                               "single chain": single_chain}, "banded solve S⁻¹ b")
    mass = compare(prepared, {"zero-free rows": op, "full band": full_band}, "mass product M x")
    text = (f"Time per step [µs] of the EN 50318 loop, {ROUNDS} interleaved runs of {STEPS} "
            f"steps each per variant:\n\n{solve}\n\n{mass}")
    print(text)
    return text


if __name__ == "__main__":
    main()
