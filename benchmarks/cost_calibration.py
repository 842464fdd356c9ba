"""Measure the constants of pantocat.dynamics.cost on this machine (issue 21, docs/reliability.md).

    python benchmarks/cost_calibration.py

Times are the process's CPU time (``time.process_time``): the runs are one thread, so on an
idle machine it is the wall time, and other processes on the shared cores do not stretch it.
For the shared small case and longer lines (4x, 16x the spans) and a longer run, it times the
preparation of the whole line's model, its time loop, and traces the peak
memory of a whole simulation (tracemalloc: NumPy's arrays), then prints the measured constant
per DOF, per (DOF, dropper) entry and per DOF-step next to the module's, and the estimated and
the built model's DOFs. With ``--catalog`` it also times one run of every catalog case against
its estimate (minutes).
"""

from __future__ import annotations

import resource
import sys
import time
import tracemalloc
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import shared_case

from pantocat import catalog
from pantocat.dynamics import cost as cost_model
from pantocat.dynamics.simulate import integrate, prepare, simulate
from pantocat.io.case_file import load_case
from pantocat.system.build import build_system
from pantocat.system.shared import prepare_shared

CASES = {
    "small": {},
    "4x line": {"catenary.spans.0.repeat": 16},
    "16x line": {"catenary.spans.0.repeat": 64},
    "4x line, 14x run": {"catenary.spans.0.repeat": 16, "run.end_position": 900.0,
                         "statistics.section": [100.0, 800.0]},
}


def main() -> None:
    simulate(shared_case.case())  # compile the loop once
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(f"process resident size after one small run: {rss / 1e6:.0f} MB "
          f"(PROCESS_BYTES {cost_model.PROCESS_BYTES / 1e6:.0f} MB)")
    print("the run's own model (est dofs, MB and s) is the one pantocat.simulate builds: the "
          "trimmed domain by default; build/dof and loop/dofstep are the whole line's")
    print(f"{'case':<18} {'dofs':>6} {'est':>6} {'domain':>8} {'drop':>5} {'steps':>6} "
          f"{'build/dof':>10} {'loop/dofstep':>12} {'peak MB':>8} {'est MB':>8} "
          f"{'cpu s':>7} {'est s':>7} {'wall s':>7}")
    for name, changes in CASES.items():
        case = shared_case.case(**changes)
        t0 = time.process_time()
        system, _ = build_system(case)
        shared = prepare_shared(case)
        t1 = time.process_time()
        prepared = prepare(case, shared=shared)
        t5 = time.process_time()
        _, _ = integrate(prepared)
        loop = time.process_time() - t5
        n, n_d = system.n_dofs, system.droppers.node.size
        build = (t1 - t0) / 2  # build_system twice in t1 - t0: alone and in prepare_shared
        t4, w4 = time.process_time(), time.perf_counter()
        simulate(case)
        wall = time.process_time() - t4
        clock = time.perf_counter() - w4
        tracemalloc.start()  # a second run, traced (tracemalloc slows it)
        simulate(case)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        est = cost_model.estimate_cost(case)
        print(f"{name:<18} {n:>6} {est.dofs:>6} {est.domain:>8} {n_d:>5} {prepared.n_steps:>6} "
              f"{build / n * 1e6:>8.2f}us "
              f"{loop / (n * prepared.n_steps) * 1e9:>10.1f}ns {peak / 1e6:>8.1f} "
              f"{(est.memory_bytes - cost_model.PROCESS_BYTES) / 1e6:>8.1f} {wall:>7.2f} "
              f"{est.time_s:>7.2f} {clock:>7.2f}")
    if "--catalog" in sys.argv:
        for name, entry in catalog.entries().items():
            if entry.kind != "case":
                continue
            case = load_case(name)
            start = time.process_time()
            result = simulate(case)
            wall = time.process_time() - start
            est = cost_model.estimate_cost(case)
            print(f"{name:<24} dofs {result.attrs['n_dofs']:>6} est {est.dofs:>6} "
                  f"({est.domain})  cpu "
                  f"{wall:6.2f} s est {est.time_s:6.2f} s")
    print(f"module: PREPARE_S_PER_DOF {cost_model.PREPARE_S_PER_DOF * 1e6:.1f} us, "
          f"LOOP_S_PER_DOF_STEP {cost_model.LOOP_S_PER_DOF_STEP * 1e9:.0f} ns")


if __name__ == "__main__":
    main()
