"""A/B timings of the time loop's kernels: each optimisation against the variant it replaced.

Runs the EN 50318 case's time loop (300 km/h, dt 0.5 ms) for 1000 steps with each variant in
turn, 15 times interleaved (the machine's speed drifts), and prints the best and median time per
step of each. The variants:

- solve: the partitioned factor (four independent chains, see ``pantocat.fem.partitioned``)
  against the single-chain sweep of the whole factor (the operator with its parts emptied);
- mass product: the zero-free rows against the full band (the operator with its zero-free run
  emptied, which makes ``mass_product`` use the whole band);
- memory traffic (issue 18, item 3; ``--traffic``): the parts' factor in one array for both
  sweeps against the two scaled copies, the mass product by constant stencils against the
  zero-free rows, each alone and both (operators built by ``linear_operator(...,
  single_factor=, stencil_mass=)``), and both with the update fused with the next step's M z
  (``run_steps_fused``, built here from the kernel's source; measured, not adopted), with the
  contact force of each against the first over the timed steps; the same with the forward
  sweep of the solve fused in too (``run_steps_fused_forward``, Newmark only); ``--block``
  sets the fused variants' rows per block; ``--profile`` times the
  step's stages alone (mass product, solve, update) with the bytes each streams;
- SIMD lanes (issue 18; ``--lanes``): the four chains of the solve in the lanes of one AVX2
  register (``_four_chains_lanes``, the default) against the scalar lockstep
  (``linear_operator(..., lanes=False)``), the whole step and its contact force compared bit
  for bit; ``--profile`` adds the solve alone with each, with the gather and scatter of b as
  standalone passes (:func:`_lanes_standalone`) and those passes alone; ``--realtime`` the
  realtime factor of the EN 50318 run at 300 km/h, default (trimmed) and full model, with
  each (``domain_trim.py --realtime``'s measure: the stepping's thread CPU time); ``--sizes``
  the chains' sweeps alone per lockstep row on random bands of growing part length (the
  factor from inside L2 to L3: is the sweep bound by memory or in the core?);
- stages: ``run_steps`` written as inlined stage functions (issue 14) against the frozen copy of
  the single 371-line loop it replaced (``_run_steps_before.py``), on the EN 50318 case and on
  the two-pantograph case (two contact points); with ``--calls`` also the stages compiled as
  plain ``@njit`` functions called from the loop instead of inlined.

Run: ``python benchmarks/kernel_ab.py [--calls] [--stages] [--traffic] [--lanes] [--profile]
[--realtime] [--sizes] [--block N] [--rounds N] [--steps N]``
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import statistics
import sys
import time
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg
from numba import njit, uint64
from numpy.typing import NDArray

from pantocat.dynamics import _kernels as kernels
from pantocat.dynamics._lanes import gather4, load4, row_backward, row_forward, scatter4, store4
from pantocat.dynamics.simulate import PreparedRun, _initial_state, _recorder, _workspace, prepare
from pantocat.fem.partitioned import partition
from pantocat.io.case_file import load_case
from pantocat.model.case import replace
from pantocat.system.shared import prepare_shared

sys.path.insert(0, str(Path(__file__).parent))
import _run_steps_before as before  # the benchmark's own frozen copy, beside it
import domain_trim  # beside it: the realtime factor's measure

STEPS = 1000
ROUNDS = 15
STAGES = ("_linear_predictor", "_pantograph_predictor", "_contact_geometry", "_contact_couplings",
          "_dropper_couplings", "_active_set", "_count_step", "_catenary_update",
          "_pantograph_update")


class Variant:
    """One time loop to time: the kernel and the inputs it takes (the operator, line, droppers)."""

    def __init__(self, kernel: Callable[..., None], operator: kernels.LinearOperator,
                 line: Any, droppers: Any) -> None:
        self.kernel, self.operator, self.line, self.droppers = kernel, operator, line, droppers


def time_per_step(prepared: PreparedRun, variant: Variant, steps: int = STEPS
                  ) -> tuple[float, float]:
    """Wall and thread CPU time [µs] per step of ``steps`` steps of ``variant`` from the
    initial state (the CPU time leaves out the time the thread waited for a core, which a
    shared machine adds to the wall time)."""
    state, work, rec = _initial_state(prepared), _workspace(prepared), _recorder(prepared)
    args = (variant.operator, variant.line, prepared.points, variant.droppers,
            prepared.pantograph, state, work, rec)
    variant.kernel(*args, 0, 0)  # compilation or cache load, outside the timing
    start, start_cpu = time.perf_counter(), time.thread_time()
    variant.kernel(*args, 0, steps)
    cpu = time.thread_time() - start_cpu
    return (time.perf_counter() - start) / steps * 1e6, cpu / steps * 1e6


def compare(prepared: PreparedRun, variants: dict[str, Variant], title: str,
            rounds: int = ROUNDS, steps: int = STEPS) -> str:
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in variants}
    for variant in variants.values():  # warm-up (compilation or cache load)
        time_per_step(prepared, variant, steps)
    for _ in range(rounds):
        for name, variant in variants.items():
            times[name].append(time_per_step(prepared, variant, steps))
    lines = []
    for name, values in times.items():
        wall, cpu = [w for w, _ in values], [c for _, c in values]
        lines.append(f"| {name} | {min(wall):.1f} | {statistics.median(wall):.1f} | "
                     f"{min(cpu):.1f} | {statistics.median(cpu):.1f} |")
    return "\n".join([f"| {title} | best | median | CPU best | CPU median |",
                      "| --- | --- | --- | --- | --- |", *lines])


def operator_variant(prepared: PreparedRun, operator: kernels.LinearOperator) -> Variant:
    return Variant(kernels.run_steps, operator, prepared.line, prepared.droppers)


def run_steps_with_calls() -> Callable[..., None]:
    """``run_steps`` with its stages compiled as separate ``@njit`` functions (not inlined):
    the loop's code with the stage names bound to non-inlined copies of the stages."""
    names = dict(vars(kernels))
    for name in STAGES:
        names[name] = njit(getattr(kernels, name).py_func)
    loop = kernels.run_steps.py_func
    return njit(types.FunctionType(loop.__code__, names, "run_steps_with_calls"))


def stage_variants(prepared: PreparedRun, calls: bool) -> dict[str, Variant]:
    old_line, old_drop = before.old_inputs(prepared.line, prepared.droppers)
    variants = {
        "stages, inlined (today)": operator_variant(prepared, prepared.operator),
        "one loop (before issue 14)": Variant(before.run_steps, prepared.operator, old_line,
                                              old_drop),
    }
    if calls:
        variants["stages as calls"] = Variant(run_steps_with_calls(), prepared.operator,
                                              prepared.line, prepared.droppers)
    return variants


def storage_operator(prepared: PreparedRun, single_factor: bool, stencil_mass: bool,
                     lanes: bool = False) -> kernels.LinearOperator:
    """The case's operator with the chosen storage of the parts' factor and of M (and the
    SIMD lanes of the solve or, by default here, the scalar lockstep the traffic variants
    were measured with)."""
    shared = prepare_shared(prepared.case)
    return kernels.linear_operator(shared.factor, shared.system.mass, prepared.operator.coef,
                                   shared.effective_matrix, single_factor=single_factor,
                                   stencil_mass=stencil_mass, lanes=lanes)


# ---- the update fused with the next step's M z (measured, not adopted) ---------------------

FUSED_BLOCK = 256
"""Rows per block of :func:`_update_and_mass`: its five vectors' blocks (10 kB) stay in L1."""


@njit(inline="always")
def _update_rows(sc: kernels.Scheme, u: NDArray[np.float64], v: NDArray[np.float64],
                 a: NDArray[np.float64], rhs: NDArray[np.float64], z: NDArray[np.float64],
                 first: int, last: int) -> None:
    """Rows [first, last) of the update of :func:`kernels._catenary_update` (same arithmetic)."""
    a0, a2, a3, dt, gamma = sc.a0, sc.a2, sc.a3, sc.dt, sc.gamma
    y_u, y_v, y_a, inv_q = sc.y_u, sc.y_v, sc.y_a, sc.inv_q
    x_u, x_v, x_a, p_over_q = sc.x_u, sc.x_v, sc.x_a, sc.p_over_q
    for row in range(first, last):
        # unsigned: first is not known to be >= 0 here, and the wraparound test of a signed
        # index would keep the loop from being vectorised (3.5 times slower, measured)
        i = uint64(row)
        u_new = (y_u * u[i] + y_v * v[i] + y_a * a[i]) * inv_q + rhs[i]  # _y_over_q + rhs
        a_new = a0 * (u_new - u[i]) - a2 * v[i] - a3 * a[i]
        v_new = v[i] + dt * ((1.0 - gamma) * a[i] + gamma * a_new)
        u[i] = u_new
        v[i] = v_new
        a[i] = a_new
        yi = y_u * u_new + y_v * v_new + y_a * a_new
        z[i] = x_u * u_new + x_v * v_new + x_a * a_new - p_over_q * yi


@njit
def _update_and_mass(op: kernels.LinearOperator, sc: kernels.Scheme, u: NDArray[np.float64],
                     v: NDArray[np.float64], a: NDArray[np.float64], rhs: NDArray[np.float64],
                     z: NDArray[np.float64]) -> None:
    """The update's vector loop (:func:`kernels._catenary_update`) and the next step's rhs = M z
    (:func:`kernels._stencil_mass_product`) in one pass over the vectors, by blocks of
    :data:`FUSED_BLOCK` rows: each block is updated, then the stencils run over the block
    eight rows behind (they reach seven rows ahead), reading z and writing rhs while the block
    is in L1; the update of a block reads rhs before the product overwrites it. (Row by row,
    interleaved, the two loops lose their SIMD vectorisation and cost 3.5 times the two
    passes.) The band rows at the ends and the exception rows follow, z being complete then."""
    n = u.size
    lo, hi = op.stencil_rows[0], op.stencil_rows[1]
    done = min(lo + 8, n)
    _update_rows(sc, u, v, a, rhs, z, 0, done)
    for start in range(lo, hi, FUSED_BLOCK):
        end = min(start + FUSED_BLOCK, hi)
        ahead = min(end + 8, n)
        _update_rows(sc, u, v, a, rhs, z, done, ahead)
        done = ahead
        # a call, not inlined: its 24 stencil values would crowd the update's registers
        kernels._stencil_rows(op.stencil_values, z, rhs, start, end)
    _update_rows(sc, u, v, a, rhs, z, done, n)
    kernels._band_rows(op.mass_rows, z, rhs, 0, lo)
    kernels._band_rows(op.mass_rows, z, rhs, hi, n)
    kernels._stencil_fixes(op.stencil_fix_rows, op.stencil_fix_values, op.sparse_offsets, z, rhs)


def _source(function: Any) -> str:
    """Source of a kernel without its decorator."""
    lines = inspect.getsource(function.py_func).splitlines()
    return "\n".join(line for line in lines if not line.startswith("@njit")) + "\n"


def _edit(text: str, old: str, new: str) -> str:
    if text.count(old) != 1:
        raise RuntimeError(f"kernel source changed: {old!r} not found once")
    return text.replace(old, new)


def run_steps_fused() -> Callable[..., None]:
    """``run_steps`` with the update's vector loop and the next step's M z in one pass
    (:func:`_update_and_mass`): built from the kernel's own source (so it follows the kernel)
    with the mass product moved out of ``_linear_predictor`` (done before the first step and by
    each update) and the vector loop cut from ``_catenary_update``. Needs the stencil run."""
    names: dict[str, Any] = dict(vars(kernels))
    names.update(_update_rows=_update_rows, _update_and_mass=_update_and_mass)
    predictor = _edit(_source(kernels._linear_predictor), "    mass_product(op, z, rhs)\n", "")
    predictor = _edit(predictor, "def _linear_predictor(", "def _linear_predictor_fused(")
    update = _source(kernels._catenary_update)
    update = update[:update.index("    a0, a2, a3, dt, gamma = sc.a0")]
    update = _edit(update, "def _catenary_update(", "def _catenary_columns(")
    loop = _source(kernels.run_steps)
    loop = _edit(loop, "    _predictor_term(u, v, a, sc, z)\n",
                 "    _predictor_term(u, v, a, sc, z)\n    mass_product(op, z, rhs)\n")
    loop = _edit(loop, "_linear_predictor(", "_linear_predictor_fused(")
    loop = _edit(loop, "_catenary_update(", "_catenary_columns(")
    loop = _edit(loop, "work.active, work.small_b)\n",
                 "work.active, work.small_b)\n        _update_and_mass(op, sc, u, v, a, rhs, z)\n")
    loop = _edit(loop, "def run_steps(", "def run_steps_fused(")
    for text, inline in ((predictor, True), (update, True), (loop, False)):
        exec(compile(text, "<kernel_ab fused>", "exec"), names)
        name = text[text.index("def ") + 4:text.index("(")]
        names[name] = njit(inline="always")(names[name]) if inline else njit(names[name])
    return names["run_steps_fused"]  # type: ignore[no-any-return]


# ---- the update, M z and the forward sweep in one pass (measured, not adopted) -------------

@njit
def _mass_range(op: kernels.LinearOperator, z: NDArray[np.float64], rhs: NDArray[np.float64],
                r0: int, r1: int) -> None:
    """rhs[r] = (M z)[r] for r0 <= r < r1: the stencils over the whole groups inside the stencil
    run, the full band for the rest, the exception rows overwritten."""
    lo, hi = op.stencil_rows[0], op.stencil_rows[1]
    a = max(r0, lo)
    b = min(r1, hi)
    g0 = lo + ((a - lo + 3) // 4) * 4
    g1 = lo + ((b - lo) // 4) * 4
    if a < b and g0 < g1:
        kernels._band_rows(op.mass_rows, z, rhs, r0, g0)
        kernels._stencil_rows(op.stencil_values, z, rhs, g0, g1)
        kernels._band_rows(op.mass_rows, z, rhs, g1, r1)
    else:
        kernels._band_rows(op.mass_rows, z, rhs, r0, r1)
    fix = op.stencil_fix_rows
    k0 = np.searchsorted(fix, r0)
    k1 = np.searchsorted(fix, r1)
    if k1 > k0:
        kernels._stencil_fixes(fix[k0:k1], op.stencil_fix_values[k0:k1], op.sparse_offsets, z,
                               rhs)


@njit(fastmath={"contract"})
def _forward_rows(f: NDArray[np.float64], starts: NDArray[np.int64], t0: int, t1: int,
                  b: NDArray[np.float64]) -> None:
    """Rows t0 <= t < t1 (t0 >= 5) of the four chains' forward sweep U y = b in lockstep, as in
    :func:`kernels._four_chains_unit` (the last five results re-read from b at the start)."""
    u1, u2, u3, u4, u5 = uint64(1), uint64(2), uint64(3), uint64(4), uint64(5)
    s0, s1, s2, s3 = starts[0] + t0, starts[1] + t0, starts[2] + t0, starts[3] + t0
    p1, p2, p3, p4, p5 = b[s0 - 1], b[s0 - 2], b[s0 - 3], b[s0 - 4], b[s0 - 5]
    q1, q2, q3, q4, q5 = b[s1 - 1], b[s1 - 2], b[s1 - 3], b[s1 - 4], b[s1 - 5]
    r1, r2, r3, r4, r5 = b[s2 - 1], b[s2 - 2], b[s2 - 3], b[s2 - 4], b[s2 - 5]
    w1, w2, w3, w4, w5 = b[s3 - 1], b[s3 - 2], b[s3 - 3], b[s3 - 4], b[s3 - 5]
    for t in range(t1 - t0):
        i = uint64(s0 + t)
        x = (b[i] - f[i - u5, 5] * p5 - f[i - u4, 4] * p4) - (
            f[i - u3, 3] * p3 + f[i - u2, 2] * p2) - f[i - u1, 1] * p1
        b[i] = x
        p5, p4, p3, p2, p1 = p4, p3, p2, p1, x
        i = uint64(s1 + t)
        x = (b[i] - f[i - u5, 5] * q5 - f[i - u4, 4] * q4) - (
            f[i - u3, 3] * q3 + f[i - u2, 2] * q2) - f[i - u1, 1] * q1
        b[i] = x
        q5, q4, q3, q2, q1 = q4, q3, q2, q1, x
        i = uint64(s2 + t)
        x = (b[i] - f[i - u5, 5] * r5 - f[i - u4, 4] * r4) - (
            f[i - u3, 3] * r3 + f[i - u2, 2] * r2) - f[i - u1, 1] * r1
        b[i] = x
        r5, r4, r3, r2, r1 = r4, r3, r2, r1, x
        i = uint64(s3 + t)
        x = (b[i] - f[i - u5, 5] * w5 - f[i - u4, 4] * w4) - (
            f[i - u3, 3] * w3 + f[i - u2, 2] * w2) - f[i - u1, 1] * w1
        b[i] = x
        w5, w4, w3, w2, w1 = w4, w3, w2, w1, x


@njit
def _forward_edge(f: NDArray[np.float64], r: int, t: int, b: NDArray[np.float64]) -> None:
    """Row r, the t-th of its part, of the forward sweep (t < 5 or a longer part's extra row)."""
    s = b[r]
    for k in range(min(5, t), 0, -1):
        s -= f[r - k, k] * b[r - k]
    b[r] = s


@njit
def _update_mass_forward(op: kernels.LinearOperator, sc: kernels.Scheme, u: NDArray[np.float64],
                         v: NDArray[np.float64], a: NDArray[np.float64],
                         rhs: NDArray[np.float64], z: NDArray[np.float64]) -> None:
    """The update, the next step's rhs = M z and the forward sweep of its solve in one pass, by
    blocks of :data:`FUSED_BLOCK` rows of each of the four parts: a block is updated (eight rows
    ahead), multiplied, then swept in lockstep while it is in L1. The separators and each part's
    first eight rows are updated first (the stencils of a part's last rows reach them). Newmark
    only (HHT's -alpha F[n] would have to enter rhs before the sweep)."""
    n = u.size
    f = op.chain_factor
    starts, lengths = op.part_start, op.part_length
    m = lengths.min()
    done = np.empty(4, dtype=np.int64)
    for p in range(4):
        first = starts[p] - 5 if p > 0 else 0  # the separator (kd rows) before the part
        done[p] = min(starts[p] + 8, starts[p] + lengths[p])
        _update_rows(sc, u, v, a, rhs, z, first, done[p])
    for t0 in range(0, m, FUSED_BLOCK):
        t1 = min(t0 + FUSED_BLOCK, m)
        for p in range(4):
            end = starts[p] + lengths[p]
            target = min(starts[p] + t1 + 8, end)
            if target > done[p]:
                _update_rows(sc, u, v, a, rhs, z, done[p], target)
                done[p] = target
            _mass_range(op, z, rhs, starts[p] + t0, starts[p] + t1)
        if t0 == 0:
            for p in range(4):
                for t in range(1, 5):
                    _forward_edge(f, starts[p] + t, t, rhs)
            _forward_rows(f, starts, 5, t1, rhs)
        else:
            _forward_rows(f, starts, t0, t1, rhs)
    for p in range(4):  # the longer parts' extra rows
        end = starts[p] + lengths[p]
        if end > done[p]:
            _update_rows(sc, u, v, a, rhs, z, done[p], end)
        _mass_range(op, z, rhs, starts[p] + m, end)
        for t in range(m, lengths[p]):
            _forward_edge(f, starts[p] + t, t, rhs)
    for p in range(3):  # the separators' rows, z complete now
        end = starts[p] + lengths[p]
        _mass_range(op, z, rhs, end, end + 5)
    if starts[3] + lengths[3] < n:
        _update_rows(sc, u, v, a, rhs, z, starts[3] + lengths[3], n)
        _mass_range(op, z, rhs, starts[3] + lengths[3], n)


def run_steps_fused_forward() -> Callable[..., None]:
    """``run_steps`` with the update, M z and the forward sweep in one pass
    (:func:`_update_mass_forward`), built from the kernel's source like
    :func:`run_steps_fused`: the predictor runs only the rest of the solve (backward sweep,
    separators, spikes). Needs the stencil run, the one-array factor and Newmark (alpha = 0)."""
    names: dict[str, Any] = dict(vars(kernels))
    names.update(_update_rows=_update_rows, _update_mass_forward=_update_mass_forward)
    chains = _source(kernels._four_chains_unit)
    header = chains[:chains.index("    for j in range(4):\n        for t in range(1, 5):")]
    forward = _edit(chains[:chains.index("    # backward: t counts rows")],
                    "def _four_chains_unit(", "def _forward_unit(")
    backward = _edit(header + chains[chains.index("    # backward: t counts rows"):],
                     "def _four_chains_unit(", "def _backward_unit(")
    solve = _edit(_source(kernels._partitioned_solve),
                  "_four_chains_unit(op.chain_factor, starts, lengths, b)",
                  "_backward_unit(op.chain_factor, starts, lengths, b)")
    solve = _edit(solve, "def _partitioned_solve(", "def _solve_after_forward(")
    predictor = _edit(_source(kernels._linear_predictor), "    mass_product(op, z, rhs)\n", "")
    predictor = _edit(predictor, "cholesky_solve_inplace(op, rhs)", "_solve_after_forward(op, rhs)")
    predictor = _edit(predictor, "def _linear_predictor(", "def _linear_predictor_fused(")
    update = _source(kernels._catenary_update)
    update = update[:update.index("    a0, a2, a3, dt, gamma = sc.a0")]
    update = _edit(update, "def _catenary_update(", "def _catenary_columns(")
    loop = _source(kernels.run_steps)
    loop = _edit(loop, "    _predictor_term(u, v, a, sc, z)\n",
                 "    _predictor_term(u, v, a, sc, z)\n    mass_product(op, z, rhs)\n"
                 "    _forward_unit(op.chain_factor, op.part_start, op.part_length, rhs)\n")
    loop = _edit(loop, "_linear_predictor(", "_linear_predictor_fused(")
    loop = _edit(loop, "_catenary_update(", "_catenary_columns(")
    loop = _edit(loop, "work.active, work.small_b)\n", "work.active, work.small_b)\n"
                 "        _update_mass_forward(op, sc, u, v, a, rhs, z)\n")
    loop = _edit(loop, "def run_steps(", "def run_steps_fused_forward(")
    for text, inline in ((forward, False), (backward, False), (solve, False), (predictor, True),
                         (update, True), (loop, False)):
        exec(compile(text, "<kernel_ab fused>", "exec"), names)
        name = text[text.index("def ") + 4:text.index("(")]
        names[name] = njit(inline="always")(names[name]) if inline else njit(
            fastmath={"contract"})(names[name]) if "unit" in name else njit(names[name])
    return names["run_steps_fused_forward"]  # type: ignore[no-any-return]


def traffic_variants(prepared: PreparedRun) -> dict[str, Variant]:
    variants = {
        "before: two factor copies, zero-free rows": operator_variant(
            prepared, storage_operator(prepared, False, False)),
        "one factor array": operator_variant(prepared, storage_operator(prepared, True, False)),
        "stencil mass product": operator_variant(prepared, storage_operator(prepared, False, True)),
        "both": operator_variant(prepared, storage_operator(prepared, True, True)),
    }
    op = variants["both"].operator  # the fused variants edit the scalar lockstep's source
    variants["both, update fused with M z"] = Variant(run_steps_fused(), op, prepared.line,
                                                      prepared.droppers)
    if (op.coef[kernels.ALPHA] == 0.0 and op.chain_factor.shape[0] > 0
            and op.stencil_rows[1] > op.stencil_rows[0]):
        variants["both, update, M z and forward sweep fused"] = Variant(
            run_steps_fused_forward(), op, prepared.line, prepared.droppers)
    variants["default"] = operator_variant(prepared, prepared.operator)  # both + SIMD lanes
    return variants


def lane_variants(prepared: PreparedRun) -> dict[str, Variant]:
    """The solve's four chains in SIMD lanes (the default) and in the scalar lockstep."""
    return {
        "scalar lockstep (lanes=False)": operator_variant(
            prepared, storage_operator(prepared, True, True, lanes=False)),
        "default": operator_variant(prepared, prepared.operator),
        "eight chains in two vectors (not adopted)": Variant(
            run_steps_eight(), eight_chain_operator(prepared), prepared.line, prepared.droppers),
    }


def agreement(prepared: PreparedRun, variants: dict[str, Variant], steps: int) -> str:
    """Largest difference [N] of each variant's contact force from the first variant's over
    ``steps`` steps, and whether it is bit-identical to the first and to the default."""
    forces = []
    for variant in variants.values():
        state, work, rec = _initial_state(prepared), _workspace(prepared), _recorder(prepared)
        variant.kernel(variant.operator, variant.line, prepared.points, variant.droppers,
                       prepared.pantograph, state, work, rec, 0, steps)
        forces.append(rec.contact_force.copy())
    default = forces[list(variants).index("default")] if "default" in variants else forces[0]
    lines = [f"| {name} | {np.max(np.abs(f - forces[0])):.1e} | "
             f"{'yes' if np.array_equal(f, forces[0]) else 'no'} | "
             f"{'yes' if np.array_equal(f, default) else 'no'} |"
             for name, f in zip(variants, forces, strict=True)]
    return "\n".join([f"| contact force over {steps} steps | max difference from the first [N] "
                      "| bit-identical to the first | to the default |", "| --- | --- | --- | --- |",
                      *lines])


# not cached: Numba's cache of a caller is not invalidated when a kernel it calls changes

@njit
def _repeat_mass(op: kernels.LinearOperator, x: Any, out: Any, reps: int) -> None:
    for _ in range(reps):
        kernels.mass_product(op, x, out)


@njit
def _repeat_solve(op: kernels.LinearOperator, source: Any, b: Any, reps: int) -> None:
    for _ in range(reps):
        b[:] = source  # the same right-hand side each time (repeated solves would underflow)
        kernels.cholesky_solve_inplace(op, b)


@njit(fastmath={"contract"})
def _lanes_standalone(f: Any, f4: Any, b4: Any, starts: Any, lengths: Any, b: Any) -> None:
    """``kernels._four_chains_lanes`` with the gather of b into b4 and the scatter back as
    passes of their own (all rows of the common length), the sweeps on b4 alone: the
    alternative to gathering and scattering inside the sweeps. Same arithmetic, bit-identical."""
    m = lengths.min()
    for t in range(m):
        for c in range(4):
            b4[t, c] = b[starts[c] + t]
    for t in range(1, 5):  # forward: the first rows, scalar, on b4
        for c in range(4):
            s = b4[t, c]
            for k in range(t, 0, -1):
                s -= f4[t - k, k, c] * b4[t - k, c]
            b4[t, c] = s
    w, rw = uint64(4), uint64(24)
    p5, p4, p3, p2, p1 = (load4(b4, 0), load4(b4, 4), load4(b4, 8), load4(b4, 12),
                          load4(b4, 16))
    for row in range(5, m):
        t = uint64(row)
        i = t * rw
        x = row_forward(load4(b4, t * w), load4(f4, i - uint64(100)), p5,
                        load4(f4, i - uint64(80)), p4, load4(f4, i - uint64(60)), p3,
                        load4(f4, i - uint64(40)), p2, load4(f4, i - uint64(20)), p1)
        store4(b4, t * w, x)
        p5, p4, p3, p2, p1 = p4, p3, p2, p1, x
    for t in range(m - 5, m):
        for c in range(4):
            b[starts[c] + t] = b4[t, c]
    for j in range(4):
        for t in range(m, lengths[j]):
            r = starts[j] + t
            s = b[r]
            for k in range(5, 0, -1):
                s -= f[r - k, k] * b[r - k]
            b[r] = s
    for j in range(4):
        last = starts[j] + lengths[j] - 1
        for t in range(5 + lengths[j] - m):
            r = last - t
            s = b[r] * f[r, 0]
            for k in range(min(5, t), 0, -1):
                s -= f[r, k] * b[r + k]
            b[r] = s
    for t in range(m - 5, m):
        for c in range(4):
            b4[t, c] = b[starts[c] + t]
    e = uint64(m - 6)
    p1, p2, p3, p4, p5 = (load4(b4, (e + 1) * w), load4(b4, (e + 2) * w), load4(b4, (e + 3) * w),
                          load4(b4, (e + 4) * w), load4(b4, (e + 5) * w))
    for u in range(m - 5):
        t = e - uint64(u)
        i = t * rw
        x = row_backward(load4(b4, t * w), load4(f4, i), load4(f4, i + uint64(20)), p5,
                         load4(f4, i + uint64(16)), p4, load4(f4, i + uint64(12)), p3,
                         load4(f4, i + uint64(8)), p2, load4(f4, i + uint64(4)), p1)
        store4(b4, t * w, x)
        p5, p4, p3, p2, p1 = p4, p3, p2, p1, x
    for t in range(m - 5):
        for c in range(4):
            b[starts[c] + t] = b4[t, c]


@njit
def _solve_standalone(op: kernels.LinearOperator, b: Any) -> None:
    """``kernels._partitioned_solve`` with :func:`_lanes_standalone` for the chains."""
    _lanes_standalone(op.chain_factor, op.chain_lanes, op.chain_lanes_work, op.part_start,
                      op.part_length, b)
    kernels._separators_and_spikes(op, b)


@njit
def _repeat_solve_standalone(op: kernels.LinearOperator, source: Any, b: Any, reps: int) -> None:
    for _ in range(reps):
        b[:] = source
        _solve_standalone(op, b)


# ---- eight chains: two vectors of lanes (measured, not adopted) -------------------------------

@njit(fastmath={"contract"})
def _eight_chains_lanes(f: Any, f8: Any, b8: Any, starts: Any, lengths: Any, b: Any) -> None:
    """``kernels._four_chains_lanes`` for eight parts in two vectors of four lanes (chains 0-3
    and 4-7), swept in one loop so that the two vectors' dependency chains overlap; f8[t, k, c]
    and b8[t, c] interleaved chain-fastest over the eight chains."""
    m = lengths.min()
    st = np.empty(8, dtype=np.uint64)
    for c in range(8):
        st[c] = starts[c]
    a0, a1, a2, a3, c4, c5, c6, c7 = st[0], st[1], st[2], st[3], st[4], st[5], st[6], st[7]
    w, rw = uint64(8), uint64(48)
    for j in range(8):
        for t in range(1, 5):
            r = starts[j] + t
            s = b[r]
            for k in range(t, 0, -1):
                s -= f[r - k, k] * b[r - k]
            b[r] = s
    for t in range(5):
        for c in range(8):
            b8[t, c] = b[starts[c] + t]
    p5, p4, p3, p2, p1 = load4(b8, 0), load4(b8, 8), load4(b8, 16), load4(b8, 24), load4(b8, 32)
    q5, q4, q3, q2, q1 = load4(b8, 4), load4(b8, 12), load4(b8, 20), load4(b8, 28), load4(b8, 36)
    for row in range(5, m):
        t = uint64(row)
        i = t * rw  # f8[t - k, k, 0] is at i - k * rw + k * w
        x = row_forward(gather4(b, a0 + t, a1 + t, a2 + t, a3 + t),
                        load4(f8, i - uint64(200)), p5, load4(f8, i - uint64(160)), p4,
                        load4(f8, i - uint64(120)), p3, load4(f8, i - uint64(80)), p2,
                        load4(f8, i - uint64(40)), p1)
        y = row_forward(gather4(b, c4 + t, c5 + t, c6 + t, c7 + t),
                        load4(f8, i - uint64(196)), q5, load4(f8, i - uint64(156)), q4,
                        load4(f8, i - uint64(116)), q3, load4(f8, i - uint64(76)), q2,
                        load4(f8, i - uint64(36)), q1)
        store4(b8, t * w, x)
        store4(b8, t * w + uint64(4), y)
        p5, p4, p3, p2, p1 = p4, p3, p2, p1, x
        q5, q4, q3, q2, q1 = q4, q3, q2, q1, y
    for t in range(m - 5, m):
        for c in range(8):
            b[starts[c] + t] = b8[t, c]
    for j in range(8):
        for t in range(m, lengths[j]):
            r = starts[j] + t
            s = b[r]
            for k in range(5, 0, -1):
                s -= f[r - k, k] * b[r - k]
            b[r] = s
    for j in range(8):
        last = starts[j] + lengths[j] - 1
        for t in range(5 + lengths[j] - m):
            r = last - t
            s = b[r] * f[r, 0]
            for k in range(min(5, t), 0, -1):
                s -= f[r, k] * b[r + k]
            b[r] = s
    for t in range(m - 5, m):
        for c in range(8):
            b8[t, c] = b[starts[c] + t]
    e = uint64(m - 6)
    p1, p2, p3, p4, p5 = (load4(b8, (e + 1) * w), load4(b8, (e + 2) * w), load4(b8, (e + 3) * w),
                          load4(b8, (e + 4) * w), load4(b8, (e + 5) * w))
    v = uint64(4)
    q1, q2, q3, q4, q5 = (load4(b8, (e + 1) * w + v), load4(b8, (e + 2) * w + v),
                          load4(b8, (e + 3) * w + v), load4(b8, (e + 4) * w + v),
                          load4(b8, (e + 5) * w + v))
    for u in range(m - 5):
        t = e - uint64(u)
        i = t * rw
        x = row_backward(load4(b8, t * w), load4(f8, i), load4(f8, i + uint64(40)), p5,
                         load4(f8, i + uint64(32)), p4, load4(f8, i + uint64(24)), p3,
                         load4(f8, i + uint64(16)), p2, load4(f8, i + uint64(8)), p1)
        y = row_backward(load4(b8, t * w + v), load4(f8, i + v), load4(f8, i + uint64(44)), q5,
                         load4(f8, i + uint64(36)), q4, load4(f8, i + uint64(28)), q3,
                         load4(f8, i + uint64(20)), q2, load4(f8, i + uint64(12)), q1)
        scatter4(b, a0 + t, a1 + t, a2 + t, a3 + t, x)
        scatter4(b, c4 + t, c5 + t, c6 + t, c7 + t, y)
        p5, p4, p3, p2, p1 = p4, p3, p2, p1, x
        q5, q4, q3, q2, q1 = q4, q3, q2, q1, y


@njit
def _solve_eight(op: kernels.LinearOperator, b: Any) -> None:
    """The partitioned solve with eight parts (``eight_chain_operator``)."""
    _eight_chains_lanes(op.chain_factor, op.chain_lanes, op.chain_lanes_work, op.part_start,
                        op.part_length, b)
    kernels._separators_and_spikes(op, b)


@njit
def _repeat_solve_eight(op: kernels.LinearOperator, source: Any, b: Any, reps: int) -> None:
    for _ in range(reps):
        b[:] = source
        _solve_eight(op, b)


def eight_chain_operator(prepared: PreparedRun) -> kernels.LinearOperator:
    """The default operator with its partition redone in eight parts (CHAINS = 8): the parts'
    one-array factor, its interleaved copy over eight lanes, separators and spikes."""
    shared = prepare_shared(prepared.case)
    parts = partition(shared.effective_matrix, n_parts=8)
    if parts is None:
        raise RuntimeError("matrix too small for eight parts")
    op = prepared.operator
    kd = parts.coupling_left.shape[1]
    fact = kernels._unit_factor(parts.factor_lower)
    m = int(parts.part_length.min())
    f8 = np.empty((m, kd + 1, 8))
    for c in range(8):
        f8[:, :, c] = fact[parts.part_start[c]:parts.part_start[c] + m]
    meta = np.zeros((8, 4), dtype=np.int64)
    chunks, offset = [], 0
    for j in range(8):
        for side, spike in ((0, parts.spike_left[j]), (2, parts.spike_right[j])):
            meta[j, side], meta[j, side + 1] = offset, spike.shape[0]
            chunks.append(spike.ravel())
            offset += spike.size
    return op._replace(part_start=parts.part_start.astype(np.int64),
                       part_length=parts.part_length.astype(np.int64),
                       coupling_left=parts.coupling_left, coupling_right=parts.coupling_right,
                       separator_inverse=parts.separator_inverse,
                       separator_work=np.zeros(parts.separator_inverse.shape[0]),
                       spike_meta=meta, spike_values=np.concatenate(chunks), chain_factor=fact,
                       chain_lanes=f8, chain_lanes_work=np.zeros((m, 8)))


def run_steps_eight() -> Callable[..., None]:
    """``run_steps`` with the solve of the predictor on eight parts (:func:`_solve_eight`),
    built from the kernel's source like :func:`run_steps_fused`."""
    names: dict[str, Any] = dict(vars(kernels))
    names.update(_solve_eight=_solve_eight)
    predictor = _edit(_source(kernels._linear_predictor), "cholesky_solve_inplace(op, rhs)",
                      "_solve_eight(op, rhs)")
    predictor = _edit(predictor, "def _linear_predictor(", "def _linear_predictor_eight(")
    loop = _edit(_source(kernels.run_steps), "_linear_predictor(", "_linear_predictor_eight(")
    loop = _edit(loop, "def run_steps(", "def run_steps_eight(")
    for text, inline in ((predictor, True), (loop, False)):
        exec(compile(text, "<kernel_ab eight>", "exec"), names)
        name = text[text.index("def ") + 4:text.index("(")]
        names[name] = njit(inline="always")(names[name]) if inline else njit(names[name])
    return names["run_steps_eight"]  # type: ignore[no-any-return]


@njit
def _repeat_gather_scatter(op: kernels.LinearOperator, b: Any, b4: Any, reps: int) -> None:
    starts, m = op.part_start, op.part_length.min()
    for _ in range(reps):  # the two passes of _lanes_standalone alone
        for t in range(m):
            for c in range(4):
                b4[t, c] = b[starts[c] + t]
        for t in range(m):
            for c in range(4):
                b[starts[c] + t] = b4[t, c]


@njit
def _repeat_update(u: Any, v: Any, a: Any, rhs: Any, z: Any, reps: int) -> None:
    for _ in range(reps):  # the vector loop of _catenary_update, constant coefficients
        for i in range(u.size):
            u_new = 0.5 * u[i] + 0.25 * v[i] + 0.125 * a[i] + rhs[i]
            a_new = 0.3 * (u_new - u[i]) - 0.2 * v[i] - 0.1 * a[i]
            v_new = v[i] + 0.5e-3 * (0.5 * a[i] + 0.5 * a_new)
            u[i] = u_new
            v[i] = v_new
            a[i] = a_new
            z[i] = 0.7 * u_new + 0.6 * v_new + 0.5 * a_new


def profile(prepared: PreparedRun, rounds: int, reps: int = 1000) -> str:
    """Thread CPU time [µs] per call of the step's vector stages alone, and bytes streamed."""
    n = prepared.operator.inv_diag.size
    rng = np.random.default_rng(0)
    x, out = rng.normal(size=n), np.zeros(n)
    vecs = [rng.normal(size=n) * 1e-3 for _ in range(5)]
    before = storage_operator(prepared, False, False)
    after = storage_operator(prepared, True, True)  # scalar lockstep
    lanes = prepared.operator  # the default: SIMD lanes
    work = np.zeros((lanes.chain_lanes.shape[0], 4))
    eight = eight_chain_operator(prepared)

    def nbytes(*arrays: Any) -> int:
        return sum(int(np.asarray(a).nbytes) for a in arrays)

    stages: dict[str, tuple[Callable[[], None], int]] = {
        "M x, zero-free rows": (lambda: _repeat_mass(before, x, out, reps),
                                nbytes(before.sparse_values, x, out)),
        "M x, stencils": (lambda: _repeat_mass(after, x, out, reps),
                          nbytes(after.stencil_fix_values, after.stencil_fix_rows, x, out)),
        "b = r; S⁻¹ b, two factor copies": (lambda: _repeat_solve(before, x, out, reps),
                                     nbytes(before.chain_forward, before.chain_backward,
                                            before.chain_inv_diag) + 6 * nbytes(x)),
        "b = r; S⁻¹ b, one factor array": (lambda: _repeat_solve(after, x, out, reps),
                                    nbytes(after.chain_factor) + 6 * nbytes(x)),
        "b = r; S⁻¹ b, SIMD lanes (default)": (lambda: _repeat_solve(lanes, x, out, reps),
                                         nbytes(lanes.chain_lanes) + 8 * nbytes(x)),
        "b = r; S⁻¹ b, SIMD lanes, standalone gather/scatter": (
            lambda: _repeat_solve_standalone(lanes, x, out, reps),
            nbytes(lanes.chain_lanes) + 12 * nbytes(x)),
        "b = r; S⁻¹ b, eight chains in two vectors": (
            lambda: _repeat_solve_eight(eight, x, out, reps), nbytes(eight.chain_lanes)
            + 8 * nbytes(x)),
        "gather b → b4 and scatter back alone": (
            lambda: _repeat_gather_scatter(lanes, x, work, reps), 4 * nbytes(x)),
        "update u, v, a, z": (lambda: _repeat_update(*vecs, reps), 8 * nbytes(x)),
    }
    for fn, _ in stages.values():  # compile
        fn()
    times: dict[str, list[float]] = {name: [] for name in stages}
    for _ in range(rounds):
        for name, (fn, _) in stages.items():
            start = time.thread_time()
            fn()
            times[name].append((time.thread_time() - start) / reps * 1e6)
    lines = [f"| {name} | {min(times[name]):.1f} | {statistics.median(times[name]):.1f} | "
             f"{b / 1e6:.2f} | {b / min(times[name]) / 1e3:.1f} |"
             for name, (_, b) in stages.items()]
    return "\n".join([f"| stage alone ({reps} calls, n = {n}) | CPU best [µs] | CPU median [µs] "
                      "| MB streamed | GB/s at best |", "| --- | --- | --- | --- | --- |", *lines])


def realtime(rounds: int, speed_kmh: float = 300.0) -> str:
    """Realtime factor (the full pass's simulated time over the stepping's thread CPU time)
    of EN 50318 at ``speed_kmh``, trimmed (the default) and full model, SIMD lanes against the
    scalar lockstep, interleaved in one process."""
    case = replace(load_case("en50318-2002"), {"run.speed_kmh": speed_kmh})
    report = domain_trim.trimmed_domain(case)
    models = {f"trimmed ({report.spans_kept} spans, default)": prepare(
        domain_trim.trim_case(case, report)), "full (20 spans)": prepare(case)}
    runs: dict[str, PreparedRun] = {}
    for name, prepared in models.items():
        scalar = storage_operator(prepared, True, True, lanes=False)
        runs[f"{name}, scalar lockstep"] = dataclasses.replace(prepared, operator=scalar)
        runs[f"{name}, SIMD lanes"] = prepared
    pass_s = (case.run.end_position - case.run.start_position) / case.run.speed
    times: dict[str, list[float]] = {name: [] for name in runs}
    for prepared in runs.values():
        domain_trim._stepping_cpu_s(prepared)  # warm-up
    for _ in range(rounds):
        for name, prepared in runs.items():
            times[name].append(domain_trim._stepping_cpu_s(prepared))
    lines = [f"| EN 50318 at {speed_kmh:g} km/h, pass {pass_s:.2f} s | steps | µs/step (CPU "
             "best) | CPU [s] best / median | realtime factor best / median |",
             "| --- | --- | --- | --- | --- |"]
    for name, prepared in runs.items():
        best, median = min(times[name]), statistics.median(times[name])
        lines.append(f"| {name} | {prepared.n_steps} | {best / prepared.n_steps * 1e6:.0f} | "
                     f"{best:.2f} / {median:.2f} | {pass_s / best:.2f} / {pass_s / median:.2f} |")
    return "\n".join(lines)


@njit
def _repeat_chains(op: kernels.LinearOperator, source: Any, b: Any, reps: int,
                   lanes: bool) -> None:
    for _ in range(reps):
        b[:] = source
        if lanes:
            kernels._four_chains_lanes(op.chain_factor, op.chain_lanes, op.chain_lanes_work,
                                       op.part_start, op.part_length, b)
        else:
            kernels._four_chains_unit(op.chain_factor, op.part_start, op.part_length, b)


def lane_sizes(rounds: int, lengths: tuple[int, ...] = (500, 2000, 4796, 10000)) -> str:
    """Thread CPU time [ns] per lockstep row (four rows, one of each chain; forward and
    backward counted apart) of the chains' sweeps alone, SIMD lanes and scalar lockstep, on
    random diagonally dominant kd = 5 bands of four parts of ``lengths`` rows."""
    rng = np.random.default_rng(0)
    lines = ["| part length m | interleaved factor [kB] | lanes: ns per row of four (best) "
             "| scalar lockstep | ratio |", "| --- | --- | --- | --- | --- |"]
    for m in lengths:
        n = 4 * m + 15
        lower = rng.uniform(-1.0, 1.0, size=(6, n))
        for k in range(6):
            lower[k, n - k:] = 0.0
        lower[0] = 10.0 + rng.uniform(0.5, 1.0, size=n)  # diagonally dominant: SPD
        factor = scipy.linalg.cholesky_banded(lower, lower=True)
        op = kernels.linear_operator(factor, lower, np.zeros(13), lower)
        b = rng.normal(size=n)
        reps = max(20, 400000 // m)
        _repeat_chains(op, b, b.copy(), 1, True)  # compile
        times: dict[str, list[float]] = {"lanes": [], "scalar": []}
        for _ in range(rounds):  # interleaved
            for name, values in times.items():
                x = b.copy()
                start = time.thread_time()
                _repeat_chains(op, b, x, reps, name == "lanes")
                values.append((time.thread_time() - start) / reps / (2 * m) * 1e9)
        best = {name: min(values) for name, values in times.items()}
        lines.append(f"| {m} | {op.chain_lanes.nbytes / 1e3:.0f} | {best['lanes']:.2f} | "
                     f"{best['scalar']:.2f} | {best['scalar'] / best['lanes']:.2f} |")
    return "\n".join(lines)


def main(calls: bool = False, only_stages: bool = False, rounds: int = ROUNDS,
         steps: int = STEPS, traffic: bool = False, profiling: bool = False,
         lanes: bool = False, realtime_factor: bool = False, sizes: bool = False) -> str:
    if realtime_factor or sizes:
        text = realtime(rounds) if realtime_factor else lane_sizes(rounds)
        print(text)
        return text
    prepared = prepare(load_case("en50318-2002"))
    tables = []
    focused = traffic or profiling or lanes
    if (profiling or not (focused or only_stages)):
        tables.append(profile(prepared, rounds))
    if (traffic or not (focused or only_stages)):
        variants = traffic_variants(prepared)
        tables.append(compare(prepared, variants, "memory traffic", rounds, steps))
        tables.append(agreement(prepared, variants, steps))
    if (lanes or not (focused or only_stages)):
        variants = lane_variants(prepared)
        tables.append(compare(prepared, variants, "solve's chains in SIMD lanes", rounds, steps))
        tables.append(agreement(prepared, variants, steps))
    if focused:
        body = "\n\n".join(tables)
        text = (f"Time per step [µs] of the EN 50318 loop (300 km/h), {rounds} interleaved runs "
                f"of {steps} steps each per variant, wall and thread CPU time:\n\n{body}")
        print(text)
        return text
    if not only_stages:
        op = prepared.operator
        empty = np.zeros(0, dtype=np.int64)
        single_chain = op._replace(part_start=empty, part_length=empty)
        zero_free = op._replace(stencil_rows=np.zeros(2, dtype=np.int64))
        full_band = op._replace(sparse_rows=np.zeros(2, dtype=np.int64))
        tables.append(compare(prepared, {
            "partitioned, four chains": operator_variant(prepared, op),
            "single chain": operator_variant(prepared, single_chain)},
            "banded solve S⁻¹ b", rounds, steps))
        tables.append(compare(prepared, {
            "stencils (default)": operator_variant(prepared, op),
            "zero-free rows": operator_variant(prepared, zero_free),
            "full band": operator_variant(prepared, full_band)}, "mass product M x", rounds, steps))
    tables.append(compare(prepared, stage_variants(prepared, calls), "time loop in stages",
                          rounds, steps))
    two = prepare(load_case("en50318-two-pantographs"))
    tables.append(compare(two, stage_variants(two, calls),
                          "time loop in stages, two pantographs", rounds, steps))
    body = "\n\n".join(tables)
    text = (f"Time per step [µs] of the EN 50318 loop (the last table: two pantographs), {rounds} "
            f"interleaved runs of {steps} steps each per variant, wall and thread CPU time:"
            f"\n\n{body}")
    print(text)
    return text


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--calls", action="store_true",
                        help="also time the stages compiled as plain @njit calls")
    parser.add_argument("--stages", action="store_true", help="only the time-loop tables")
    parser.add_argument("--traffic", action="store_true",
                        help="only the memory-traffic variants (issue 18; with --profile: both)")
    parser.add_argument("--lanes", action="store_true",
                        help="only the SIMD lanes against the scalar lockstep (issue 18)")
    parser.add_argument("--realtime", action="store_true",
                        help="only the realtime factor with the SIMD lanes and without")
    parser.add_argument("--sizes", action="store_true",
                        help="only the chains' sweeps per row for growing part lengths")
    parser.add_argument("--profile", action="store_true",
                        help="only the stages timed alone, with their bytes")
    parser.add_argument("--block", type=int, default=FUSED_BLOCK,
                        help="rows per block of the fused variants")
    parser.add_argument("--rounds", type=int, default=ROUNDS)
    parser.add_argument("--steps", type=int, default=STEPS, help="steps per timed run")
    args = parser.parse_args()
    FUSED_BLOCK = args.block  # read when the fused kernels compile, on their first call
    main(args.calls, args.stages, args.rounds, args.steps, args.traffic, args.profile,
         args.lanes, args.realtime, args.sizes)
