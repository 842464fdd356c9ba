"""A/B timings of two steps of a run's set-up (issue 18): each against the code it replaced.

- form finding (:func:`pantocat.statics.form_finding.form_find`): the free block of K
  factorized once per form finding (``_PrescribedSystem``) against a fresh SuperLU
  factorization for every solve of the dropper-weight iteration (the earlier
  ``spsolve`` per solve, rebuilt here by a stand-in class);
- the mass product's stencils (``pantocat.dynamics._kernels._mass_stencils``): the most
  frequent row found on a byte view against ``np.unique(axis=0)`` (the earlier code, copied
  here).

Both variants run interleaved in one process, ``--rounds`` times, on EN 50318 (20 spans) and
on its span repeated to about 1 km; thread CPU time, best and median; and each pair's outputs
are compared for equality (bit for bit).

Run: ``nice -n 10 python benchmarks/setup_ab.py [--rounds N]``
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse.linalg

import pantocat
from pantocat.dynamics import _kernels as kernels
from pantocat.dynamics.simulate import prepare
from pantocat.statics import form_finding
from pantocat.system.build import build_system


class _FactorPerSolve(form_finding._PrescribedSystem):
    """The earlier form finding: ``spsolve`` (a new factorization) at every solve."""

    def __init__(self, stiffness: Any, prescribed: Any) -> None:
        self.stiffness, self.prescribed_dofs = stiffness, prescribed

    def solve(self, load: Any, values: Any) -> Any:
        n = load.size
        is_free = np.ones(n, dtype=bool)
        is_free[self.prescribed_dofs] = False
        free = np.flatnonzero(is_free)
        z = np.zeros(n)
        z[self.prescribed_dofs] = values
        k = self.stiffness.tocsc()
        rhs = load[free] - k[free][:, self.prescribed_dofs] @ values
        z[free] = scipy.sparse.linalg.spsolve(k[free][:, free].tocsc(), rhs)
        return z, k[self.prescribed_dofs] @ z - load[self.prescribed_dofs]


def _stencils_unique_axis(values: Any, run: Any) -> Any:
    """The earlier ``_mass_stencils``: ``np.unique(axis=0)`` per row of the group."""
    lo, hi = int(run[0]), int(run[1])
    hi = lo + 4 * ((hi - lo) // 4)
    stencils = np.zeros((4, 6))
    for c in range(4):
        rows, counts = np.unique(values[lo + c:hi:4], axis=0, return_counts=True)
        stencils[c] = rows[np.argmax(counts)]
    index = np.arange(lo, hi)
    differs = (values[lo:hi] != stencils[(index - lo) % 4]).any(axis=1)
    fix = index[differs]
    return stencils, np.array([lo, hi], dtype=np.int64), fix.astype(np.int64), values[fix].copy()


def _cases() -> dict[str, pantocat.Case]:
    base = pantocat.load_case("en50318-2002")
    span = base.catenary.spans[0]
    km = pantocat.replace(base, {"catenary.spans": [{**span.model_dump(mode="json"),
                                                     "repeat": 17}]})
    return {"EN 50318, 20 spans": base, "EN 50318 span x 17 (1 km)": km}


def _time(fn: Callable[[], Any]) -> tuple[float, Any]:
    start = time.thread_time()
    out = fn()
    return time.thread_time() - start, out


def _equal(a: Any, b: Any) -> bool:
    if dataclasses.is_dataclass(a):
        return all(np.array_equal(getattr(a, f.name), getattr(b, f.name))
                   for f in dataclasses.fields(a))
    return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def main(rounds: int) -> str:
    lines = ["| case | step | before: best / median [ms] | after: best / median [ms] | "
             "speed-up (best) | outputs equal |", "|---|---|---|---|---|---|"]
    current = form_finding._PrescribedSystem
    for label, case in _cases().items():
        mesh = build_system(case)[0].mesh
        op = prepare(case).operator
        values, _, run = kernels._sparse_rows(op.mass_rows)
        def find_before(case: pantocat.Case = case, mesh: Any = mesh) -> Any:
            form_finding._PrescribedSystem = _FactorPerSolve  # type: ignore[misc]
            try:
                return form_finding.form_find(case.catenary, mesh)
            finally:
                form_finding._PrescribedSystem = current  # type: ignore[misc]

        def find_after(case: pantocat.Case = case, mesh: Any = mesh) -> Any:
            return form_finding.form_find(case.catenary, mesh)

        steps = {
            "form finding": (find_before, find_after),
            "mass stencils": (lambda v=values, r=run: _stencils_unique_axis(v, r),
                              lambda v=values, r=run: kernels._mass_stencils(v, r)),
        }
        for step, (before, after) in steps.items():
            times: dict[str, list[float]] = {"before": [], "after": []}
            outs: dict[str, Any] = {}
            for _ in range(rounds):
                for name, fn in (("before", before), ("after", after)):
                    t, outs[name] = _time(fn)
                    times[name].append(t * 1e3)
            b, a = times["before"], times["after"]
            lines.append(f"| {label} | {step} | {min(b):.1f} / {statistics.median(b):.1f} | "
                         f"{min(a):.1f} / {statistics.median(a):.1f} | {min(b) / min(a):.1f} | "
                         f"{_equal(outs['before'], outs['after'])} |")
    text = "\n".join(lines)
    print(text)
    return text


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=9)
    main(parser.parse_args().rounds)
