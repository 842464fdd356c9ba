"""Wall time and realtime factor of one EN 50318 run at 300 km/h on one core.

Realtime factor = simulated seconds / time-stepping wall seconds. Prints a Markdown table; with
``--write docs/performance.md`` the table goes into that file together with the machine's
description. JIT compilation is excluded by a warm-up run (reported separately), as are the
set-up (mesh, form finding, factorization, influence columns) and post-processing, which are
timed and printed on their own rows.

Run: ``python benchmarks/single_run.py [--repeat 3] [--write docs/performance.md]``
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")


def machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba
    import numpy
    import scipy

    return (f"{cpu}, {os.cpu_count()} logical cores (1 used), {platform.system()} "
            f"{platform.release()}, Python {platform.python_version()}, NumPy {numpy.__version__}, "
            f"SciPy {scipy.__version__}, Numba {numba.__version__}")


def kernel_profile(prepared: object, repeat: int = 2000) -> tuple[float, float]:
    """Time the two O(n) kernels of a step alone [µs]: mass product M x and the two sweeps."""
    import numpy as np

    from pantocat.dynamics import _kernels as kernels

    op = prepared.operator
    n = op.inv_diag.size
    rng = np.random.default_rng(0)
    x, out, b = rng.random(n), np.zeros(n), np.zeros(n)
    kernels.mass_product(op, x, out)
    kernels.cholesky_solve_inplace(op, out)
    t0 = time.perf_counter()
    for _ in range(repeat):
        kernels.mass_product(op, x, out)
    matvec = (time.perf_counter() - t0) / repeat
    t0 = time.perf_counter()
    for _ in range(repeat):
        b[:] = x  # fresh input each time: repeated solves of one vector would underflow
    copy = (time.perf_counter() - t0) / repeat
    t0 = time.perf_counter()
    for _ in range(repeat):
        b[:] = x
        kernels.cholesky_solve_inplace(op, b)
    solve = (time.perf_counter() - t0) / repeat - copy
    return matvec * 1e6, solve * 1e6


def main() -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--write", type=Path, default=None)
    args = parser.parse_args()

    t0 = time.perf_counter()
    from pantocat.dynamics.simulate import integrate, prepare
    from pantocat.io.case_file import load_case
    from pantocat.signals.statistics import contact_force_statistics
    import_s = time.perf_counter() - t0

    case = load_case("en50318-2002")
    t0 = time.perf_counter()
    prepared = prepare(case)
    first_prepare = time.perf_counter() - t0
    t0 = time.perf_counter()
    integrate(prepared)
    first_integrate = time.perf_counter() - t0

    prepare_times, walls = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        prepared = prepare(case)
        prepare_times.append(time.perf_counter() - t0)
        rec, wall = integrate(prepared)
        walls.append(wall)
    from pantocat.dynamics.simulate import to_dataset

    result = to_dataset(prepared, rec, walls[-1])
    t0 = time.perf_counter()
    contact_force_statistics(result, case.statistics)
    post_s = time.perf_counter() - t0

    matvec_us, solve_us = kernel_profile(prepared)
    simulated = prepared.n_steps * case.run.time_step
    wall = min(walls)
    n_steps = prepared.n_steps
    lines = [
        f"EN 50318 reference model, {case.run.speed_kmh:g} km/h, dt {case.run.time_step * 1e3:g} ms, "
        f"element {case.run.element_length:g} m, {prepared.system.n_dofs} DOFs, {n_steps} steps, "
        f"{simulated:.2f} s simulated ({case.run.end_position - case.run.start_position:g} m).",
        "",
        "| quantity | value |",
        "| --- | --- |",
        f"| time stepping, best of {args.repeat} [s] | {wall:.2f} |",
        f"| time stepping, all runs [s] | {', '.join(f'{w:.2f}' for w in walls)} |",
        f"| realtime factor (simulated / wall) | {simulated / wall:.2f} |",
        f"| time per step [µs] | {wall / n_steps * 1e6:.0f} |",
        f"| runs per minute (time stepping only) | {60 / wall:.1f} |",
        f"| banded mass product, timed alone [µs] | {matvec_us:.0f} |",
        f"| banded Cholesky solve (two sweeps), timed alone [µs] | {solve_us:.0f} |",
        f"| set-up: mesh, form finding, factorization, columns [s] | {min(prepare_times):.2f} |",
        f"| post-processing: filter and statistics [s] | {post_s:.3f} |",
        f"| first run in this process: set-up + stepping incl. JIT or cache load [s] | "
        f"{first_prepare + first_integrate:.2f} |",
        f"| import of pantocat [s] | {import_s:.2f} |",
        "",
        f"Machine: {machine()}.",
        "",
        "The rest of a step is the Newmark update, the contact and dropper small system and the "
        "recording. The two kernels are timed alone after the runs: this is a shared virtual "
        "machine whose speed varies noticeably from one moment to the next, so the kernel rows "
        "and the step time need not add up; compare numbers from one run only.",
    ]
    table = "\n".join(lines)
    print(table)
    sys.path.insert(0, str(Path(__file__).parent))
    import mass_product_ab

    ab = mass_product_ab.main()
    if args.write is not None:
        args.write.write_text(
            "# Performance\n\n"
            "Generated by `python benchmarks/single_run.py --write docs/performance.md`; do not "
            "edit by hand.\n\n## One full-FE run on one core\n\n" + table + "\n\n"
            "## Optimisations, measured before and after in one process\n\n"
            "Zero-free rows for the mass product (the mass matrix does not couple the two wires, "
            "so half of its band is zero), against the full band product used before "
            "(`benchmarks/mass_product_ab.py`):\n\n" + ab + "\n", encoding="utf-8")
    return table


if __name__ == "__main__":
    main()
