"""Start-up of a run in a fresh process, phase by phase; prints one JSON object.

Phases: ``import_s`` (the modules a run needs), ``setup_s`` (case, mesh, form finding, assembly,
factorizations, influence columns, initial statics; cold, it includes compiling the set-up's
kernels), ``jit_s`` (compilation of the time loop, or loading it from Numba's cache),
``first_step_s`` (from this script's first statement to the first time step; the interpreter's
own start-up comes before it, and ``benchmarks/performance.py`` times the whole process from
outside). Run it twice with the same ``NUMBA_CACHE_DIR``: the first (cold) compiles, the second
(warm) loads the cache; ``benchmarks/performance.py`` row (f) does exactly that.

Run: ``python benchmarks/startup.py [CASE]``
"""

from __future__ import annotations

import time

T0 = time.perf_counter()

import json  # noqa: E402
import sys  # noqa: E402


def main() -> dict[str, float]:
    start = time.perf_counter()
    from pantocat.dynamics import _kernels as kernels
    from pantocat.dynamics import simulate
    from pantocat.io.case_file import load_case

    imported = time.perf_counter()
    case = load_case(sys.argv[1] if len(sys.argv) > 1 else "en50318-2002")
    prepared = simulate.prepare(case)
    ready = time.perf_counter()
    state = simulate._initial_state(prepared)
    work = simulate._workspace(prepared)
    rec = simulate._recorder(prepared)
    kernels.record_sample(rec, prepared.line, prepared.points, prepared.droppers, state, 0)
    kernels.run_steps(prepared.operator, prepared.line, prepared.points, prepared.droppers,
                      prepared.pantograph, state, work, rec, 0, 0)
    compiled = time.perf_counter()
    out = {"import_s": imported - start, "setup_s": ready - imported, "jit_s": compiled - ready,
           "first_step_s": compiled - T0}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
