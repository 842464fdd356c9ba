"""The time loop of many runs in lockstep on a CUDA GPU (the ``pantocat[gpu]`` extra).

Optional and never imported by the CPU path: :mod:`numba.cuda` is imported here at the top, and
this module is loaded only when the GPU backend is chosen (``pantocat campaign --backend gpu``;
the command line imports it, the campaign engine receives the :class:`GpuEnsemble` object).

The scheme is the CPU loop's (:func:`pantocat.dynamics._kernels.run_steps`): implicit HHT-alpha
in float64 on the constant banded factor of S = p M + q K, the catenary's free motion by one
forward and one backward sweep per step, penalty contact (SIA eq 14) and dropper slackening
(SIA eq 15-16) solved inside the step by the bilinear split (SIA eq 21-22) with a fixed-point
active set on a small dense system built from influence columns. All runs of a batch advance
step by step in lockstep (same mesh, band, droppers, pantograph, speed and time step: the same
instruction stream). Each run has :data:`~pantocat.fem.partitioned.CHAINS` threads (lanes)
where its factor is partitioned (the CPU path's Schur-separator partition,
:mod:`pantocat.fem.partitioned`): lane j sweeps part j, lane 0 solves the small separator
system, the mass product and the update are split over the lanes by rows, and the contact and
dropper active set (a short serial stage) is lane 0's; a block holds 32 runs x 4 lanes, and a
warp is 32 runs of one lane. Smaller factors (and ``chains=False``) get one thread per run.
Every per-run array is stored run-fastest (``[..., n_runs]``): the 32 threads of a warp read 32
consecutive doubles for each entry of the vectors and of the factor.

Why every run has its own factor: the runs of an installation campaign (SIA §2.3.1.3) are
built with other dropper lengths, and a dropper's lumped mass follows its length, so M (and S)
differ from run to run on the dropper nodes; K, the band structure and the
DOF numbering are the same. A shared factor would change the results by more than the CPU
path's round-off; the factors are therefore stored run-fastest beside the vectors (the same
coalesced read pattern; :func:`bytes_per_run`), which keeps the GPU path equal to the CPU path to
round-off. Runs of a catenary that differ only by a contact-wire offset have equal factors; they
are stored once per run all the same (simplicity over memory).

Scope: one pantograph of lumped masses (no pan head: one contact point with constant weights),
one contact wire, no overlap, no stitch wire, no virtual sensors, a constant external force on
the pantograph (no random aerodynamic force, no base motion). :meth:`GpuEnsemble.check` refuses
anything else up front with a :class:`~pantocat.errors.CaseError` naming the field. Dropper
forces are not recorded (their (time, dropper) table for a thousand runs does not fit the
device; NaN in the datasets), the other signals are.
"""

from __future__ import annotations

import math
import os
import time as _time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import cuda
from numpy.typing import NDArray

from pantocat.dynamics import _kernels as kernels
from pantocat.dynamics.simulate import PreparedRun, _initial_state
from pantocat.errors import CaseError, SimulationError
from pantocat.fem.partitioned import CHAINS
from pantocat.model.case import Case

THREADS_PER_BLOCK = 64
"""CUDA threads per block of one lane per run (two warps)."""

RUNS_PER_CHAIN_BLOCK = 32
"""Runs per block with a lane per chain: blocks of 32 x CHAINS threads, so that a warp is the
same lane of 32 runs (the same part's rows: coalesced)."""

CHUNK_STEPS = 500
"""Time steps per kernel launch (the CPU path's chunk): finiteness is checked between them."""

DEVICE_MEMORY_SHARE = 0.6
"""Share of the device's free memory a batch may use."""

MAX_BATCH = 4096
"""The most runs stepped together."""

# the kernel module's counter indices, as plain globals for the device code
C_ITER, C_MAX_ITER, C_NONCONV, C_LOSS, C_COLUMNS, C_STEPS = (
    kernels.C_ITER, kernels.C_MAX_ITER, kernels.C_NONCONV, kernels.C_LOSS, kernels.C_COLUMNS,
    kernels.C_STEPS)
MAX_ITERATIONS = kernels.MAX_ACTIVE_SET_ITERATIONS

SIMULATOR_VARIABLE = "NUMBA_ENABLE_CUDASIM"
"""Numba's CUDA simulator (for tests without a GPU) runs when this is "1" before import."""


def simulator_enabled() -> bool:
    """Whether Numba's CUDA simulator stands in for a GPU (``NUMBA_ENABLE_CUDASIM=1``)."""
    return os.environ.get(SIMULATOR_VARIABLE, "") == "1"


def check_device() -> None:
    """Raise a one-line :class:`CaseError` naming ``backend`` when no CUDA GPU is usable and
    the simulator is not enabled.

    Raises
    ------
    CaseError
        When neither a CUDA GPU nor Numba's CUDA simulator is available.
    """
    if simulator_enabled():
        return
    try:
        available = bool(cuda.is_available())
    except Exception:  # a broken driver or toolkit: say so in one line
        available = False
    if not available:
        raise CaseError("backend", "gpu", "a CUDA GPU with its driver and toolkit (pip install "
                        "\"pantocat[gpu]\"); none is usable here (or set "
                        f"{SIMULATOR_VARIABLE}=1 for Numba's simulator)")


def check_case(case: Case) -> None:
    """Refuse what the GPU loop does not model, naming the field (see the module docstring).

    Parameters
    ----------
    case
        A run's case.

    Raises
    ------
    CaseError
        Naming the first field outside the GPU backend's scope.
    """
    cat = case.catenary
    refusals: list[tuple[str, Any, bool]] = [
        ("train.pantograph_distances", list(case.train.pantograph_distances),
         len(case.train.pantograph_distances) != 1),
        ("pantograph.head", "a pan head", case.pantograph.head is not None),
        ("catenary.contact_wires", cat.contact_wires, cat.contact_wires != 1),
        ("catenary.overlap", "an overlap", cat.overlap is not None),
        ("catenary.stitch_wire", "a stitch wire", cat.stitch_wire is not None),
        ("sensors", f"{len(case.sensors)} sensor(s)", len(case.sensors) > 0),
    ]
    for field, value, refused in refusals:
        if refused:
            raise CaseError(field, value, "not supported by the GPU backend (one pantograph of "
                            "lumped masses, one contact wire, no overlap, stitch wire or "
                            "sensors); use --backend cpu")


# --------------------------------------------------------------------------------------------
# Device functions (one thread = one run s; arrays indexed [..., s])
# --------------------------------------------------------------------------------------------


@cuda.jit(device=True)
def _element_of(node_x, x, guess):  # type: ignore[no-untyped-def]
    n_nodes = node_x.shape[0]
    e = max(0, min(guess, n_nodes - 2))
    while e < n_nodes - 2 and x > node_x[e + 1]:
        e += 1
    while e > 0 and x < node_x[e]:
        e -= 1
    return e


@cuda.jit(device=True)
def _hermite(xi, length, out):  # type: ignore[no-untyped-def]
    xi2 = xi * xi
    xi3 = xi2 * xi
    out[0] = 1.0 - 3.0 * xi2 + 2.0 * xi3
    out[1] = length * (xi - 2.0 * xi2 + xi3)
    out[2] = 3.0 * xi2 - 2.0 * xi3
    out[3] = length * (xi3 - xi2)


@cuda.jit(device=True)
def _col_at(node_cols, node_win, slot, c, dof, s):  # type: ignore[no-untyped-def]
    if dof < node_win[slot, c, 0, s] or dof >= node_win[slot, c, 1, s]:
        return 0.0
    return node_cols[slot, c, dof, s]


@cuda.jit(device=True)
def _dropper_at(d_lo, d_len, d_ptr, d_val, e, dof, s):  # type: ignore[no-untyped-def]
    if dof < 0:
        return 0.0
    i = dof - d_lo[e]
    if i < 0 or i >= d_len[e]:
        return 0.0
    return d_val[d_ptr[e] + i, s]


@cuda.jit(device=True)
def _point_on_dropper(shape, dofs, d_lo, d_len, d_ptr, d_val, e, s):  # type: ignore[no-untyped-def]
    nw = 0.0
    for j in range(4):
        nw += shape[j] * _dropper_at(d_lo, d_len, d_ptr, d_val, e, dofs[j], s)
    return nw


@cuda.jit(device=True)
def _dropper_on_dropper(d_lo, d_len, d_ptr, d_val, e, mw, cw, s):  # type: ignore[no-untyped-def]
    return (_dropper_at(d_lo, d_len, d_ptr, d_val, e, mw, s)
            - _dropper_at(d_lo, d_len, d_ptr, d_val, e, cw, s))


@cuda.jit(device=True)
def _solve(fwd, bwd, inv, b, s):  # type: ignore[no-untyped-def]
    """b[:, s] = S⁻¹ b[:, s] by the scaled factor (the sweeps of cholesky_solve_inplace)."""
    n = b.shape[0]
    kd = fwd.shape[1] - 1
    for i in range(n):
        acc = b[i, s] * inv[i, s]
        for k in range(min(kd, i), 0, -1):
            acc -= fwd[i, k, s] * b[i - k, s]
        b[i, s] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i, s] * inv[i, s]
        for k in range(min(kd, n - 1 - i), 0, -1):
            acc -= bwd[i, k, s] * b[i + k, s]
        b[i, s] = acc


@cuda.jit(device=True)
def _solve_kd5(fwd, bwd, inv, b, s):  # type: ignore[no-untyped-def]
    """:func:`_solve` for half-bandwidth 5 (one contact wire), the last five results kept in
    registers: each row's dependency chain then waits on one multiply-add, not on reading back
    the row just stored (kernels._solve_kd5's idea)."""
    n = b.shape[0]
    for i in range(5):
        acc = b[i, s] * inv[i, s]
        for k in range(i, 0, -1):
            acc -= fwd[i, k, s] * b[i - k, s]
        b[i, s] = acc
    x1, x2, x3, x4, x5 = b[4, s], b[3, s], b[2, s], b[1, s], b[0, s]
    for r in range(5, n):
        x = (b[r, s] * inv[r, s] - fwd[r, 5, s] * x5 - fwd[r, 4, s] * x4) - (
            fwd[r, 3, s] * x3 + fwd[r, 2, s] * x2) - fwd[r, 1, s] * x1
        b[r, s] = x
        x5, x4, x3, x2, x1 = x4, x3, x2, x1, x
    for i in range(n - 1, n - 6, -1):
        acc = b[i, s] * inv[i, s]
        for k in range(n - 1 - i, 0, -1):
            acc -= bwd[i, k, s] * b[i + k, s]
        b[i, s] = acc
    x1, x2, x3, x4, x5 = b[n - 5, s], b[n - 4, s], b[n - 3, s], b[n - 2, s], b[n - 1, s]
    for r in range(n - 6, -1, -1):
        x = (b[r, s] * inv[r, s] - bwd[r, 5, s] * x5 - bwd[r, 4, s] * x4) - (
            bwd[r, 3, s] * x3 + bwd[r, 2, s] * x2) - bwd[r, 1, s] * x1
        b[r, s] = x
        x5, x4, x3, x2, x1 = x4, x3, x2, x1, x


@cuda.jit(device=True)
def _chain_sweep(cf, cb, ci, b, start, length, s):  # type: ignore[no-untyped-def]
    """Forward and backward sweeps of one part of the partitioned factor, rows
    [start, start + length) (kernels._chain_row_forward / _backward)."""
    kd = cf.shape[1] - 1
    for t in range(length):
        r = start + t
        acc = b[r, s] * ci[r, s]
        for k in range(min(kd, t), 0, -1):
            acc -= cf[r, k, s] * b[r - k, s]
        b[r, s] = acc
    last = start + length - 1
    for t in range(length):
        r = last - t
        acc = b[r, s] * ci[r, s]
        for k in range(min(kd, t), 0, -1):
            acc -= cb[r, k, s] * b[r + k, s]
        b[r, s] = acc


@cuda.jit(device=True)
def _separators(part_start, part_length, cpl_l, cpl_r, sep_inv, sep_g, b, s
                ):  # type: ignore[no-untyped-def]
    """The separator rows of b from the parts' sweeps (kernels._partitioned_solve)."""
    kd = cpl_l.shape[1]
    n_sep = part_start.shape[0] - 1
    for j in range(n_sep):
        end = part_start[j] + part_length[j]
        nxt = part_start[j + 1]
        for r in range(kd):
            acc = b[end + r, s]
            for c in range(kd):
                acc -= cpl_l[j, r, c, s] * b[end - kd + c, s]
                acc -= cpl_r[j, r, c, s] * b[nxt + c, s]
            sep_g[j * kd + r, s] = acc
    for j in range(n_sep):
        end = part_start[j] + part_length[j]
        for r in range(kd):
            row = j * kd + r
            acc = 0.0
            for c in range(n_sep * kd):
                acc += sep_inv[row, c, s] * sep_g[c, s]
            b[end + r, s] = acc


@cuda.jit(device=True)
def _spikes(part_start, part_length, sp_meta, sp_val, b, j, kd, s):  # type: ignore[no-untyped-def]
    """Part j's rows corrected by its spikes times the separators' values
    (kernels._partitioned_solve); the spikes on common windows (zero-padded)."""
    n_sep = part_start.shape[0] - 1
    if j > 0:
        ptr = sp_meta[j, 0]
        sep = part_start[j] - kd
        for i in range(sp_meta[j, 1]):
            acc = 0.0
            for c in range(kd):
                acc += sp_val[ptr + i * kd + c, s] * b[sep + c, s]
            b[part_start[j] + i, s] -= acc
    if j < n_sep:
        ptr = sp_meta[j, 2]
        rows = sp_meta[j, 3]
        sep = part_start[j] + part_length[j]
        first = sep - rows
        for i in range(rows):
            acc = 0.0
            for c in range(kd):
                acc += sp_val[ptr + i * kd + c, s] * b[sep + c, s]
            b[first + i, s] -= acc


@cuda.jit(device=True)
def _truncated_column(fwd, bwd, inv, dof, tol, out, slot, c, s):  # type: ignore[no-untyped-def]
    """out[slot, c, :, s] = S⁻¹ e_dof cut where it has decayed (kernels.truncated_solve with a
    unit source); ``out`` zero on entry; returns the window (lo, hi)."""
    n = inv.shape[0]
    kd = fwd.shape[1] - 1
    peak = 0.0
    small = 0
    hi = n
    for i in range(dof, n):
        acc = inv[i, s] if i == dof else 0.0
        for k in range(min(kd, i - dof), 0, -1):
            acc -= fwd[i, k, s] * out[slot, c, i - k, s]
        out[slot, c, i, s] = acc
        mag = abs(acc)
        if mag > peak:
            peak = mag
        if i > dof and mag <= tol * peak:
            small += 1
            if small > kd:
                hi = i + 1
                break
        else:
            small = 0
    peak = 0.0
    small = 0
    lo = 0
    for i in range(hi - 1, -1, -1):
        acc = out[slot, c, i, s] * inv[i, s]
        for k in range(min(kd, hi - 1 - i), 0, -1):
            acc -= bwd[i, k, s] * out[slot, c, i + k, s]
        out[slot, c, i, s] = acc
        mag = abs(acc)
        if mag > peak:
            peak = mag
        if i < dof and mag <= tol * peak:
            small += 1
            if small > kd:
                lo = i
                break
        else:
            small = 0
    return lo, hi


@cuda.jit(device=True)
def _node_slot(fwd, bwd, inv, cw_dof, tol, node_cols, node_win, node_of_slot, node, other,
               counters, s):  # type: ignore[no-untyped-def]
    """Slot (0 or 1) holding S⁻¹ e of the w and theta DOFs of ``node`` (computed if needed,
    in the slot not holding ``other``, the element's other node): kernels._node_slot, P = 1."""
    for slot in range(2):
        if node_of_slot[slot, s] == node:
            return slot
    slot = 0
    for cand in range(2):
        held = node_of_slot[cand, s]
        if held < 0 or (held != node and held != other):
            slot = cand
            break
    for c in range(2):
        lo = node_win[slot, c, 0, s]
        hi = node_win[slot, c, 1, s]
        for i in range(lo, hi):
            node_cols[slot, c, i, s] = 0.0
        dof = cw_dof[node, c]
        if dof < 0:
            node_win[slot, c, 0, s] = 0
            node_win[slot, c, 1, s] = 0
            continue
        lo, hi = _truncated_column(fwd, bwd, inv, dof, tol, node_cols, slot, c, s)
        node_win[slot, c, 0, s] = lo
        node_win[slot, c, 1, s] = hi
        counters[C_COLUMNS, s] += 1
    node_of_slot[slot, s] = node
    return slot


@cuda.jit(device=True)
def _solve_small(a, b, m, s):  # type: ignore[no-untyped-def]
    """Gaussian elimination with partial pivoting on a[:m, :m, s] (kernels._solve_small)."""
    for col in range(m):
        piv = col
        best = abs(a[col, col, s])
        for r in range(col + 1, m):
            if abs(a[r, col, s]) > best:
                best = abs(a[r, col, s])
                piv = r
        if piv != col:
            for c in range(m):
                tmp = a[col, c, s]
                a[col, c, s] = a[piv, c, s]
                a[piv, c, s] = tmp
            tmp = b[col, s]
            b[col, s] = b[piv, s]
            b[piv, s] = tmp
        inv = 1.0 / a[col, col, s]
        for r in range(col + 1, m):
            factor = a[r, col, s] * inv
            if factor != 0.0:
                for c in range(col, m):
                    a[r, c, s] -= factor * a[col, c, s]
                b[r, s] -= factor * b[col, s]
    for r in range(m - 1, -1, -1):
        acc = b[r, s]
        for c in range(r + 1, m):
            acc -= a[r, c, s] * b[c, s]
        b[r, s] = acc / a[r, r, s]


@cuda.jit(device=True)
def _record(line_f, node_x, cw_dof, cw_static, support_dof, u, up, vp, ap, fc,
            contact_element, t, r, rec_time, rec_pos, rec_fc, rec_h, rec_up, rec_vp, rec_ap,
            rec_sup, s):  # type: ignore[no-untyped-def]
    """Row r of the recorder (kernels.record_sample, without dropper forces and sensors)."""
    x = line_f[2] + line_f[1] * t
    if s == 0:
        rec_time[r] = t
        rec_pos[r] = x
    rec_fc[r, s] = fc[s]
    xc = x + line_f[3]
    e = _element_of(node_x, xc, contact_element[s])
    length = node_x[e + 1] - node_x[e]
    sh = cuda.local.array(4, np.float64)
    _hermite((xc - node_x[e]) / length, length, sh)
    height = 0.0
    for j in range(4):
        node = e + j // 2
        comp = j % 2
        value = cw_static[node, comp, s]
        dof = cw_dof[node, comp]
        if dof >= 0:
            value += u[dof, s]
        height += sh[j] * value
    rec_h[r, s] = height
    for i in range(up.shape[0]):
        rec_up[r, i, s] = up[i, s]
        rec_vp[r, i, s] = vp[i, s]
        rec_ap[r, i, s] = ap[i, s]
    for j in range(support_dof.shape[0]):
        dof = support_dof[j]
        rec_sup[r, j, s] = u[dof, s] if dof >= 0 else 0.0


# --------------------------------------------------------------------------------------------
# Kernels
# --------------------------------------------------------------------------------------------

# coef: kernels.LinearOperator.coef (A0 .. GAMMA). line_f: [reference height, speed, start
# position, point offset, contact stiffness, column tolerance, compression ratio, ck].
# line_i: [record_every, slack modelled, n_runs]


@cuda.jit
def _record_kernel(line_f, line_i, node_x, cw_dof, cw_static, support_dof, u, up, vp, ap, fc,
                   contact_element, rec_time, rec_pos, rec_fc, rec_h, rec_up, rec_vp, rec_ap,
                   rec_sup):  # type: ignore[no-untyped-def]
    s = cuda.grid(1)
    if s >= line_i[2]:
        return
    _record(line_f, node_x, cw_dof, cw_static, support_dof, u, up, vp, ap, fc,
            contact_element, 0.0, 0, rec_time, rec_pos, rec_fc, rec_h, rec_up, rec_vp, rec_ap,
            rec_sup, s)


@cuda.jit
def _step_kernel(k_begin, k_end, coef, line_f, line_i, node_x, cw_dof, cw_static, support_dof,
                 point_dofs, point_w, p_mass, p_damp, p_stiff, p_sinv, p_force,
                 fwd, bwd, inv, mrows,
                 mw_dof, cwd_dof, d_stiff, d_pre, d_lo, d_len, d_ptr, d_val,
                 u, v, a, z, rhs, up, vp, ap, rhs_p, up_free,
                 slack, slack_force, fc, contact_active, contact_element, prev_shape,
                 cached_element, slot_lr, win, node_cols, node_win, node_of_slot,
                 t_corr, g_wc, active, sa, sb, counters,
                 rec_time, rec_pos, rec_fc, rec_h, rec_up, rec_vp, rec_ap, rec_sup,
                 cf, cb, ci, part_start, part_length, cpl_l, cpl_r, sep_inv, sep_g, sp_meta,
                 sp_val):  # type: ignore[no-untyped-def]
    """Steps k_begin + 1 .. k_end of every run (kernels.run_steps for one contact point).

    Run s = blockIdx.x * blockDim.x + threadIdx.x; blockDim.y threads (lanes) per run. One
    lane: the plain sweeps. CHAINS lanes: lane j sweeps part j of the partitioned factor
    (pantocat.fem.partitioned: cf, cb, ci the parts' scaled factors, cpl_l / cpl_r the
    separators' couplings, sep_inv the separator system's inverse, sp_meta / sp_val the spikes
    on common windows), lane 0 the separator system; the mass product and the update are split
    over the lanes by rows; the contact and dropper active set is lane 0's.
    """
    s = cuda.blockIdx.x * cuda.blockDim.x + cuda.threadIdx.x
    lane = cuda.threadIdx.y
    lanes = cuda.blockDim.y
    run_ok = s < line_i[2]
    n = u.shape[0]
    row_lo = lane * n // lanes
    row_hi = (lane + 1) * n // lanes
    n_d = mw_dof.shape[0]
    kd = fwd.shape[1] - 1
    width = mrows.shape[1]
    a0, a1, a2, a3, a4, a5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    alpha, cm, ck, p, q, dt, gamma = coef[6], coef[7], coef[8], coef[9], coef[10], coef[11], \
        coef[12]
    beta1 = 1.0 + alpha
    x_u = a0 + beta1 * cm * a1
    x_v = a2 + beta1 * cm * a4 + alpha * cm
    x_a = a3 + beta1 * cm * a5
    y_u = beta1 * ck * a1 + alpha
    y_v = beta1 * ck * a4 + alpha * ck
    y_a = beta1 * ck * a5
    p_over_q = p / q
    inv_q = 1.0 / q
    speed, start = line_f[1], line_f[2]
    record_every = line_i[0]

    if run_ok:
        for i in range(row_lo, row_hi):  # z of the first step (kernels._predictor_term)
            yi = y_u * u[i, s] + y_v * v[i, s] + y_a * a[i, s]
            z[i, s] = x_u * u[i, s] + x_v * v[i, s] + x_a * a[i, s] - p_over_q * yi
    if lanes > 1:  # one lane per run: no thread waits for another
        cuda.syncthreads()

    for k in range(k_begin + 1, k_end + 1):
        t = k * dt
        x_ref = start + speed * t
        # ---- free motion of the catenary: rhs = S⁻¹ (M z - alpha F[n]) (SIA eq 21)
        if run_ok:
            for i in range(row_lo, row_hi):
                acc = 0.0
                for kk in range(width):
                    j = i + kk - kd
                    if 0 <= j < n:
                        acc += mrows[i, kk, s] * z[j, s]
                rhs[i, s] = acc
        if lanes > 1:  # one lane per run: no thread waits for another
            cuda.syncthreads()
        if run_ok and lane == 0 and alpha != 0.0:
            f_prev = fc[s]
            if f_prev != 0.0:
                e_prev = contact_element[s]
                for j in range(4):
                    dof = cw_dof[e_prev + j // 2, j % 2]
                    if dof >= 0:
                        rhs[dof, s] -= alpha * f_prev * prev_shape[j, s]
            for d in range(n_d):
                c_d = slack_force[d, s]
                if c_d != 0.0:
                    if mw_dof[d] >= 0:
                        rhs[mw_dof[d], s] -= alpha * c_d
                    if cwd_dof[d] >= 0:
                        rhs[cwd_dof[d], s] += alpha * c_d
        if run_ok and lane == 0 and lanes == 1:
            if kd == 5 and n > 10:
                _solve_kd5(fwd, bwd, inv, rhs, s)
            else:
                _solve(fwd, bwd, inv, rhs, s)
        if lanes > 1:  # one lane per run: no thread waits for another
            cuda.syncthreads()
        if lanes > 1:  # the partitioned solve: a chain per lane, then the separators
            if run_ok:
                _chain_sweep(cf, cb, ci, rhs, part_start[lane], part_length[lane], s)
            cuda.syncthreads()
            if run_ok and lane == 0:
                _separators(part_start, part_length, cpl_l, cpl_r, sep_inv, sep_g, rhs, s)
            cuda.syncthreads()
            if run_ok:
                _spikes(part_start, part_length, sp_meta, sp_val, rhs, lane, kd, s)
            cuda.syncthreads()
        if run_ok and lane == 0:
            _serial_phase(k, x_ref, coef, line_f, line_i, node_x, cw_dof, cw_static,
                          point_dofs, point_w, p_mass, p_damp, p_stiff, p_sinv, p_force,
                          fwd, bwd, inv, mw_dof, cwd_dof, d_stiff, d_pre, d_lo, d_len, d_ptr,
                          d_val, u, v, a, rhs, up, vp, ap, rhs_p, up_free, slack, slack_force,
                          fc, contact_active, contact_element, prev_shape, cached_element,
                          slot_lr, win, node_cols, node_win, node_of_slot, t_corr, g_wc, active,
                          sa, sb, counters)
        if lanes > 1:  # one lane per run: no thread waits for another
            cuda.syncthreads()
        if run_ok:  # Newmark's update of the catenary, fused with z of the next step
            for i in range(row_lo, row_hi):
                u_old, v_old, a_old = u[i, s], v[i, s], a[i, s]
                u_new = (y_u * u_old + y_v * v_old + y_a * a_old) * inv_q + rhs[i, s]
                a_new = a0 * (u_new - u_old) - a2 * v_old - a3 * a_old
                v_new = v_old + dt * ((1.0 - gamma) * a_old + gamma * a_new)
                u[i, s] = u_new
                v[i, s] = v_new
                a[i, s] = a_new
                yi = y_u * u_new + y_v * v_new + y_a * a_new
                z[i, s] = x_u * u_new + x_v * v_new + x_a * a_new - p_over_q * yi
        if lanes > 1:  # one lane per run: no thread waits for another
            cuda.syncthreads()
        if run_ok and lane == 0 and k % record_every == 0:
            _record(line_f, node_x, cw_dof, cw_static, support_dof, u, up, vp, ap, fc,
                    contact_element, t, k // record_every, rec_time, rec_pos, rec_fc, rec_h,
                    rec_up, rec_vp, rec_ap, rec_sup, s)


@cuda.jit(device=True)
def _serial_phase(k, x_ref, coef, line_f, line_i, node_x, cw_dof, cw_static,
                  point_dofs, point_w, p_mass, p_damp, p_stiff, p_sinv, p_force,
                  fwd, bwd, inv, mw_dof, cwd_dof, d_stiff, d_pre, d_lo, d_len, d_ptr,
                  d_val, u, v, a, rhs, up, vp, ap, rhs_p, up_free, slack, slack_force,
                  fc, contact_active, contact_element, prev_shape, cached_element,
                  slot_lr, win, node_cols, node_win, node_of_slot, t_corr, g_wc, active,
                  sa, sb, counters):  # type: ignore[no-untyped-def]
    """One run's step between the catenary's free motion (in rhs) and its update: the
    pantograph's free motion, the contact geometry and gap, the influence columns, the
    couplings, the active set, the correction of rhs by the contact and slack forces, and the
    pantograph's update (one lane; kernels.run_steps's middle stages)."""
    s = cuda.blockIdx.x * cuda.blockDim.x + cuda.threadIdx.x
    n = u.shape[0]
    n_p = up.shape[0]
    n_d = mw_dof.shape[0]
    n_w = point_dofs.shape[1]
    a0, a1, a2, a3, a4, a5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    alpha, ck, q, dt, gamma = coef[6], coef[8], coef[10], coef[11], coef[12]
    beta1 = 1.0 + alpha
    y_u = beta1 * ck * a1 + alpha
    y_v = beta1 * ck * a4 + alpha * ck
    y_a = beta1 * ck * a5
    inv_q = 1.0 / q
    ref_h, offset0 = line_f[0], line_f[3]
    kc, tol, ratio = line_f[4], line_f[5], line_f[6]
    slack_modelled = line_i[1] == 1
    viscous = 1.0 + ck * a1
    shape = cuda.local.array(4, np.float64)
    dofs = cuda.local.array(4, np.int64)
    # ---- free motion of the pantograph
    for i in range(n_p):
        acc = beta1 * p_force[i, s] - alpha * p_force[i, s]
        for j in range(n_p):
            dterm = a1 * up[j, s] + a4 * vp[j, s] + a5 * ap[j, s]
            acc += p_mass[i, j] * (a0 * up[j, s] + a2 * vp[j, s] + a3 * ap[j, s])
            acc += beta1 * p_damp[i, j] * dterm
            acc += alpha * (p_damp[i, j] * vp[j, s] + p_stiff[i, j] * up[j, s])
        rhs_p[i, s] = acc
    if alpha != 0.0:
        for j in range(n_w):
            dof = point_dofs[0, j]
            if dof >= 0:
                rhs_p[dof, s] += alpha * fc[s] * point_w[j]
    for i in range(n_p):
        acc = 0.0
        for j in range(n_p):
            acc += p_sinv[i, j] * rhs_p[j, s]
        up_free[i, s] = acc
    # ---- contact geometry and the gap of the free motions (SIA eq 14)
    x = x_ref + offset0
    e = _element_of(node_x, x, contact_element[s])
    contact_element[s] = e
    length = node_x[e + 1] - node_x[e]
    _hermite((x - node_x[e]) / length, length, shape)
    dofs[0] = cw_dof[e, 0]
    dofs[1] = cw_dof[e, 1]
    dofs[2] = cw_dof[e + 1, 0]
    dofs[3] = cw_dof[e + 1, 1]
    z0 = (shape[0] * cw_static[e, 0, s] + shape[1] * cw_static[e, 1, s]
          + shape[2] * cw_static[e + 1, 0, s] + shape[3] * cw_static[e + 1, 1, s])
    cw_free = 0.0
    for j in range(4):
        dof = dofs[j]
        if dof >= 0:
            cw_free += shape[j] * ((y_u * u[dof, s] + y_v * v[dof, s] + y_a * a[dof, s])
                                   * inv_q + rhs[dof, s])
    up_point = 0.0
    for j in range(n_w):
        dof = point_dofs[0, j]
        if dof >= 0:
            up_point += point_w[j] * up_free[dof, s]
    gap_free = ref_h + up_point - z0 - cw_free
    if e != cached_element[s]:  # influence columns of the element's nodes
        left = _node_slot(fwd, bwd, inv, cw_dof, tol, node_cols, node_win, node_of_slot,
                          e, e + 1, counters, s)
        right = _node_slot(fwd, bwd, inv, cw_dof, tol, node_cols, node_win, node_of_slot,
                           e + 1, e, counters, s)
        slot_lr[0, s] = left
        slot_lr[1, s] = right
        cached_element[s] = e
        lo_c = n
        hi_c = 0
        for m in range(4):
            sl = slot_lr[m // 2, s]
            lo_c = min(lo_c, node_win[sl, m % 2, 0, s])
            hi_c = max(hi_c, node_win[sl, m % 2, 1, s])
        win[0, s] = lo_c
        win[1, s] = hi_c
    # ---- couplings: compliance of the point [m/N], droppers' stretch per unit force
    h = 0.0
    for j in range(n_w):
        dj = point_dofs[0, j]
        if dj < 0:
            continue
        for m in range(n_w):
            dm = point_dofs[0, m]
            if dm >= 0:
                h += point_w[j] * point_w[m] * p_sinv[dj, dm]
    for j in range(4):
        if dofs[j] < 0:
            continue
        for m in range(4):
            h += shape[j] * shape[m] * _col_at(node_cols, node_win, slot_lr[m // 2, s],
                                               m % 2, dofs[j], s)
    if slack_modelled:
        for d in range(n_d):
            mw, cw = mw_dof[d], cwd_dof[d]
            um = 0.0
            uc = 0.0
            history = 0.0
            if mw >= 0:
                um = (y_u * u[mw, s] + y_v * v[mw, s] + y_a * a[mw, s]) * inv_q + rhs[mw, s]
                history += a1 * u[mw, s] + a4 * v[mw, s] + a5 * a[mw, s]
            if cw >= 0:
                uc = (y_u * u[cw, s] + y_v * v[cw, s] + y_a * a[cw, s]) * inv_q + rhs[cw, s]
                history -= a1 * u[cw, s] + a4 * v[cw, s] + a5 * a[cw, s]
            k_d = d_stiff[d, s]
            t_corr[d, s] = d_pre[d, s] + k_d * viscous * (um - uc) - ck * k_d * history
            low = min(mw if mw >= 0 else n, cw if cw >= 0 else n)
            g = 0.0
            if max(mw, cw) >= win[0, s] and low < win[1, s]:
                for m in range(4):
                    sl = slot_lr[m // 2, s]
                    g += shape[m] * (_col_at(node_cols, node_win, sl, m % 2, mw, s)
                                     - _col_at(node_cols, node_win, sl, m % 2, cw, s))
            g_wc[d, s] = g
    # ---- active set of contact and slack droppers (SIA eq 22; kernels._active_set)
    touching = contact_active[s]
    iterations = 0
    converged = False
    n_act = 0
    while iterations < MAX_ITERATIONS:
        iterations += 1
        n_act = 0
        if slack_modelled:
            for d in range(n_d):
                if slack[d, s] == 1:
                    active[n_act, s] = d
                    n_act += 1
        m_sys = 1 + n_act
        for r in range(m_sys):
            for c in range(m_sys):
                sa[r, c, s] = 0.0
            sb[r, s] = 0.0
        if touching == 1:
            sa[0, 0, s] = kc * beta1 * h + 1.0
            sb[0, s] = kc * gap_free
            for r in range(n_act):
                sa[0, 1 + r, s] = kc * beta1 * _point_on_dropper(
                    shape, dofs, d_lo, d_len, d_ptr, d_val, active[r, s], s)
        else:
            sa[0, 0, s] = 1.0
        for r in range(n_act):
            d = active[r, s]
            scale = (1.0 - ratio) * d_stiff[d, s] * viscous * beta1
            sa[1 + r, 0, s] = -scale * g_wc[d, s]
            for c in range(n_act):
                sa[1 + r, 1 + c, s] = -scale * _dropper_on_dropper(
                    d_lo, d_len, d_ptr, d_val, active[c, s], mw_dof[d], cwd_dof[d], s)
            sa[1 + r, 1 + r, s] += 1.0
            sb[1 + r, s] = (1.0 - ratio) * t_corr[d, s]
        _solve_small(sa, sb, m_sys, s)
        changed = False
        if touching == 1:
            if sb[0, s] <= 0.0:
                touching = 0
                changed = True
        else:
            gap = gap_free - beta1 * h * sb[0, s]
            for r in range(n_act):
                gap -= beta1 * sb[1 + r, s] * _point_on_dropper(
                    shape, dofs, d_lo, d_len, d_ptr, d_val, active[r, s], s)
            if gap > 0.0:
                touching = 1
                changed = True
        if slack_modelled:
            for d in range(n_d):
                kv = d_stiff[d, s] * viscous
                tension = t_corr[d, s] + kv * beta1 * sb[0, s] * g_wc[d, s]
                for r in range(n_act):
                    gw = _dropper_on_dropper(d_lo, d_len, d_ptr, d_val, active[r, s],
                                             mw_dof[d], cwd_dof[d], s)
                    if gw != 0.0:
                        tension += kv * beta1 * sb[1 + r, s] * gw
                now_slack = 1 if tension < 0.0 else 0
                if now_slack != slack[d, s]:
                    slack[d, s] = now_slack
                    changed = True
        if not changed:
            converged = True
            break
    f = sb[0, s] if touching == 1 else 0.0
    fc[s] = f
    counters[C_ITER, s] += iterations
    if iterations > counters[C_MAX_ITER, s]:
        counters[C_MAX_ITER, s] = iterations
    if not converged:
        counters[C_NONCONV, s] += 1
    if not f > 0.0:
        counters[C_LOSS, s] += 1
    # ---- update: u[n+1] = u_free + (1 + alpha) sum_i f_i S⁻¹ b_i, Newmark (SIA eq 21)
    if f != 0.0:
        for m in range(4):
            if dofs[m] < 0:
                continue
            sl = slot_lr[m // 2, s]
            cmp = m % 2
            w = beta1 * f * shape[m]
            for i in range(node_win[sl, cmp, 0, s], node_win[sl, cmp, 1, s]):
                rhs[i, s] += w * node_cols[sl, cmp, i, s]
    for d in range(n_d):
        slack_force[d, s] = 0.0
    for r in range(n_act):
        d = active[r, s]
        c_d = sb[1 + r, s]
        slack_force[d, s] = c_d
        lo = d_lo[d]
        ptr0 = d_ptr[d]
        for i in range(d_len[d]):
            rhs[lo + i, s] += beta1 * c_d * d_val[ptr0 + i, s]
    for i in range(n_p):
        up_new = up_free[i, s]
        if f != 0.0:
            for j in range(n_w):
                dof = point_dofs[0, j]
                if dof >= 0:
                    up_new -= beta1 * f * point_w[j] * p_sinv[i, dof]
        ap_new = a0 * (up_new - up[i, s]) - a2 * vp[i, s] - a3 * ap[i, s]
        vp[i, s] += dt * ((1.0 - gamma) * ap[i, s] + gamma * ap_new)
        ap[i, s] = ap_new
        up[i, s] = up_new
    contact_active[s] = 1 if (touching == 1 and f > 0.0) else 0
    for j in range(4):
        prev_shape[j, s] = shape[j]
    counters[C_STEPS, s] += 1


# --------------------------------------------------------------------------------------------
# Host side
# --------------------------------------------------------------------------------------------


def _same(name: str, values: Sequence[Any]) -> None:
    """The runs of a batch must agree on what the lockstep shares."""
    first = np.asarray(values[0])
    for value in values[1:]:
        if not np.array_equal(np.asarray(value), first):
            raise ValueError(f"the runs of a GPU batch differ in {name}: they must share the "
                             "mesh, droppers, pantograph, run and integrator")


def _stack(arrays: Sequence[NDArray[Any]]) -> NDArray[Any]:
    """Per-run arrays stacked run-fastest: shape (*array.shape, n_runs)."""
    return np.ascontiguousarray(np.stack(arrays, axis=-1))


def _dropper_windows(runs: Sequence[PreparedRun]
                     ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                                NDArray[np.float64]]:
    """The dropper columns of every run on common windows (the union of the runs' windows,
    zero-padded): start, length and offset of each window, values (sum of lengths, n_runs)."""
    drops = [r.droppers for r in runs]
    n_d = drops[0].mw_dof.size
    starts = np.array([d.col_start for d in drops])  # (runs, n_d)
    lengths = np.array([np.diff(d.col_ptr) for d in drops])
    empty = lengths == 0
    lo = np.where(empty, np.iinfo(np.int64).max, starts).min(axis=0)
    hi = np.where(empty, -1, starts + lengths).max(axis=0)
    lo = np.where(hi < 0, 0, lo)
    length = np.maximum(hi - lo, 0)
    ptr = np.concatenate([[0], np.cumsum(length)]).astype(np.int64)
    values = np.zeros((int(ptr[-1]), len(runs)))
    for s, d in enumerate(drops):
        for e in range(n_d):
            m = int(d.col_ptr[e + 1] - d.col_ptr[e])
            if m:
                at = int(ptr[e] + d.col_start[e] - lo[e])
                values[at:at + m, s] = d.col_val[d.col_ptr[e]:d.col_ptr[e + 1]]
    return lo.astype(np.int64), length.astype(np.int64), ptr[:-1].copy(), values


def _partition_arrays(runs: Sequence[PreparedRun], chains: bool = True
                      ) -> tuple[int, list[NDArray[Any]]]:
    """The lanes per run (CHAINS when every run has the same partition of its factor, else 1)
    and the kernel's partition arrays: the parts' scaled factors, part starts and lengths,
    couplings, separator inverses, the separator scratch, the spikes on common windows (the
    longest window of each spike over the runs, zero-padded away from the separator) and
    their offsets. Placeholders of the right ranks with one lane."""
    ops = [r.operator for r in runs]
    first = ops[0]
    kd = first.forward.shape[1] - 1
    n_runs = len(runs)
    same = chains and all(op.part_start.size == CHAINS for op in ops) and all(
        np.array_equal(op.part_start, first.part_start)
        and np.array_equal(op.part_length, first.part_length) for op in ops)
    if not same:
        one_i = np.zeros(1, dtype=np.int64)
        return 1, [np.zeros((1, kd + 1, 1)), np.zeros((1, kd + 1, 1)), np.zeros((1, 1)), one_i,
                   one_i.copy(), np.zeros((1, kd, kd, 1)), np.zeros((1, kd, kd, 1)),
                   np.zeros((1, 1, 1)), np.zeros((1, 1)), np.zeros((1, 4), dtype=np.int64),
                   np.zeros((1, 1))]
    n_parts = CHAINS
    meta = np.array([op.spike_meta for op in ops])  # (runs, P, 4)
    rows_left = meta[:, :, 1].max(axis=0)
    rows_right = meta[:, :, 3].max(axis=0)
    common = np.zeros((n_parts, 4), dtype=np.int64)
    offset = 0
    for j in range(n_parts):
        common[j, 0], common[j, 1] = offset, rows_left[j]
        offset += rows_left[j] * kd
        common[j, 2], common[j, 3] = offset, rows_right[j]
        offset += rows_right[j] * kd
    values = np.zeros((max(offset, 1), n_runs))
    for s_, op in enumerate(ops):
        for j in range(n_parts):
            ptr, rows = op.spike_meta[j, 0], op.spike_meta[j, 1]
            values[common[j, 0]:common[j, 0] + rows * kd, s_] = op.spike_values[ptr:ptr + rows * kd]
            ptr, rows = op.spike_meta[j, 2], op.spike_meta[j, 3]
            at = common[j, 2] + (rows_right[j] - rows) * kd  # aligned at the part's last row
            values[at:at + rows * kd, s_] = op.spike_values[ptr:ptr + rows * kd]
    n_sep = first.separator_inverse.shape[0]
    return CHAINS, [
        _stack([op.chain_forward for op in ops]), _stack([op.chain_backward for op in ops]),
        _stack([op.chain_inv_diag for op in ops]),
        np.ascontiguousarray(first.part_start), np.ascontiguousarray(first.part_length),
        _stack([op.coupling_left for op in ops]), _stack([op.coupling_right for op in ops]),
        _stack([op.separator_inverse for op in ops]), np.zeros((n_sep, n_runs)), common, values]


def bytes_per_run(run: PreparedRun) -> int:
    """Device memory [bytes] one run of a batch needs (factor, vectors, columns, recorder)."""
    n = run.system.n_dofs
    kd1 = run.operator.forward.shape[1]
    n_d = run.droppers.mw_dof.size
    n_p = run.pantograph.mass.shape[0]
    n_rec = run.n_steps // run.record_every + 1
    n_s = run.system.support_contact_dof.size
    n_nodes = run.line.node_x.size
    # factor and partitioned factor (forward, backward, 1 / diagonal), mass rows, 6 vectors,
    # 4 node columns, wire heights, dropper columns, small system, pantograph, recorder
    doubles = (2 * n * (2 * kd1 + 1) + n * (2 * kd1 - 1) + 6 * n + 4 * n + 2 * n_nodes
               + run.droppers.col_val.size * 2 + 6 * n_d + (n_d + 1) ** 2 + 8 * n_p
               + n_rec * (2 + 3 * n_p + n_s))
    return 8 * doubles


class GpuEnsemble:
    """Steps prepared runs of one catenary design in lockstep on the GPU.

    Parameters
    ----------
    max_batch
        The most runs stepped together (further limited by the device's free memory).
    chains
        Step each run with :data:`~pantocat.fem.partitioned.CHAINS` threads (one per part of
        its partitioned factor) where the factor is partitioned (the CPU path's partition);
        False: one thread per run.

    Raises
    ------
    CaseError
        Naming ``backend`` when no CUDA GPU is usable (:func:`check_device`).
    """

    name = "gpu"

    def __init__(self, max_batch: int = MAX_BATCH, chains: bool = True) -> None:
        check_device()
        self.max_batch = max(1, int(max_batch))
        self.chains = bool(chains)
        self.stepping_s = 0.0
        """Wall time of the stepping kernels so far [s] (the benchmark's)."""
        self.batches = 0
        """Batches stepped so far."""
        self.lanes = 0
        """Threads per run of the last batch (1, or CHAINS with the partitioned factor)."""

    def check(self, case: Case) -> None:
        """Refuse a case outside the backend's scope (:func:`check_case`)."""
        check_case(case)

    def batch_size(self, run: PreparedRun) -> int:
        """How many runs like ``run`` fit one batch on the device."""
        free = float(cuda.current_context().get_memory_info()[0])
        if not math.isfinite(free):  # the simulator
            return self.max_batch
        return max(1, min(self.max_batch, int(DEVICE_MEMORY_SHARE * free / bytes_per_run(run))))

    def run(self, runs: Sequence[PreparedRun]
            ) -> list[tuple[kernels.Recorder, float] | Exception]:
        """Step ``runs`` (one design: same mesh, droppers, pantograph, run) in batches.

        Parameters
        ----------
        runs
            Prepared runs (:func:`pantocat.dynamics.simulate.prepare`), each inside the scope
            of :func:`check_case`.

        Returns
        -------
        list
            Per run, its recorder (dropper forces NaN) and the stepping wall time of its batch
            [s], or the :class:`SimulationError` of a run that diverged.
        """
        out: list[tuple[kernels.Recorder, float] | Exception] = []
        if not runs:
            return out
        size = self.batch_size(runs[0])
        for begin in range(0, len(runs), size):
            out.extend(self._run_batch(runs[begin:begin + size]))
        return out

    def _run_batch(self, runs: Sequence[PreparedRun]
                   ) -> list[tuple[kernels.Recorder, float] | Exception]:
        first = runs[0]
        for run in runs:
            check_case(run.case)
            if run.moving_force is not None or run.pantograph.force.shape[0] != 1 \
                    or run.points.weights.shape[0] != 1 or run.points.offset.size != 1:
                raise CaseError("backend", "gpu", "one pantograph of lumped masses under a "
                                "constant force (no moving load, aerodynamic force signal or "
                                "base motion)")
        _same("mesh", [r.line.node_x for r in runs])
        _same("DOF numbering", [r.line.cw_dof for r in runs])
        _same("the integrator", [r.operator.coef for r in runs])
        _same("the band", [r.operator.forward.shape for r in runs])
        _same("droppers", [np.concatenate([r.droppers.mw_dof, r.droppers.cw_dof]) for r in runs])
        _same("dropper law", [[r.droppers.compression_ratio, r.droppers.rayleigh_beta,
                               float(r.droppers.slack_modelled)] for r in runs])
        _same("the pantograph", [np.concatenate([r.pantograph.mass.ravel(),
                                                 r.pantograph.damping.ravel(),
                                                 r.pantograph.stiffness.ravel(),
                                                 r.pantograph.s_inv.ravel()]) for r in runs])
        _same("the contact point", [np.concatenate([r.points.offset, r.points.dofs.ravel(),
                                                    r.points.weights.ravel()]) for r in runs])
        _same("the run", [[r.line.reference_height, r.line.speed, r.line.start_position,
                           r.line.contact_stiffness, r.n_steps, r.record_every] for r in runs])
        _same("the supports", [r.system.support_contact_dof for r in runs])
        n_runs = len(runs)
        n = first.system.n_dofs
        n_p = first.pantograph.mass.shape[0]
        n_d = first.droppers.mw_dof.size
        n_rec = first.n_steps // first.record_every + 1
        n_s = first.system.support_contact_dof.size
        states = [_initial_state(r) for r in runs]
        d_lo, d_len, d_ptr, d_val = _dropper_windows(runs)
        line_f = np.array([first.line.reference_height, first.line.speed,
                           first.line.start_position, float(first.points.offset[0]),
                           first.line.contact_stiffness, first.line.column_tolerance,
                           first.droppers.compression_ratio, first.droppers.rayleigh_beta])
        line_i = np.array([first.record_every, int(first.droppers.slack_modelled), n_runs],
                          dtype=np.int64)
        host = {
            "u": _stack([st.u for st in states]), "v": _stack([st.v for st in states]),
            "a": _stack([st.a for st in states]),
            "up": _stack([st.up for st in states]), "vp": _stack([st.vp for st in states]),
            "ap": _stack([st.ap for st in states]),
            "slack": _stack([st.slack for st in states]),
            "slack_force": _stack([st.slack_force for st in states]),
            "fc": np.ascontiguousarray(np.array([st.contact_force[0] for st in states])),
            "contact_active": np.array([st.contact_active[0] for st in states], dtype=np.int64),
            "contact_element": np.array([st.contact_element[0] for st in states],
                                        dtype=np.int64),
            "prev_shape": _stack([st.prev_shape[0] for st in states]),
        }
        dev = {key: cuda.to_device(value) for key, value in host.items()}
        shared = [cuda.to_device(np.ascontiguousarray(x)) for x in (
            first.operator.coef, line_f, line_i, first.line.node_x, first.line.cw_dof[0])]
        coef_d, line_f_d, line_i_d, node_x_d, cw_dof_d = shared
        cw_static_d = cuda.to_device(_stack([r.line.cw_static[0] for r in runs]))
        support_d = cuda.to_device(np.ascontiguousarray(first.system.support_contact_dof))
        panto = first.pantograph
        panto_d = [cuda.to_device(np.ascontiguousarray(x)) for x in (
            first.points.dofs, first.points.weights[0, 0], panto.mass, panto.damping,
            panto.stiffness, panto.s_inv)]
        # the external force differs by run: the base springs' preload follows each run's
        # static contact (the "contact" static-force convention)
        panto_d.append(cuda.to_device(_stack([r.pantograph.force[0] for r in runs])))
        op_d = [cuda.to_device(_stack([getattr(r.operator, name) for r in runs]))
                for name in ("forward", "backward", "inv_diag", "mass_rows")]
        drop_d = [cuda.to_device(np.ascontiguousarray(x)) for x in (
            first.droppers.mw_dof, first.droppers.cw_dof)]
        drop_d += [cuda.to_device(_stack([getattr(r.droppers, name) for r in runs]))
                   for name in ("stiffness", "preload")]
        drop_d += [cuda.to_device(x) for x in (d_lo, d_len, d_ptr, d_val)]

        def zeros(shape: tuple[int, ...], dtype: Any = np.float64) -> Any:
            return cuda.to_device(np.zeros(shape, dtype=dtype))

        work = [zeros((n, n_runs)), zeros((n, n_runs)), zeros((n_p, n_runs)),
                zeros((n_p, n_runs))]  # z, rhs, rhs_p, up_free
        cache = [cuda.to_device(np.full(n_runs, -1, dtype=np.int64)),
                 zeros((2, n_runs), np.int64), zeros((2, n_runs), np.int64),
                 zeros((2, 2, n, n_runs)), zeros((2, 2, 2, n_runs), np.int64),
                 cuda.to_device(np.full((2, n_runs), -1, dtype=np.int64))]
        small = [zeros((n_d, n_runs)), zeros((n_d, n_runs)), zeros((max(n_d, 1), n_runs),
                                                                   np.int64),
                 zeros((n_d + 1, n_d + 1, n_runs)), zeros((n_d + 1, n_runs))]
        counters = zeros((len(kernels.COUNTER_NAMES), n_runs), np.int64)
        rec = [zeros((n_rec,)), zeros((n_rec,)), zeros((n_rec, n_runs)), zeros((n_rec, n_runs)),
               zeros((n_rec, n_p, n_runs)), zeros((n_rec, n_p, n_runs)),
               zeros((n_rec, n_p, n_runs)), zeros((n_rec, n_s, n_runs))]
        lanes, partition = _partition_arrays(runs, self.chains)
        self.lanes = lanes
        partition_d = [cuda.to_device(x) for x in partition]
        # the simulator runs one Python thread per CUDA thread: no idle ones there
        threads = min(THREADS_PER_BLOCK, n_runs) if simulator_enabled() else THREADS_PER_BLOCK
        blocks = (n_runs + threads - 1) // threads
        per_block = threads if lanes == 1 else min(threads, RUNS_PER_CHAIN_BLOCK)
        step_blocks = (n_runs + per_block - 1) // per_block
        _record_kernel[blocks, threads](
            line_f_d, line_i_d, node_x_d, cw_dof_d, cw_static_d, support_d, dev["u"], dev["up"],
            dev["vp"], dev["ap"], dev["fc"], dev["contact_element"], *rec)
        cuda.synchronize()
        start = _time.perf_counter()
        diverged_at = np.full(n_runs, -1, dtype=np.int64)
        k = 0
        while k < first.n_steps:
            k_next = min(first.n_steps, k + CHUNK_STEPS)
            _step_kernel[step_blocks, (per_block, lanes)](
                k, k_next, coef_d, line_f_d, line_i_d, node_x_d, cw_dof_d, cw_static_d,
                support_d, *panto_d, *op_d, *drop_d,
                dev["u"], dev["v"], dev["a"], work[0], work[1], dev["up"], dev["vp"],
                dev["ap"], work[2], work[3], dev["slack"], dev["slack_force"], dev["fc"],
                dev["contact_active"], dev["contact_element"], dev["prev_shape"],
                *cache, *small, counters, *rec, *partition_d)
            cuda.synchronize()
            k = k_next
            fc_now = dev["fc"].copy_to_host()
            bad = ~np.isfinite(fc_now) & (diverged_at < 0)
            diverged_at[bad] = k
        wall = _time.perf_counter() - start
        self.stepping_s += wall
        self.batches += 1
        u_end = dev["u"].copy_to_host()
        diverged_at[~np.isfinite(u_end).all(axis=0) & (diverged_at < 0)] = first.n_steps
        host_rec = [x.copy_to_host() for x in rec]
        host_counters = counters.copy_to_host()
        out: list[tuple[kernels.Recorder, float] | Exception] = []
        for s, run in enumerate(runs):
            if diverged_at[s] >= 0:
                out.append(SimulationError(
                    f"the solution diverged before t = {diverged_at[s] * run.coefficients.dt:.3f}"
                    " s (non-finite displacements): check the integrator parameters and the "
                    "time step"))
                continue
            out.append((kernels.Recorder(
                record_every=np.array([run.record_every], dtype=np.int64),
                support_dof=run.system.support_contact_dof.copy(),
                time=host_rec[0].copy(), position=host_rec[1].copy(),
                contact_force=host_rec[2][:, s:s + 1].copy(),
                contact_height=host_rec[3][:, s:s + 1].copy(),
                pantograph_displacement=host_rec[4][:, :, s].copy(),
                pantograph_acceleration=host_rec[6][:, :, s].copy(),
                pantograph_velocity=host_rec[5][:, :, s].copy(),
                support_uplift=host_rec[7][:, :, s].copy(),
                dropper_force=np.full((n_rec, n_d), np.nan),
                counters=host_counters[:, s].copy(),
                sensor_dofs=np.zeros((0, 4), dtype=np.int64), sensor_shape=np.zeros((0, 4)),
                sensor_displacement=np.zeros((n_rec, 0)),
                sensor_acceleration=np.zeros((n_rec, 0))), wall))
        return out
