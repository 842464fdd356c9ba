"""Compiled kernels of the time loop (Numba). Arrays and scalars in, preallocated arrays out.

Banded matrices are stored transposed from LAPACK's lower storage, ``band_t[j, k] = A[j + k, j]``
(shape (n, kd + 1), C order), so that column j of the Cholesky factor L is contiguous.

The time step is the HHT-alpha scheme with Newmark's relations (alpha = 0 gives plain Newmark),
written for a constant matrix S = p M + q K (Rayleigh damping C = cm M + ck K):

    S u[n+1] = M x + K y + (1 + alpha) F[n+1] - alpha F[n]

with x, y combinations of u[n], v[n], a[n]. Because K = (S - p M) / q, the linear part needs a
single banded product:  S⁻¹ (M x + K y) = y / q + S⁻¹ M (x - (p / q) y).

The non-linear forces F (penalty contact, SIA eq 14; dropper slackening, eq 15-16) are
solved exactly inside each step by the bilinear split of SIA eq 21-22: u[n+1] = u_free +
(1 + alpha) sum_i f_i S⁻¹ b_i, with an active-set iteration on the small system for f_i. The
influence columns S⁻¹ b_i are computed once (droppers) or when the contact point enters a new
element (contact-wire nodes) by banded sweeps cut where the column has fallen below ``tol``
(1e-17) of its peak: beyond the source each entry follows from the previous kd ones, so the cut is
at round-off level; S being dominated by its mass term only keeps the windows short.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, uint64
from numpy.typing import NDArray

from pantocat.dynamics._lanes import gather4, load4, row_backward, row_forward, scatter4, store4
from pantocat.fem.partitioned import CHAINS, partition

# Indices into LinearOperator.coef
A0, A1, A2, A3, A4, A5, ALPHA, CM, CK, P, Q, DT, GAMMA = range(13)
# Indices into State.scalars
S_TIME = 0
# Solver counters, Recorder.counters[C_...], reported under COUNTER_NAMES[C_...]
COUNTER_NAMES = (
    "active_set_iterations",  # C_ITER: active-set iterations, summed over the steps
    "max_active_set_iterations",  # C_MAX_ITER: the most iterations of one step
    "unconverged_steps",  # C_NONCONV: steps whose set did not settle within the maximum
    "contact_loss_steps",  # C_LOSS: steps where some pantograph touched at none of its points
    "influence_columns",  # C_COLUMNS: contact-wire influence columns S⁻¹ e computed
    "steps",  # C_STEPS: time steps taken
)
C_ITER, C_MAX_ITER, C_NONCONV, C_LOSS, C_COLUMNS, C_STEPS = range(len(COUNTER_NAMES))
MAX_ACTIVE_SET_ITERATIONS = 100


class LinearOperator(NamedTuple):
    """Factorized effective matrix S = L Lᵀ of the catenary and its mass matrix.

    The factor is kept as rows and columns scaled by the diagonal, so that each row of a
    triangular sweep costs one fused multiply-add on the critical dependency chain:
    ``forward[i, k] = L[i, i-k] / L[i, i]`` and ``backward[i, k] = L[i+k, i] / L[i, i]``. The
    partitioned factor the time loop sweeps is also kept as one array for both sweeps
    (``chain_factor``, S_j = U D Uᵀ) with the same one multiply-add per row, and M x runs on
    constant stencils where M repeats (``stencil_*``): the step streams 3.1 MB instead of 5.1
    (issue 18; ``docs/performance.md``).
    """

    forward: NDArray[np.float64]  # (n, kd+1), column 0 unused
    backward: NDArray[np.float64]  # (n, kd+1), column 0 unused
    inv_diag: NDArray[np.float64]  # (n,) 1 / L[i, i]
    mass_rows: NDArray[np.float64]  # (n, 2 kd + 1) M[i, i + k - kd], zero outside the matrix
    # The same rows without the band's zeros (M does not couple the two wires): rows in
    # [sparse_rows[0], sparse_rows[1]) hold their nonzeros at column offsets sparse_offsets[i % 2]
    # with values sparse_values[i]; see _sparse_rows. Halves the memory traffic of M x.
    sparse_values: NDArray[np.float64]  # (n, 6)
    sparse_offsets: NDArray[np.int64]  # (2, 6)
    sparse_rows: NDArray[np.int64]  # (2,) the run [lo, hi)
    # Layouts without that pattern (twin contact wires, stitch wires) store every row's
    # nonzeros instead (ELLPACK): value ell_values[i, k] at column ell_columns[i, k]; empty
    # (0 rows) when the run above is used.
    ell_values: NDArray[np.float64]  # (n, w)
    ell_columns: NDArray[np.int32]  # (n, w)
    coef: NDArray[np.float64]  # Newmark / HHT / Rayleigh coefficients, see indices above
    # The partitioned factor of S (pantocat.fem.partitioned) used by cholesky_solve_inplace; the
    # part arrays are empty when the matrix is too small to partition. Parts' factors are scaled
    # like forward / backward and stored at the parts' global rows.
    chain_forward: NDArray[np.float64]  # (n, kd+1)
    chain_backward: NDArray[np.float64]  # (n, kd+1)
    chain_inv_diag: NDArray[np.float64]  # (n,)
    part_start: NDArray[np.int64]  # (P,)
    part_length: NDArray[np.int64]  # (P,)
    coupling_left: NDArray[np.float64]  # (P-1, kd, kd)
    coupling_right: NDArray[np.float64]  # (P-1, kd, kd)
    separator_inverse: NDArray[np.float64]  # ((P-1) kd, (P-1) kd)
    separator_work: NDArray[np.float64]  # ((P-1) kd,) scratch
    spike_meta: NDArray[np.int64]  # (P, 4): left offset, left rows, right offset, right rows
    spike_values: NDArray[np.float64]  # spike windows, each (rows, kd) in row order
    # The parts' factor as ONE array serving both sweeps (kd = 5; see _unit_factor): S_j = U D Uᵀ
    # with U unit lower, chain_factor[i, 0] = 1 / D[i], chain_factor[i, k] = U[i + k, i]. Read by
    # the forward sweep down its diagonals, by the backward sweep along its rows: 48 bytes a row
    # streamed per step instead of the 104 of chain_forward + chain_backward + chain_inv_diag
    # (kept, unread by the CPU loop, for the GPU backend). (0, kd+1) when unused (other kd, or
    # built with single_factor=False): the loop then sweeps the two scaled copies.
    chain_factor: NDArray[np.float64]
    # M x by constant stencils (see _mass_stencils): rows [stencil_rows[0], stencil_rows[1]) are
    # the zero-free run cut to whole groups of four (two wires' w and theta at a node); row
    # lo + 4 m + c is stencil_values[c] at offsets sparse_offsets[c % 2], except the rows listed
    # in stencil_fix_rows (droppers' and steady arms' lumped masses, other element lengths),
    # which are overwritten with their own values stencil_fix_values. Empty run: not used.
    stencil_values: NDArray[np.float64]  # (4, 6)
    stencil_rows: NDArray[np.int64]  # (2,)
    stencil_fix_rows: NDArray[np.int64]  # (m,)
    stencil_fix_values: NDArray[np.float64]  # (m, 6)
    # chain_factor's rows of the parts' common length m interleaved chain-fastest for the SIMD
    # sweep (_four_chains_lanes, issue 18): chain_lanes[t, k, c] = chain_factor[part_start[c] +
    # t, k], so one 4-wide vector holds the four chains' entry; chain_lanes_work (m, 4) is the
    # sweep's interleaved copy of b (scratch). (0, 6, 4) and (0, 4) when unused (no
    # chain_factor, or built with lanes=False): the scalar lockstep _four_chains_unit then.
    chain_lanes: NDArray[np.float64]  # (m, kd + 1, 4)
    chain_lanes_work: NDArray[np.float64]  # (m, 4)


def _scaled_factor(factor_lower: NDArray[np.float64]
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """forward, backward and 1 / diagonal of a factor in LAPACK lower storage (see above)."""
    kd1, n = factor_lower.shape
    diag = factor_lower[0]
    safe = np.where(diag != 0.0, diag, 1.0)  # unused columns of a partitioned factor are zero
    forward = np.zeros((n, kd1))
    backward = np.zeros((n, kd1))
    for k in range(1, min(kd1, n)):
        # L[j + k, j] = factor_lower[k, j]
        backward[: n - k, k] = factor_lower[k, : n - k] / safe[: n - k]
        forward[k:, k] = factor_lower[k, : n - k] / safe[k:]
    return forward, backward, np.where(diag != 0.0, 1.0 / safe, 0.0)


def _unit_factor(factor_lower: NDArray[np.float64]) -> NDArray[np.float64]:
    """One array for both sweeps of a factor in LAPACK lower storage: S = U D Uᵀ with
    ``U[j + k, j] = L[j + k, j] / L[j, j]`` stored at ``[j, k]`` and 1 / D = 1 / L[j, j]² at
    ``[j, 0]`` (zero where the diagonal is, the unused columns of a partitioned factor).

    Forward U y = b: ``y[i] = b[i] - sum_k out[i - k, k] y[i - k]``; backward
    Uᵀ x = D⁻¹ y: ``x[i] = y[i] out[i, 0] - sum_k out[i, k] x[i + k]``: one multiply-add per row
    on the dependency chain in both, as with the two scaled copies of :func:`_scaled_factor`.
    """
    kd1, n = factor_lower.shape
    diag = factor_lower[0]
    safe = np.where(diag != 0.0, diag, 1.0)
    out = np.zeros((n, kd1))
    out[:, 0] = np.where(diag != 0.0, 1.0 / (safe * safe), 0.0)
    for k in range(1, min(kd1, n)):
        out[: n - k, k] = factor_lower[k, : n - k] / safe[: n - k]
    return out


def _mass_stencils(values: NDArray[np.float64], run: NDArray[np.int64]
                   ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64],
                              NDArray[np.float64]]:
    """Constant stencils of the zero-free rows (see :class:`LinearOperator`).

    M is assembled from element matrices; where the elements along both wires are alike (one
    length, one mass per length) every group of four rows (both wires' w and theta at a node)
    repeats the same values, the exceptions being the nodes with lumped masses (droppers' and
    clamps' halves, steady arms) and other element lengths. The stencil of each of the four rows
    of a group is its most frequent value row; the others are kept as exceptions. Returns the
    stencils (4, 6), the run [lo, hi) of whole groups, the exception rows and their values; an
    empty run where exceptions would be more than a quarter of the rows (then the zero-free
    rows are as cheap).
    """
    lo, hi = int(run[0]), int(run[1])
    hi = lo + 4 * ((hi - lo) // 4)
    none = (np.zeros((4, 6)), np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int64),
            np.zeros((0, 6)))
    if hi - lo < 16:
        return none
    stencils = np.zeros((4, 6))
    for c in range(4):
        # each row as one opaque 48-byte item: np.unique(axis=0) sorts field by field, 6x
        # slower; equality by bytes is equality of the values (the exceptions below are found
        # by value)
        group = np.ascontiguousarray(values[lo + c:hi:4])
        _, first, counts = np.unique(group.view(np.dtype((np.void, group.strides[0]))).ravel(),
                                     return_index=True, return_counts=True)
        stencils[c] = group[first[np.argmax(counts)]]
    index = np.arange(lo, hi)
    differs = (values[lo:hi] != stencils[(index - lo) % 4]).any(axis=1)
    fix = index[differs]
    if fix.size > (hi - lo) // 4:
        return none
    return stencils, np.array([lo, hi], dtype=np.int64), fix.astype(np.int64), values[fix].copy()


def linear_operator(factor_lower: NDArray[np.float64], mass_lower: NDArray[np.float64],
                    coef: NDArray[np.float64],
                    s_lower: NDArray[np.float64] | None = None, *, single_factor: bool = True,
                    stencil_mass: bool = True, lanes: bool = True) -> LinearOperator:
    """Build the kernel's operator from LAPACK lower band storage of L and of M.

    With ``s_lower`` (S itself, whose factor L is) the solves of the time loop use the
    partitioned factor of :mod:`pantocat.fem.partitioned` when S is large enough.
    ``single_factor`` and ``stencil_mass`` (the defaults) choose the parts' factor in one array
    and the stencil mass product where the layout allows, False the earlier storage
    (``benchmarks/kernel_ab.py --traffic`` times them all). ``lanes`` (the default) adds the
    parts' factor interleaved for the SIMD sweep of the four chains (with the one-array factor
    only), False keeps the scalar lockstep (``benchmarks/kernel_ab.py --lanes``); the results
    are bit-identical.
    """
    kd1, n = factor_lower.shape
    kd = kd1 - 1
    forward, backward, inv_diag = _scaled_factor(factor_lower)
    mass_rows = np.zeros((n, 2 * kd + 1))
    for k in range(min(kd1, n)):
        mass_rows[: n - k, kd + k] = mass_lower[k, : n - k]  # M[i, i + k]
        mass_rows[k:, kd - k] = mass_lower[k, : n - k]  # M[i, i - k]
    values, offsets, run = _sparse_rows(mass_rows)
    stencils = _mass_stencils(values, run if stencil_mass else np.zeros(2, dtype=np.int64))
    if run[1] > run[0]:
        ell_values, ell_columns = np.zeros((0, 1)), np.zeros((0, 1), dtype=np.int32)
    else:
        ell_values, ell_columns = _ell_rows(mass_rows)
    parts = partition(s_lower) if s_lower is not None else None
    if parts is None:
        empty_i = np.zeros(0, dtype=np.int64)
        chain = (forward[:0], backward[:0], inv_diag[:0], empty_i, empty_i.copy(),
                 np.zeros((0, kd, kd)), np.zeros((0, kd, kd)), np.zeros((0, 0)), np.zeros(0),
                 np.zeros((0, 4), dtype=np.int64), np.zeros(0), forward[:0])
        lane_arrays = (np.zeros((0, kd1, 4)), np.zeros((0, 4)))
    else:
        # the scaled copies stay for other readers (the GPU backend stacks them); the CPU loop
        # streams only chain_factor when there is one
        c_fwd, c_bwd, c_inv = _scaled_factor(parts.factor_lower)
        c_fact = _unit_factor(parts.factor_lower) if single_factor and kd == 5 else forward[:0]
        meta = np.zeros((parts.n_parts, 4), dtype=np.int64)
        chunks: list[NDArray[np.float64]] = []
        offset = 0
        for j in range(parts.n_parts):
            for side, spike in ((0, parts.spike_left[j]), (2, parts.spike_right[j])):
                meta[j, side] = offset
                meta[j, side + 1] = spike.shape[0]
                chunks.append(spike.ravel())
                offset += spike.size
        chain = (c_fwd, c_bwd, c_inv, parts.part_start.astype(np.int64),
                 parts.part_length.astype(np.int64), parts.coupling_left, parts.coupling_right,
                 parts.separator_inverse, np.zeros(parts.separator_inverse.shape[0]), meta,
                 np.concatenate(chunks), c_fact)
        lane_arrays = _lanes_factor(c_fact, parts.part_start, parts.part_length, lanes)
    return LinearOperator(forward, backward, inv_diag, mass_rows, values, offsets, run,
                          ell_values, ell_columns, coef, *chain, *stencils, *lane_arrays)


def _lanes_factor(chain_factor: NDArray[np.float64], starts: NDArray[np.int64],
                  lengths: NDArray[np.int64], lanes: bool
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``chain_lanes`` and ``chain_lanes_work`` of :class:`LinearOperator`: the rows
    [0, m) of the four parts of ``chain_factor`` interleaved chain-fastest (m the parts'
    common length), and the scratch for the interleaved b; empty where not used."""
    kd1 = chain_factor.shape[1]
    if not lanes or chain_factor.shape[0] == 0 or starts.size != 4:
        return np.zeros((0, kd1, 4)), np.zeros((0, 4))
    m = int(lengths.min())
    out = np.empty((m, kd1, 4))
    for c in range(4):
        out[:, :, c] = chain_factor[starts[c]:starts[c] + m]
    return out, np.zeros((m, 4))


def _ell_rows(mass_rows: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """ELLPACK storage of the band rows ``mass_rows`` (see :class:`LinearOperator`): each row's
    nonzeros and their columns, padded with zeros at the row's own column."""
    n, width = mass_rows.shape
    kd = (width - 1) // 2
    nonzero = mass_rows != 0.0
    w = max(1, int(nonzero.sum(axis=1).max(initial=1)))
    values = np.zeros((n, w))
    columns = np.repeat(np.arange(n, dtype=np.int32)[:, None], w, axis=1)
    for i in range(n):
        ks = np.flatnonzero(nonzero[i])
        values[i, :ks.size] = mass_rows[i, ks]
        columns[i, :ks.size] = i + ks - kd
    return values, columns


def _sparse_rows(mass_rows: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """Zero-free storage of the rows of M that follow the node-interleaved pattern.

    With DOFs ``[cw_w, cw_theta, mw_w, mw_theta]`` per node (interior free DOFs start at an even
    index with cw_w), a row couples only to its own wire's two DOFs at the node and its two
    neighbours: column offsets (-4, -3, 0, 1, 4, 5) for even rows, (-5, -4, -1, 0, 3, 4) for odd
    rows. The rows around the middle of the line that fit form the run [lo, hi) of whole
    (even, odd) pairs; other rows use the full band. An empty run (no fit) is valid.
    """
    n, width = mass_rows.shape
    kd = (width - 1) // 2
    offsets = np.array([[-4, -3, 0, 1, 4, 5], [-5, -4, -1, 0, 3, 4]], dtype=np.int64)
    values = np.zeros((n, offsets.shape[1]))
    empty = np.zeros(2, dtype=np.int64)
    if kd < 5 or n < 4 * width:
        return values, offsets, empty
    allowed = np.zeros((2, width), dtype=bool)
    allowed[0, offsets[0] + kd] = True
    allowed[1, offsets[1] + kd] = True
    rows = np.arange(n)
    fits = ~((mass_rows != 0.0) & ~allowed[rows % 2]).any(axis=1)
    fits &= (rows >= kd) & (rows < n - kd)
    lo = hi = n // 2 - (n // 2) % 2
    while lo > 0 and fits[lo - 1]:
        lo -= 1
    while hi < n and fits[hi]:
        hi += 1
    lo += lo % 2
    hi -= (hi - lo) % 2
    if hi <= lo:
        return values, offsets, empty
    for parity in (0, 1):
        index = np.arange(lo + parity, hi, 2)
        values[index] = mass_rows[index][:, offsets[parity] + kd]
    return values, offsets, np.array([lo, hi], dtype=np.int64)


class ContactLine(NamedTuple):
    """Contact-wire geometry seen by the moving contact points."""

    node_x: NDArray[np.float64]  # (n_nodes,) [m]
    cw_dof: NDArray[np.int64]  # (n_wires, n_nodes, 2) free DOF of (w, theta), -1 if fixed
    cw_static: NDArray[np.float64]  # (n_wires, n_nodes, 2) static height [m] and slope
    reference_height: float  # [m] contact-wire design height, where up = 0 touches
    speed: float  # [m/s] of the train
    start_position: float  # [m] of the train's reference (leading pantograph) at t = 0
    contact_stiffness: float  # [N/m] penalty stiffness k_c (SIA eq 14)
    moving_force: float  # [N] per contact point when moving_load, else 0
    column_tolerance: float  # [-] influence columns are cut below this fraction of their peak
    moving_load: bool  # a prescribed force moves along the wire instead of the pantographs
    # Absorbing dashpots on a moving window's cut ends (pantocat.dynamics.window; empty
    # elsewhere): DOF, impedance Z [N·s/m] and the windowed column S⁻¹ e of each (S includes
    # the implicit dashpot's (1 + alpha) a1 Z on its diagonal); see _end_dashpots.
    end_dof: NDArray[np.int64] = np.zeros(0, dtype=np.int64)
    end_impedance: NDArray[np.float64] = np.zeros(0)
    end_col_start: NDArray[np.int64] = np.zeros(0, dtype=np.int64)
    end_col_ptr: NDArray[np.int64] = np.zeros(1, dtype=np.int64)
    end_col_val: NDArray[np.float64] = np.zeros(0)


class ContactPoints(NamedTuple):
    """The P points where the pantographs touch the contact wire.

    Point c is at ``x0 + speed t + offset[c]`` along the line; its vertical position on the
    pantograph side is ``sum_j weights[k, c, j] up[dofs[c, j]]`` (dofs -1: unused). ``weights``
    holds one row per time step k when the weights change along the line (the stagger moves the
    point across the strips), or a single row when they are constant.
    """

    offset: NDArray[np.float64]  # (P,) [m]
    wire: NDArray[np.int64]  # (P,) the contact wire the point touches
    pantograph: NDArray[np.int64]  # (P,) the pantograph the point belongs to
    dofs: NDArray[np.int64]  # (P, n_w)
    weights: NDArray[np.float64]  # (n_steps + 1 or 1, P, n_w)


class DropperOps(NamedTuple):
    """Droppers and their influence columns S⁻¹ (e_mw - e_cw), stored by windows."""

    mw_dof: NDArray[np.int64]
    cw_dof: NDArray[np.int64]
    stiffness: NDArray[np.float64]
    preload: NDArray[np.float64]
    col_start: NDArray[np.int64]  # (n_d,) first DOF of the window
    col_ptr: NDArray[np.int64]  # (n_d + 1,) offsets into col_val
    col_val: NDArray[np.float64]
    compression_ratio: float  # [-] r: a slack dropper pushes with r times its tension
    slack_modelled: bool  # r < 1: droppers slacken (else they are linear springs)
    rayleigh_beta: float  # [s] ck of the damping ck K, whose share a dropper carries
    # A dropper's force is its elastic tension plus its share of the stiffness-proportional
    # Rayleigh damping (ck k_d on the relative velocity); when that total would push, the
    # dropper is slack and the correction cancels both parts (times 1 - compression ratio).
    # The law is written once: dropper_tension, dropper_slack, slack_correction, dropper_force.


class PantographOps(NamedTuple):
    """Matrices of all pantographs (block diagonal) and the inverse of their effective matrix."""

    mass: NDArray[np.float64]
    damping: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    s_inv: NDArray[np.float64]
    # external force [N] on each DOF: one row (constant), or one per time step (a random
    # aerodynamic force, Vo Van 2014 §3.3)
    force: NDArray[np.float64]  # (1 or n_steps + 1, n_p)


class State(NamedTuple):
    """Time-integration state; updated in place."""

    u: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    up: NDArray[np.float64]
    vp: NDArray[np.float64]
    ap: NDArray[np.float64]
    slack_force: NDArray[np.float64]  # (n_d,) dropper correction forces at the current step
    slack: NDArray[np.int8]  # (n_d,) 1 where the dropper is slack
    scalars: NDArray[np.float64]  # [time]
    contact_force: NDArray[np.float64]  # (P,) at the current step [N]
    contact_active: NDArray[np.int64]  # (P,) 1 where the point touches
    contact_element: NDArray[np.int64]  # (P,) contact-wire element of each point
    prev_shape: NDArray[np.float64]  # (P, 4) shape functions of each point at the current step


class Workspace(NamedTuple):
    """Scratch arrays reused by every step."""

    rhs: NDArray[np.float64]
    source: NDArray[np.float64]  # (n,) zeros, holds a unit load while a column is computed
    # S⁻¹ e for the w and theta DOFs of cached nodes: 2 slots per contact point
    node_cols: NDArray[np.float64]  # (2P, 2, n)
    node_win: NDArray[np.int64]  # (2P, 2, 2) windows [lo, hi) of node_cols
    node_of_slot: NDArray[np.int64]  # (2P,) key wire n_nodes + node held by each slot, or -1
    t_corr: NDArray[np.float64]  # (n_d,) elastic + viscous dropper force of u_free
    g_wc: NDArray[np.float64]  # (n_d, P) (e_mw - e_cw) · S⁻¹ N_c for every dropper and point
    active: NDArray[np.int64]  # (n_d,) indices of slack droppers in the small system
    small_a: NDArray[np.float64]  # (P + n_d, P + n_d)
    small_b: NDArray[np.float64]  # (P + n_d,)
    rhs_p: NDArray[np.float64]
    up_free: NDArray[np.float64]


class Recorder(NamedTuple):
    """Preallocated output signals, one row per recorded sample."""

    record_every: NDArray[np.int64]  # (1,)
    support_dof: NDArray[np.int64]  # (n_s,) contact-wire DOF at each support (-1: anchored)
    time: NDArray[np.float64]
    position: NDArray[np.float64]  # (n_rec,) of the train's reference (leading pantograph)
    contact_force: NDArray[np.float64]  # (n_rec, P)
    contact_height: NDArray[np.float64]  # (n_rec, P) contact-wire height at each point
    pantograph_displacement: NDArray[np.float64]  # (n_rec, n_p)
    pantograph_acceleration: NDArray[np.float64]
    pantograph_velocity: NDArray[np.float64]  # (n_rec, n_p)
    support_uplift: NDArray[np.float64]  # (n_rec, n_s)
    dropper_force: NDArray[np.float64]  # (n_rec, n_d)
    counters: NDArray[np.int64]
    # virtual sensors: the element DOFs (w, theta at both nodes; -1 if fixed) of the sensor's
    # wire and the Hermite shape functions at its position
    sensor_dofs: NDArray[np.int64]  # (n_sensors, 4)
    sensor_shape: NDArray[np.float64]  # (n_sensors, 4)
    sensor_displacement: NDArray[np.float64]  # (n_rec, n_sensors)
    sensor_acceleration: NDArray[np.float64]  # (n_rec, n_sensors)


# --------------------------------------------------------------------------------------------
# Banded linear algebra
# --------------------------------------------------------------------------------------------


@njit(cache=True)
def _band_rows(rows: NDArray[np.float64], x: NDArray[np.float64], out: NDArray[np.float64],
               first: int | np.int64, last: int) -> None:
    """out[i] = (A x)[i] for rows first <= i < last of A stored by rows (bounds-checked)."""
    n, width = rows.shape
    kd = (width - 1) // 2
    for i in range(first, last):
        acc = 0.0
        for k in range(width):
            j = i + k - kd
            if 0 <= j < n:
                acc += rows[i, k] * x[j]
        out[i] = acc


@njit(cache=True, fastmath={"reassoc", "contract"})
def band_matvec(rows: NDArray[np.float64], x: NDArray[np.float64],
                out: NDArray[np.float64]) -> None:
    """out = A x for A stored by rows, ``rows[i, k] = A[i, i + k - kd]``."""
    n, width = rows.shape
    kd = (width - 1) // 2
    # np.int64(0), not 0: a literal 0 would compile _band_rows a second time, for the type
    # Literal[int](0), and link both copies into every caller (benchmarks/startup.py)
    _band_rows(rows, x, out, np.int64(0), min(kd, n))
    for i in range(kd, n - kd):
        acc = 0.0
        for k in range(width):
            acc += rows[i, k] * x[i + k - kd]
        out[i] = acc
    _band_rows(rows, x, out, max(kd, n - kd), n)


@njit(cache=True, fastmath={"reassoc", "contract"})
def mass_product(op: LinearOperator, x: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """out = M x: the zero-free rows in their run (two rows per pass), the full band elsewhere
    (all of it through :func:`band_matvec` when the run is empty)."""
    n = x.size
    lo, hi = op.sparse_rows[0], op.sparse_rows[1]
    if op.ell_values.shape[0] == n:
        values, columns = op.ell_values, op.ell_columns
        w = values.shape[1]
        for row in range(n):
            i = uint64(row)
            acc = 0.0
            for k in range(w):
                acc += values[i, k] * x[uint64(columns[i, k])]
            out[i] = acc
        return
    if hi <= lo:
        band_matvec(op.mass_rows, x, out)
        return
    if op.stencil_rows[1] > op.stencil_rows[0]:
        _stencil_mass_product(op, x, out)
        return
    _band_rows(op.mass_rows, x, out, np.int64(0), lo)  # not 0: see band_matvec
    values, offsets = op.sparse_values, op.sparse_offsets
    e0, e1, e2, e3, e4, e5 = (offsets[0, 0], offsets[0, 1], offsets[0, 2], offsets[0, 3],
                              offsets[0, 4], offsets[0, 5])
    o0, o1, o2, o3, o4, o5 = (offsets[1, 0], offsets[1, 1], offsets[1, 2], offsets[1, 3],
                              offsets[1, 4], offsets[1, 5])
    # direct 2-D indexing (a row view per iteration would cost a reference count) and unsigned
    # indices (no negative-index wraparound test): twice as fast as the plain loop
    for row in range(lo, hi, 2):
        i = uint64(row)
        out[i] = (values[i, 0] * x[uint64(row + e0)] + values[i, 1] * x[uint64(row + e1)]
                  + values[i, 2] * x[uint64(row + e2)] + values[i, 3] * x[uint64(row + e3)]
                  + values[i, 4] * x[uint64(row + e4)] + values[i, 5] * x[uint64(row + e5)])
        j = uint64(row + 1)
        out[j] = (values[j, 0] * x[uint64(row + 1 + o0)] + values[j, 1] * x[uint64(row + 1 + o1)]
                  + values[j, 2] * x[uint64(row + 1 + o2)] + values[j, 3] * x[uint64(row + 1 + o3)]
                  + values[j, 4] * x[uint64(row + 1 + o4)] + values[j, 5] * x[uint64(row + 1 + o5)])
    _band_rows(op.mass_rows, x, out, hi, n)


@njit(cache=True, fastmath={"reassoc", "contract"})
def _stencil_mass_product(op: LinearOperator, x: NDArray[np.float64],
                          out: NDArray[np.float64]) -> None:
    """out = M x by the constant stencils of :class:`LinearOperator` over their run (four rows a
    pass, reading only x and out), the exception rows overwritten, the full band elsewhere."""
    n = x.size
    lo, hi = op.stencil_rows[0], op.stencil_rows[1]
    _band_rows(op.mass_rows, x, out, np.int64(0), lo)  # not 0: see band_matvec
    _stencil_rows(op.stencil_values, x, out, lo, hi)
    _stencil_fixes(op.stencil_fix_rows, op.stencil_fix_values, op.sparse_offsets, x, out)
    _band_rows(op.mass_rows, x, out, hi, n)


@njit(cache=True, fastmath={"reassoc", "contract"})
def _stencil_rows(st: NDArray[np.float64], x: NDArray[np.float64], out: NDArray[np.float64],
                  first: int, last: int) -> None:
    """out[i] = (M x)[i] by the stencils ``st`` for the groups of four rows in [first, last)
    (first at a group's start, see :class:`LinearOperator`)."""
    a0, a1, a2, a3, a4, a5 = st[0, 0], st[0, 1], st[0, 2], st[0, 3], st[0, 4], st[0, 5]
    b0, b1, b2, b3, b4, b5 = st[1, 0], st[1, 1], st[1, 2], st[1, 3], st[1, 4], st[1, 5]
    c0, c1, c2, c3, c4, c5 = st[2, 0], st[2, 1], st[2, 2], st[2, 3], st[2, 4], st[2, 5]
    d0, d1, d2, d3, d4, d5 = st[3, 0], st[3, 1], st[3, 2], st[3, 3], st[3, 4], st[3, 5]
    u1, u2, u3, u4, u5, u6, u7 = (uint64(1), uint64(2), uint64(3), uint64(4), uint64(5),
                                  uint64(6), uint64(7))  # unsigned offsets (see _four_chains_unit)
    # even rows couple at offsets (-4, -3, 0, 1, 4, 5), odd rows at (-5, -4, -1, 0, 3, 4)
    for row in range(first, last, 4):
        i = uint64(row)
        out[i] = (a0 * x[i - u4] + a1 * x[i - u3] + a2 * x[i] + a3 * x[i + u1] + a4 * x[i + u4]
                  + a5 * x[i + u5])
        out[i + u1] = (b0 * x[i - u4] + b1 * x[i - u3] + b2 * x[i] + b3 * x[i + u1]
                       + b4 * x[i + u4] + b5 * x[i + u5])
        out[i + u2] = (c0 * x[i - u2] + c1 * x[i - u1] + c2 * x[i + u2] + c3 * x[i + u3]
                       + c4 * x[i + u6] + c5 * x[i + u7])
        out[i + u3] = (d0 * x[i - u2] + d1 * x[i - u1] + d2 * x[i + u2] + d3 * x[i + u3]
                       + d4 * x[i + u6] + d5 * x[i + u7])


@njit(cache=True, fastmath={"reassoc", "contract"})
def _stencil_fixes(rows: NDArray[np.int64], values: NDArray[np.float64],
                   offsets: NDArray[np.int64], x: NDArray[np.float64],
                   out: NDArray[np.float64]) -> None:
    """out[r] = (M x)[r] for the exception rows r of the stencil run (their own values)."""
    for m in range(rows.size):
        r = rows[m]
        acc = 0.0
        o = offsets[r % 2]
        for k in range(6):
            acc += values[m, k] * x[r + o[k]]
        out[r] = acc


@njit(cache=True)
def cholesky_solve_inplace(op: LinearOperator, b: NDArray[np.float64]) -> None:
    """Overwrite b with S⁻¹ b (forward then backward sweep of the scaled factor)."""
    if op.part_start.size == CHAINS:
        _partitioned_solve(op, b)
        return
    fwd, bwd, inv = op.forward, op.backward, op.inv_diag
    n, kd1 = fwd.shape
    kd = kd1 - 1
    if kd == 5 and n > 10:
        _solve_kd5(fwd, bwd, inv, b)
        return
    for i in range(n):
        s = b[i] * inv[i]
        for k in range(min(kd, i), 0, -1):  # newest term last: shortest dependency chain
            s -= fwd[i, k] * b[i - k]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i] * inv[i]
        for k in range(min(kd, n - 1 - i), 0, -1):
            s -= bwd[i, k] * b[i + k]
        b[i] = s


@njit(cache=True, fastmath={"contract"})
def _solve_kd5(fwd: NDArray[np.float64], bwd: NDArray[np.float64], inv: NDArray[np.float64],
               b: NDArray[np.float64]) -> None:
    """The sweeps of :func:`cholesky_solve_inplace` unrolled for half-bandwidth 5 (the catenary).

    The sweep is latency-bound, not flop-bound: the last five results stay in registers (read
    back from memory they would add a store-to-load forwarding delay to every row) and the
    older terms are summed apart, so one multiply-add per row waits for the previous row.
    """
    n = b.size
    for i in range(5):
        s = b[i] * inv[i]
        for k in range(i, 0, -1):
            s -= fwd[i, k] * b[i - k]
        b[i] = s
    x1, x2, x3, x4, x5 = b[4], b[3], b[2], b[1], b[0]
    for row in range(5, n):
        r = uint64(row)  # unsigned: no negative-index wraparound test on the chain
        x = (b[r] * inv[r] - fwd[r, 5] * x5 - fwd[r, 4] * x4) - (
            fwd[r, 3] * x3 + fwd[r, 2] * x2) - fwd[r, 1] * x1
        b[r] = x
        x5, x4, x3, x2, x1 = x4, x3, x2, x1, x
    for i in range(n - 1, n - 6, -1):
        s = b[i] * inv[i]
        for k in range(n - 1 - i, 0, -1):
            s -= bwd[i, k] * b[i + k]
        b[i] = s
    x1, x2, x3, x4, x5 = b[n - 5], b[n - 4], b[n - 3], b[n - 2], b[n - 1]
    for row in range(n - 6, -1, -1):
        r = uint64(row)
        x = (b[r] * inv[r] - bwd[r, 5] * x5 - bwd[r, 4] * x4) - (
            bwd[r, 3] * x3 + bwd[r, 2] * x2) - bwd[r, 1] * x1
        b[r] = x
        x5, x4, x3, x2, x1 = x4, x3, x2, x1, x


@njit(cache=True, inline="always")
def _chain_row_forward(fwd, inv, b, r, t):
    s = b[r] * inv[r]
    for k in range(min(5, t), 0, -1):
        s -= fwd[r, k] * b[r - k]
    b[r] = s


@njit(cache=True, inline="always")
def _chain_row_backward(bwd, inv, b, r, t):
    s = b[r] * inv[r]
    for k in range(min(5, t), 0, -1):
        s -= bwd[r, k] * b[r + k]
    b[r] = s


@njit(cache=True, fastmath={"contract"})
def _four_chains(fwd: NDArray[np.float64], bwd: NDArray[np.float64], inv: NDArray[np.float64],
                 starts: NDArray[np.int64], lengths: NDArray[np.int64],
                 b: NDArray[np.float64]) -> None:
    """Forward and backward sweeps of four independent parts (half-bandwidth 5) in lockstep.

    Each chain keeps its last five results in registers (reading them back from memory puts a
    store-to-load forwarding delay on the dependency chain) and indexes with unsigned integers
    (no negative-index wraparound test); the four chains are independent, so their
    multiply-adds overlap and the sweep becomes bound by loads rather than by latency. The
    parts' common length runs in lockstep, the longer parts' extra rows before (backward) or
    after (forward) it.
    """
    m = lengths.min()
    s0, s1, s2, s3 = starts[0], starts[1], starts[2], starts[3]
    for j in range(4):
        for t in range(5):
            _chain_row_forward(fwd, inv, b, starts[j] + t, t)
    p1, p2, p3, p4, p5 = b[s0 + 4], b[s0 + 3], b[s0 + 2], b[s0 + 1], b[s0]
    q1, q2, q3, q4, q5 = b[s1 + 4], b[s1 + 3], b[s1 + 2], b[s1 + 1], b[s1]
    r1, r2, r3, r4, r5 = b[s2 + 4], b[s2 + 3], b[s2 + 2], b[s2 + 1], b[s2]
    w1, w2, w3, w4, w5 = b[s3 + 4], b[s3 + 3], b[s3 + 2], b[s3 + 1], b[s3]
    for t in range(5, m):
        i = uint64(s0 + t)
        x = (b[i] * inv[i] - fwd[i, 5] * p5 - fwd[i, 4] * p4) - (
            fwd[i, 3] * p3 + fwd[i, 2] * p2) - fwd[i, 1] * p1
        b[i] = x
        p5, p4, p3, p2, p1 = p4, p3, p2, p1, x
        i = uint64(s1 + t)
        x = (b[i] * inv[i] - fwd[i, 5] * q5 - fwd[i, 4] * q4) - (
            fwd[i, 3] * q3 + fwd[i, 2] * q2) - fwd[i, 1] * q1
        b[i] = x
        q5, q4, q3, q2, q1 = q4, q3, q2, q1, x
        i = uint64(s2 + t)
        x = (b[i] * inv[i] - fwd[i, 5] * r5 - fwd[i, 4] * r4) - (
            fwd[i, 3] * r3 + fwd[i, 2] * r2) - fwd[i, 1] * r1
        b[i] = x
        r5, r4, r3, r2, r1 = r4, r3, r2, r1, x
        i = uint64(s3 + t)
        x = (b[i] * inv[i] - fwd[i, 5] * w5 - fwd[i, 4] * w4) - (
            fwd[i, 3] * w3 + fwd[i, 2] * w2) - fwd[i, 1] * w1
        b[i] = x
        w5, w4, w3, w2, w1 = w4, w3, w2, w1, x
    for j in range(4):
        for t in range(m, lengths[j]):
            _chain_row_forward(fwd, inv, b, starts[j] + t, t)
    # backward: t counts rows from the part's end
    for j in range(4):
        last = starts[j] + lengths[j] - 1
        for t in range(5 + lengths[j] - m):
            _chain_row_backward(bwd, inv, b, last - t, t)
    e0, e1, e2, e3 = s0 + m - 6, s1 + m - 6, s2 + m - 6, s3 + m - 6
    p1, p2, p3, p4, p5 = b[e0 + 1], b[e0 + 2], b[e0 + 3], b[e0 + 4], b[e0 + 5]
    q1, q2, q3, q4, q5 = b[e1 + 1], b[e1 + 2], b[e1 + 3], b[e1 + 4], b[e1 + 5]
    r1, r2, r3, r4, r5 = b[e2 + 1], b[e2 + 2], b[e2 + 3], b[e2 + 4], b[e2 + 5]
    w1, w2, w3, w4, w5 = b[e3 + 1], b[e3 + 2], b[e3 + 3], b[e3 + 4], b[e3 + 5]
    for u in range(m - 5):
        i = uint64(e0 - u)
        x = (b[i] * inv[i] - bwd[i, 5] * p5 - bwd[i, 4] * p4) - (
            bwd[i, 3] * p3 + bwd[i, 2] * p2) - bwd[i, 1] * p1
        b[i] = x
        p5, p4, p3, p2, p1 = p4, p3, p2, p1, x
        i = uint64(e1 - u)
        x = (b[i] * inv[i] - bwd[i, 5] * q5 - bwd[i, 4] * q4) - (
            bwd[i, 3] * q3 + bwd[i, 2] * q2) - bwd[i, 1] * q1
        b[i] = x
        q5, q4, q3, q2, q1 = q4, q3, q2, q1, x
        i = uint64(e2 - u)
        x = (b[i] * inv[i] - bwd[i, 5] * r5 - bwd[i, 4] * r4) - (
            bwd[i, 3] * r3 + bwd[i, 2] * r2) - bwd[i, 1] * r1
        b[i] = x
        r5, r4, r3, r2, r1 = r4, r3, r2, r1, x
        i = uint64(e3 - u)
        x = (b[i] * inv[i] - bwd[i, 5] * w5 - bwd[i, 4] * w4) - (
            bwd[i, 3] * w3 + bwd[i, 2] * w2) - bwd[i, 1] * w1
        b[i] = x
        w5, w4, w3, w2, w1 = w4, w3, w2, w1, x


@njit(cache=True, inline="always")
def _unit_row_forward(f, b, r, terms):
    """Row r of the forward sweep U y = b on the one-array factor (``terms`` earlier rows)."""
    s = b[r]
    for k in range(terms, 0, -1):
        s -= f[r - k, k] * b[r - k]
    b[r] = s


@njit(cache=True, inline="always")
def _unit_row_backward(f, b, r, terms):
    """Row r of the backward sweep Uᵀ x = D⁻¹ y on the one-array factor (``terms`` later rows)."""
    s = b[r] * f[r, 0]
    for k in range(terms, 0, -1):
        s -= f[r, k] * b[r + k]
    b[r] = s


@njit(cache=True, fastmath={"contract"})
def _four_chains_unit(f: NDArray[np.float64], starts: NDArray[np.int64],
                      lengths: NDArray[np.int64], b: NDArray[np.float64]) -> None:
    """:func:`_four_chains` on the one-array factor ``f`` (``LinearOperator.chain_factor``):
    forward U y = b reading f down its diagonals (``f[i - k, k]``), backward
    Uᵀ x = D⁻¹ y along its rows; the same register rolling and lockstep."""
    m = lengths.min()
    # unsigned offsets: uint64 - int would be a signed index with a wraparound test per load
    u1, u2, u3, u4, u5 = uint64(1), uint64(2), uint64(3), uint64(4), uint64(5)
    s0, s1, s2, s3 = starts[0], starts[1], starts[2], starts[3]
    for j in range(4):
        for t in range(1, 5):
            _unit_row_forward(f, b, starts[j] + t, t)
    p1, p2, p3, p4, p5 = b[s0 + 4], b[s0 + 3], b[s0 + 2], b[s0 + 1], b[s0]
    q1, q2, q3, q4, q5 = b[s1 + 4], b[s1 + 3], b[s1 + 2], b[s1 + 1], b[s1]
    r1, r2, r3, r4, r5 = b[s2 + 4], b[s2 + 3], b[s2 + 2], b[s2 + 1], b[s2]
    w1, w2, w3, w4, w5 = b[s3 + 4], b[s3 + 3], b[s3 + 2], b[s3 + 1], b[s3]
    for t in range(5, m):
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
    for j in range(4):
        for t in range(m, lengths[j]):
            _unit_row_forward(f, b, starts[j] + t, 5)
    # backward: t counts rows from the part's end
    for j in range(4):
        last = starts[j] + lengths[j] - 1
        for t in range(5 + lengths[j] - m):
            _unit_row_backward(f, b, last - t, min(5, t))
    e0, e1, e2, e3 = s0 + m - 6, s1 + m - 6, s2 + m - 6, s3 + m - 6
    p1, p2, p3, p4, p5 = b[e0 + 1], b[e0 + 2], b[e0 + 3], b[e0 + 4], b[e0 + 5]
    q1, q2, q3, q4, q5 = b[e1 + 1], b[e1 + 2], b[e1 + 3], b[e1 + 4], b[e1 + 5]
    r1, r2, r3, r4, r5 = b[e2 + 1], b[e2 + 2], b[e2 + 3], b[e2 + 4], b[e2 + 5]
    w1, w2, w3, w4, w5 = b[e3 + 1], b[e3 + 2], b[e3 + 3], b[e3 + 4], b[e3 + 5]
    for u in range(m - 5):
        i = uint64(e0 - u)
        x = (b[i] * f[i, 0] - f[i, 5] * p5 - f[i, 4] * p4) - (
            f[i, 3] * p3 + f[i, 2] * p2) - f[i, 1] * p1
        b[i] = x
        p5, p4, p3, p2, p1 = p4, p3, p2, p1, x
        i = uint64(e1 - u)
        x = (b[i] * f[i, 0] - f[i, 5] * q5 - f[i, 4] * q4) - (
            f[i, 3] * q3 + f[i, 2] * q2) - f[i, 1] * q1
        b[i] = x
        q5, q4, q3, q2, q1 = q4, q3, q2, q1, x
        i = uint64(e2 - u)
        x = (b[i] * f[i, 0] - f[i, 5] * r5 - f[i, 4] * r4) - (
            f[i, 3] * r3 + f[i, 2] * r2) - f[i, 1] * r1
        b[i] = x
        r5, r4, r3, r2, r1 = r4, r3, r2, r1, x
        i = uint64(e3 - u)
        x = (b[i] * f[i, 0] - f[i, 5] * w5 - f[i, 4] * w4) - (
            f[i, 3] * w3 + f[i, 2] * w2) - f[i, 1] * w1
        b[i] = x
        w5, w4, w3, w2, w1 = w4, w3, w2, w1, x


@njit(cache=True, fastmath={"contract"})
def _four_chains_lanes(f: NDArray[np.float64], f4: NDArray[np.float64], b4: NDArray[np.float64],
                       starts: NDArray[np.int64], lengths: NDArray[np.int64],
                       b: NDArray[np.float64]) -> None:
    """:func:`_four_chains_unit` with the four chains in the lanes of one SIMD register.

    ``f4`` is ``f``'s rows of the parts' common length interleaved chain-fastest
    (``LinearOperator.chain_lanes``), so the four chains' factor entries of a row are one 4-wide
    load, and ``b4`` (``chain_lanes_work``) holds the forward sweep's result interleaved the same
    way: the forward sweep gathers b's four rows into a vector and stores the result
    contiguously, the backward sweep loads it and scatters its result back to b. Per four rows:
    one vector multiply and five multiply-adds instead of 20 scalar ones, and the rolling five
    results stay in five vector registers. The first rows, the longer parts' extra rows and the
    backward sweep's last rows are the scalar rows of :func:`_four_chains_unit`; every lane
    computes the same expression in the same order, so the result is bit-identical.
    """
    m = lengths.min()
    s0, s1, s2, s3 = uint64(starts[0]), uint64(starts[1]), uint64(starts[2]), uint64(starts[3])
    w = uint64(4)  # lanes: b4 row stride
    rw = uint64(24)  # f4 row stride (kd + 1 = 6 entries of four lanes)
    for j in range(4):  # forward: the first rows (fewer than five earlier terms), scalar
        for t in range(1, 5):
            _unit_row_forward(f, b, starts[j] + t, t)
    p5 = gather4(b, s0, s1, s2, s3)
    p4 = gather4(b, s0 + 1, s1 + 1, s2 + 1, s3 + 1)
    p3 = gather4(b, s0 + 2, s1 + 2, s2 + 2, s3 + 2)
    p2 = gather4(b, s0 + 3, s1 + 3, s2 + 3, s3 + 3)
    p1 = gather4(b, s0 + 4, s1 + 4, s2 + 4, s3 + 4)
    store4(b4, 0, p5)
    store4(b4, 4, p4)
    store4(b4, 8, p3)
    store4(b4, 12, p2)
    store4(b4, 16, p1)
    for row in range(5, m):  # y[t] = b[t] - sum_k f4[t - k, k] y[t - k]
        q = uint64(row)
        i = q * rw  # f4[q - k, k, 0] is at i - k * rw + k * w
        x = row_forward(gather4(b, s0 + q, s1 + q, s2 + q, s3 + q),
                        load4(f4, i - uint64(100)), p5, load4(f4, i - uint64(80)), p4,
                        load4(f4, i - uint64(60)), p3, load4(f4, i - uint64(40)), p2,
                        load4(f4, i - uint64(20)), p1)
        store4(b4, q * w, x)
        p5, p4, p3, p2, p1 = p4, p3, p2, p1, x
    for t in range(m - 5, m):  # the rows the scalar rows below read
        for c in range(4):
            b[starts[c] + t] = b4[t, c]
    for j in range(4):
        for t in range(m, lengths[j]):
            _unit_row_forward(f, b, starts[j] + t, 5)
    # backward: the longer parts' extra rows and the last five of the common length, scalar
    for j in range(4):
        last = starts[j] + lengths[j] - 1
        for t in range(5 + lengths[j] - m):
            _unit_row_backward(f, b, last - t, min(5, t))
    e = uint64(m - 6)
    p1 = gather4(b, s0 + e + 1, s1 + e + 1, s2 + e + 1, s3 + e + 1)
    p2 = gather4(b, s0 + e + 2, s1 + e + 2, s2 + e + 2, s3 + e + 2)
    p3 = gather4(b, s0 + e + 3, s1 + e + 3, s2 + e + 3, s3 + e + 3)
    p4 = gather4(b, s0 + e + 4, s1 + e + 4, s2 + e + 4, s3 + e + 4)
    p5 = gather4(b, s0 + e + 5, s1 + e + 5, s2 + e + 5, s3 + e + 5)
    for u in range(m - 5):  # x[t] = y[t] f4[t, 0] - sum_k f4[t, k] x[t + k]
        q = e - uint64(u)
        i = q * rw
        x = row_backward(load4(b4, q * w), load4(f4, i), load4(f4, i + uint64(20)), p5,
                         load4(f4, i + uint64(16)), p4, load4(f4, i + uint64(12)), p3,
                         load4(f4, i + uint64(8)), p2, load4(f4, i + uint64(4)), p1)
        scatter4(b, s0 + q, s1 + q, s2 + q, s3 + q, x)
        p5, p4, p3, p2, p1 = p4, p3, p2, p1, x


@njit(cache=True, fastmath={"contract"})
def _four_chains_any_kd(fwd: NDArray[np.float64], bwd: NDArray[np.float64],
                        inv: NDArray[np.float64], starts: NDArray[np.int64],
                        lengths: NDArray[np.int64], b: NDArray[np.float64]) -> None:
    """:func:`_four_chains` for any half-bandwidth (twin or stitch wires): the four parts'
    rows interleaved, without the register rolling of the kd = 5 version."""
    kd = fwd.shape[1] - 1
    m = lengths.min()
    for t in range(m):
        for j in range(4):
            r = uint64(starts[j] + t)
            s = b[r] * inv[r]
            for k in range(min(kd, t), 0, -1):
                s -= fwd[r, k] * b[r - uint64(k)]
            b[r] = s
    for j in range(4):
        for t in range(m, lengths[j]):
            _chain_row_forward_kd(fwd, inv, b, starts[j] + t, t, kd)
    for j in range(4):  # backward: t counts rows from the part's end
        last = starts[j] + lengths[j] - 1
        for t in range(lengths[j] - m):
            _chain_row_backward_kd(bwd, inv, b, last - t, t, kd)
    for t in range(m):
        for j in range(4):
            u = lengths[j] - m + t
            r = uint64(starts[j] + lengths[j] - 1 - u)
            s = b[r] * inv[r]
            for k in range(min(kd, u), 0, -1):
                s -= bwd[r, k] * b[r + uint64(k)]
            b[r] = s


@njit(cache=True, inline="always")
def _chain_row_forward_kd(fwd, inv, b, r, t, kd):
    s = b[r] * inv[r]
    for k in range(min(kd, t), 0, -1):
        s -= fwd[r, k] * b[r - k]
    b[r] = s


@njit(cache=True, inline="always")
def _chain_row_backward_kd(bwd, inv, b, r, t, kd):
    s = b[r] * inv[r]
    for k in range(min(kd, t), 0, -1):
        s -= bwd[r, k] * b[r + k]
    b[r] = s


@njit(cache=True)
def _partitioned_solve(op: LinearOperator, b: NDArray[np.float64]) -> None:
    """b = S⁻¹ b by the partitioned factor (see :mod:`pantocat.fem.partitioned`)."""
    starts, lengths = op.part_start, op.part_length
    kd = op.coupling_left.shape[1]
    if op.chain_lanes.shape[0] > 0:
        _four_chains_lanes(op.chain_factor, op.chain_lanes, op.chain_lanes_work, starts,
                           lengths, b)
    elif op.chain_factor.shape[0] > 0:
        _four_chains_unit(op.chain_factor, starts, lengths, b)
    elif kd == 5:
        _four_chains(op.chain_forward, op.chain_backward, op.chain_inv_diag, starts, lengths, b)
    else:
        _four_chains_any_kd(op.chain_forward, op.chain_backward, op.chain_inv_diag, starts,
                            lengths, b)
    _separators_and_spikes(op, b)


@njit(cache=True)
def _separators_and_spikes(op: LinearOperator, b: NDArray[np.float64]) -> None:
    """The rest of :func:`_partitioned_solve` after the parts' sweeps: the separator rows
    x_s = (S_ss - Σ E_jᵀ A_j⁻¹ E_j)⁻¹ (r_s - Σ E_jᵀ y_j), then x_j = y_j - W_j x_s."""
    starts, lengths = op.part_start, op.part_length
    kd = op.coupling_left.shape[1]
    n_sep = starts.size - 1
    g = op.separator_work
    for j in range(n_sep):
        end = starts[j] + lengths[j]
        nxt = starts[j + 1]
        for r in range(kd):
            acc = b[end + r]
            for c in range(kd):
                acc -= op.coupling_left[j, r, c] * b[end - kd + c]
                acc -= op.coupling_right[j, r, c] * b[nxt + c]
            g[j * kd + r] = acc
    inv = op.separator_inverse
    for j in range(n_sep):
        end = starts[j] + lengths[j]
        for r in range(kd):
            acc = 0.0
            row = j * kd + r
            for c in range(n_sep * kd):
                acc += inv[row, c] * g[c]
            b[end + r] = acc
    meta, values = op.spike_meta, op.spike_values
    for j in range(starts.size):
        if j > 0:  # columns of the separator before part j, from the part's first row
            ptr, rows = meta[j, 0], meta[j, 1]
            sep = starts[j] - kd
            for i in range(rows):
                acc = 0.0
                for c in range(kd):
                    acc += values[ptr + i * kd + c] * b[sep + c]
                b[starts[j] + i] -= acc
        if j < n_sep:  # columns of the separator after part j, ending at the part's last row
            ptr, rows = meta[j, 2], meta[j, 3]
            sep = starts[j] + lengths[j]
            first = sep - rows
            for i in range(rows):
                acc = 0.0
                for c in range(kd):
                    acc += values[ptr + i * kd + c] * b[sep + c]
                b[first + i] -= acc


@njit(cache=True)
def truncated_solve(op: LinearOperator, source: NDArray[np.float64], first: int, last: int,
                    tol: float, out: NDArray[np.float64]) -> tuple[int, int]:
    """out = S⁻¹ s for s nonzero only on [first, last], truncated where it has decayed.

    ``out`` must be zero on entry. The forward sweep stops after kd + 1 consecutive entries below
    ``tol`` times the running peak, the backward sweep likewise below ``first``. Returns the
    window [lo, hi) outside which out is zero.
    """
    fwd, bwd, inv = op.forward, op.backward, op.inv_diag
    n, kd1 = fwd.shape
    kd = kd1 - 1
    peak = 0.0
    small = 0
    hi = n
    for i in range(first, n):
        s = source[i] * inv[i] if i <= last else 0.0
        kmax = min(kd, i - first)
        for k in range(kmax, 0, -1):
            s -= fwd[i, k] * out[i - k]
        out[i] = s
        mag = abs(s)
        if mag > peak:
            peak = mag
        if i > last and mag <= tol * peak:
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
        s = out[i] * inv[i]
        kmax = min(kd, hi - 1 - i)
        for k in range(kmax, 0, -1):
            s -= bwd[i, k] * out[i + k]
        out[i] = s
        mag = abs(s)
        if mag > peak:
            peak = mag
        if i < first and mag <= tol * peak:
            small += 1
            if small > kd:
                lo = i
                break
        else:
            small = 0
    return lo, hi


@njit(cache=True)
def dropper_columns(op: LinearOperator, mw_dof: NDArray[np.int64], cw_dof: NDArray[np.int64],
                    tol: float) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """Windowed columns S⁻¹ (e_mw - e_cw) of every dropper (see :class:`DropperOps`)."""
    n = op.inv_diag.size
    n_d = mw_dof.size
    work = np.zeros(n)
    source = np.zeros(n)
    starts = np.zeros(n_d, dtype=np.int64)
    ptr = np.zeros(n_d + 1, dtype=np.int64)
    chunks = []
    for d in range(n_d):
        first = n
        last = -1
        if mw_dof[d] >= 0:
            source[mw_dof[d]] += 1.0
            first = min(first, mw_dof[d])
            last = max(last, mw_dof[d])
        if cw_dof[d] >= 0:
            source[cw_dof[d]] -= 1.0
            first = min(first, cw_dof[d])
            last = max(last, cw_dof[d])
        if last < 0:
            chunks.append(np.zeros(0))
            ptr[d + 1] = ptr[d]
            continue
        lo, hi = truncated_solve(op, source, first, last, tol, work)
        chunks.append(work[lo:hi].copy())
        starts[d] = lo
        ptr[d + 1] = ptr[d] + hi - lo
        work[lo:hi] = 0.0
        source[first:last + 1] = 0.0
    values = np.empty(ptr[n_d])
    for d in range(n_d):
        # element by element, not values[a:b] = chunk: an array assigned to a slice compiles
        # Numba's shape-mismatch error message (string formatting): some twenty functions, a few
        # per cent of the first run's compilation (benchmarks/startup.py)
        chunk = chunks[d]
        start = ptr[d]
        for i in range(chunk.size):
            values[start + i] = chunk[i]
    return starts, ptr, values


# --------------------------------------------------------------------------------------------
# Contact geometry
# --------------------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _hermite(xi: float, length: float, out: NDArray[np.float64]) -> None:
    xi2 = xi * xi
    xi3 = xi2 * xi
    out[0] = 1.0 - 3.0 * xi2 + 2.0 * xi3
    out[1] = length * (xi - 2.0 * xi2 + xi3)
    out[2] = 3.0 * xi2 - 2.0 * xi3
    out[3] = length * (xi3 - xi2)


@njit(cache=True)
def _element_of(node_x: NDArray[np.float64], x: float, guess: int) -> int:
    e = max(0, min(guess, node_x.size - 2))
    while e < node_x.size - 2 and x > node_x[e + 1]:
        e += 1
    while e > 0 and x < node_x[e]:
        e -= 1
    return e


@njit(cache=True, inline="always")
def _element_dofs(line: ContactLine, wire: int, e: int, dofs: NDArray[np.int64]) -> None:
    dofs[0] = line.cw_dof[wire, e, 0]
    dofs[1] = line.cw_dof[wire, e, 1]
    dofs[2] = line.cw_dof[wire, e + 1, 0]
    dofs[3] = line.cw_dof[wire, e + 1, 1]


@njit(cache=True)
def _node_slot(op: LinearOperator, line: ContactLine, work: Workspace, wire: int, node: int,
               needed: NDArray[np.int64], counters: NDArray[np.int64]) -> int:
    """Slot of the cache holding S⁻¹ e for the w and theta DOFs of ``node`` of contact wire
    ``wire`` (computed if needed).

    Slots are keyed by ``wire * n_nodes + node``. A new column replaces one whose key is not in
    ``needed`` (the keys the contact points use now, -1 for none): with two slots per point one
    always exists.
    """
    n_slots = work.node_of_slot.size
    key = wire * line.node_x.size + node
    for s in range(n_slots):
        if work.node_of_slot[s] == key:
            return s
    slot = 0
    for s in range(n_slots):
        held = work.node_of_slot[s]
        in_use = False
        if held >= 0:
            for i in range(needed.size):
                if needed[i] == held:
                    in_use = True
                    break
        if not in_use:
            slot = s
            break
    tol = line.column_tolerance
    for c in range(2):
        lo = work.node_win[slot, c, 0]
        hi = work.node_win[slot, c, 1]
        col = work.node_cols[slot, c]
        col[lo:hi] = 0.0
        dof = line.cw_dof[wire, node, c]
        if dof < 0:
            work.node_win[slot, c, 0] = 0
            work.node_win[slot, c, 1] = 0
            continue
        work.source[dof] = 1.0
        lo, hi = truncated_solve(op, work.source, dof, dof, tol, col)
        work.source[dof] = 0.0
        work.node_win[slot, c, 0] = lo
        work.node_win[slot, c, 1] = hi
        counters[C_COLUMNS] += 1
    work.node_of_slot[slot] = key
    return slot


# The lookups below take plain arrays, not the NamedTuples: passing a tuple of arrays to a
# function costs reference counting on every array, which made these hot lookups 6x slower.


@njit(cache=True, inline="always")
def _col_at(node_cols: NDArray[np.float64], node_win: NDArray[np.int64], slot: int, c: int,
            dof: int) -> float:
    if dof < node_win[slot, c, 0] or dof >= node_win[slot, c, 1]:
        return 0.0
    return node_cols[slot, c, dof]


@njit(cache=True, inline="always")
def _dropper_at(col_start: NDArray[np.int64], col_ptr: NDArray[np.int64],
                col_val: NDArray[np.float64], e: int, dof: int) -> float:
    if dof < 0:
        return 0.0
    i = dof - col_start[e]
    if i < 0 or i >= col_ptr[e + 1] - col_ptr[e]:
        return 0.0
    return col_val[col_ptr[e] + i]


@njit(cache=True, inline="always")
def _point_on_dropper(shape: NDArray[np.float64], dofs: NDArray[np.int64], c: int,
                      col_start: NDArray[np.int64], col_ptr: NDArray[np.int64],
                      col_val: NDArray[np.float64], e: int) -> float:
    """N_c · S⁻¹ g_e: contact point c's displacement per unit force of slack dropper e."""
    nw = 0.0
    for j in range(4):
        nw += shape[c, j] * _dropper_at(col_start, col_ptr, col_val, e, dofs[c, j])
    return nw


@njit(cache=True, inline="always")
def _dropper_on_dropper(col_start: NDArray[np.int64], col_ptr: NDArray[np.int64],
                        col_val: NDArray[np.float64], e: int, mw: int, cw: int) -> float:
    """g_d · S⁻¹ g_e: the stretch of the dropper (mw, cw) per unit force of slack dropper e."""
    return (_dropper_at(col_start, col_ptr, col_val, e, mw)
            - _dropper_at(col_start, col_ptr, col_val, e, cw))


# --------------------------------------------------------------------------------------------
# Dropper force law (SIA eq 15-16)
# --------------------------------------------------------------------------------------------
# The one place the law is written: the time loop's stages and the recorder call these. The
# NumPy twin (_reference.py) keeps its own plain copy on purpose, as the independent reference
# the kernel is tested against; the static solver (statics.equilibrium) has no damping and its
# own copy.


@njit(cache=True, inline="always")
def dropper_stretch_stiffness(stiffness: float, ck: float, a1: float) -> float:
    """Change of a dropper's tension per unit stretch [N/m] when the stretch rate follows the
    stretch as ``rate = a1 stretch - history`` (see :func:`dropper_tension`): k (1 + ck a1)."""
    return stiffness * (1.0 + ck * a1)


@njit(cache=True, inline="always")
def dropper_tension(preload: float, stiffness: float, ck: float, stretch: float, a1: float,
                    history: float) -> float:
    """Tension [N] of a dropper that does not push: T = T0 + k s + ck k s' (SIA eq 15).

    s = u_mw - u_cw [m] is the stretch, s' [m/s] its rate, T0 [N] the static tension, k [N/m]
    the stiffness and ck [s] the stiffness-proportional Rayleigh coefficient (the dropper's
    share of the damping ck K). The rate is passed as ``s' = a1 s - history``: in the time loop
    Newmark's velocity of the still unknown stretch of step n + 1 (a1 = gamma / (beta dt),
    history = g · (a1 u[n] + a4 v[n] + a5 a[n])), so that the tension is known before the step
    is solved; a1 = 0 and history = -s' for a known state.
    """
    return (preload + dropper_stretch_stiffness(stiffness, ck, a1) * stretch
            - ck * stiffness * history)


@njit(cache=True, inline="always")
def dropper_slack(tension: float) -> bool:
    """A dropper is slack when its total (elastic + viscous) tension would push (SIA eq 15):
    the force law :func:`dropper_force` is then continuous, so a consistent active set exists."""
    return tension < 0.0


@njit(cache=True, inline="always")
def slack_correction(tension: float, ratio: float) -> float:
    """Correction force c_d = (1 - r) T [N] of a slack dropper, r its compression stiffness
    ratio: the dropper pulls with T - c_d = r T (SIA eq 16)."""
    return (1.0 - ratio) * tension


@njit(cache=True, inline="always")
def dropper_force(tension: float, ratio: float) -> float:
    """Force [N] of a dropper of tension T: T, or r T when slack (SIA eq 15-16)."""
    return ratio * tension if dropper_slack(tension) else tension


# --------------------------------------------------------------------------------------------
# Time loop
# --------------------------------------------------------------------------------------------


@njit(cache=True)
def _solve_small(a: NDArray[np.float64], b: NDArray[np.float64], m: int) -> None:
    """Gaussian elimination with partial pivoting on the leading m x m block; b is overwritten."""
    for col in range(m):
        piv = col
        best = abs(a[col, col])
        for r in range(col + 1, m):
            if abs(a[r, col]) > best:
                best = abs(a[r, col])
                piv = r
        if piv != col:
            for c in range(m):
                tmp = a[col, c]
                a[col, c] = a[piv, c]
                a[piv, c] = tmp
            tmp = b[col]
            b[col] = b[piv]
            b[piv] = tmp
        inv = 1.0 / a[col, col]
        for r in range(col + 1, m):
            factor = a[r, col] * inv
            if factor != 0.0:
                for c in range(col, m):
                    a[r, c] -= factor * a[col, c]
                b[r] -= factor * b[col]
    for r in range(m - 1, -1, -1):
        s = b[r]
        for c in range(r + 1, m):
            s -= a[r, c] * b[c]
        b[r] = s / a[r, r]


@njit(cache=True, inline="always")
def _y_over_q(u: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64], i: int,
              y_u: float, y_v: float, y_a: float, inv_q: float) -> float:
    """y / q of the predictor at DOF i, y = y_u u + y_v v + y_a a (see the module docstring)."""
    return (y_u * u[i] + y_v * v[i] + y_a * a[i]) * inv_q


class Scheme(NamedTuple):
    """The time step's scalars, derived once per :func:`run_steps` call from
    ``LinearOperator.coef`` (HHT/Newmark coefficients a0..a5 [1/s², 1/s, 1/s, -, -, s], alpha,
    gamma, dt [s]; Rayleigh coefficients cm [1/s], ck [s]; S = p M + q K)."""

    a0: float
    a1: float
    a2: float
    a3: float
    a4: float
    a5: float
    alpha: float
    beta1: float  # 1 + alpha
    ck: float
    dt: float
    gamma: float
    # x = x_u u + x_v v + x_a a and y = y_u u + y_v v + y_a a (see the module docstring)
    x_u: float
    x_v: float
    x_a: float
    y_u: float
    y_v: float
    y_a: float
    p_over_q: float
    inv_q: float


@njit(cache=True, inline="always")
def _scheme(coef: NDArray[np.float64]) -> Scheme:
    """:class:`Scheme` of the coefficients ``coef`` (indices A0 .. GAMMA)."""
    a0, a1, a2, a3, a4, a5 = coef[A0], coef[A1], coef[A2], coef[A3], coef[A4], coef[A5]
    alpha, cm, ck, p, q = coef[ALPHA], coef[CM], coef[CK], coef[P], coef[Q]
    beta1 = 1.0 + alpha
    return Scheme(a0, a1, a2, a3, a4, a5, alpha, beta1, ck, coef[DT], coef[GAMMA],
                  a0 + beta1 * cm * a1, a2 + beta1 * cm * a4 + alpha * cm, a3 + beta1 * cm * a5,
                  beta1 * ck * a1 + alpha, beta1 * ck * a4 + alpha * ck, beta1 * ck * a5,
                  p / q, 1.0 / q)


@njit(cache=True, inline="always")
def _predictor_term(u: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64],
                    sc: Scheme, z: NDArray[np.float64]) -> None:
    """z = x - (p / q) y of the state (module docstring): M z is the linear predictor's
    right-hand side. Only for the first step; :func:`_catenary_update` fuses it afterwards."""
    for i in range(u.size):
        ui, vi, ai = u[i], v[i], a[i]
        yi = sc.y_u * ui + sc.y_v * vi + sc.y_a * ai
        z[i] = sc.x_u * ui + sc.x_v * vi + sc.x_a * ai - sc.p_over_q * yi


# The stages below take plain arrays, not the NamedTuples: binding a tuple to an inlined
# function's argument increfs every array in it, which cost 6 % per step when the stages took
# (op, state, work, ...) whole. Only the two that call other kernels take op or line.


@njit(cache=True, inline="always")
def _linear_predictor(op: LinearOperator, line: ContactLine, sc: Scheme, z: NDArray[np.float64],
                      rhs: NDArray[np.float64], point_wire: NDArray[np.int64],
                      fcs: NDArray[np.float64], contact_element: NDArray[np.int64],
                      prev_shape: NDArray[np.float64], mw_dof: NDArray[np.int64],
                      cw_dof: NDArray[np.int64], slack_force: NDArray[np.float64],
                      prev_dofs: NDArray[np.int64]) -> None:
    """Free motion of the catenary: rhs = S⁻¹ (M z - alpha F[n]) (SIA eq 21, linear part).

    u_free = y / q + rhs (module docstring) is step n + 1 without its non-linear forces; y / q is
    recomputed from u, v, a where it is read (cheaper than storing it: one stream less per
    step), so u_free is never stored. - alpha F[n]: HHT's share of the contact forces ``fcs``
    and the slack droppers' correction forces ``slack_force`` of step n.
    """
    mass_product(op, z, rhs)
    alpha = sc.alpha
    if alpha != 0.0:
        for c in range(fcs.size):
            if fcs[c] == 0.0:
                continue
            _element_dofs(line, point_wire[c], contact_element[c], prev_dofs)
            for j in range(4):
                if prev_dofs[j] >= 0:
                    rhs[prev_dofs[j]] -= alpha * fcs[c] * prev_shape[c, j]
        for d in range(mw_dof.size):
            c_d = slack_force[d]
            if c_d != 0.0:
                if mw_dof[d] >= 0:
                    rhs[mw_dof[d]] -= alpha * c_d
                if cw_dof[d] >= 0:
                    rhs[cw_dof[d]] += alpha * c_d
    cholesky_solve_inplace(op, rhs)


@njit(cache=True, inline="always")
def _end_dashpots(line: ContactLine, sc: Scheme, u: NDArray[np.float64],
                  v: NDArray[np.float64], a: NDArray[np.float64],
                  rhs: NDArray[np.float64]) -> None:
    """Free motion's share of the implicit end dashpots of a moving window (none elsewhere).

    A dashpot Z e eᵀ adds (1 + alpha) a1 Z to S (built in) and Z w to the right-hand side, w =
    (1 + alpha)(a1 u + a4 v + a5 a) + alpha v of step n; the predictor's y / q = S⁻¹ S y / q
    already carries (1 + alpha) a1 Z y / q of it, so rhs += Z (w - (1 + alpha) a1 y / q) S⁻¹ e.
    """
    for j in range(line.end_dof.size):
        i = line.end_dof[j]
        w = sc.beta1 * (sc.a1 * u[i] + sc.a4 * v[i] + sc.a5 * a[i]) + sc.alpha * v[i]
        y = sc.y_u * u[i] + sc.y_v * v[i] + sc.y_a * a[i]
        g = line.end_impedance[j] * (w - sc.beta1 * sc.a1 * y * sc.inv_q)
        start = line.end_col_start[j]
        ptr0 = line.end_col_ptr[j]
        for m in range(line.end_col_ptr[j + 1] - ptr0):
            rhs[start + m] += g * line.end_col_val[ptr0 + m]


@njit(cache=True, inline="always")
def _pantograph_predictor(panto: PantographOps, sc: Scheme, k: int, row_prev: int,
                          up: NDArray[np.float64], vp: NDArray[np.float64],
                          ap: NDArray[np.float64], fcs: NDArray[np.float64],
                          point_dofs: NDArray[np.int64], weights: NDArray[np.float64],
                          rhs_p: NDArray[np.float64], up_free: NDArray[np.float64]) -> None:
    """Free motion of the pantographs: up_free = S_p⁻¹ (Newmark/HHT right-hand side) [m],
    step n + 1 without its contact forces (SIA eq 21, pantograph side).

    The external force enters as (1 + alpha) F[n+1] - alpha F[n] (the same force when it is
    constant), and HHT's - alpha F[n] includes the contact forces of step n, which pushed the
    pantographs down. ``row_prev``: the contact weights' row of step n.
    """
    n_p = up.size
    n_w = point_dofs.shape[1]
    a0, a1, a2, a3, a4, a5 = sc.a0, sc.a1, sc.a2, sc.a3, sc.a4, sc.a5
    alpha, beta1 = sc.alpha, sc.beta1
    mass, damping, stiffness, force = panto.mass, panto.damping, panto.stiffness, panto.force
    varying_force = force.shape[0] > 1
    force_now = k if varying_force else 0
    force_prev = k - 1 if varying_force else 0
    for i in range(n_p):
        acc = beta1 * force[force_now, i] - alpha * force[force_prev, i]
        for j in range(n_p):
            dterm = a1 * up[j] + a4 * vp[j] + a5 * ap[j]
            acc += mass[i, j] * (a0 * up[j] + a2 * vp[j] + a3 * ap[j])
            acc += beta1 * damping[i, j] * dterm
            acc += alpha * (damping[i, j] * vp[j] + stiffness[i, j] * up[j])
        rhs_p[i] = acc
    if alpha != 0.0:
        for c in range(fcs.size):
            for j in range(n_w):
                dof = point_dofs[c, j]
                if dof >= 0:
                    rhs_p[dof] += alpha * fcs[c] * weights[row_prev, c, j]
    s_inv = panto.s_inv
    for i in range(n_p):
        acc = 0.0
        for j in range(n_p):
            acc += s_inv[i, j] * rhs_p[j]
        up_free[i] = acc


@njit(cache=True, inline="always")
def _contact_geometry(line: ContactLine, sc: Scheme, x_ref: float, row_now: int,
                      offset: NDArray[np.float64], point_wire: NDArray[np.int64],
                      point_dofs: NDArray[np.int64], weights: NDArray[np.float64],
                      contact_element: NDArray[np.int64], u: NDArray[np.float64],
                      v: NDArray[np.float64], a: NDArray[np.float64], rhs: NDArray[np.float64],
                      up_free: NDArray[np.float64], shape: NDArray[np.float64],
                      dofs: NDArray[np.int64], weight: NDArray[np.float64],
                      gap_free: NDArray[np.float64], cached_element: NDArray[np.int64]) -> bool:
    """Where each contact point is and its gap of the free motions (SIA eq 14, 21).

    For point c at ``x_ref + offset[c]`` [m]: its contact-wire element and Hermite shape
    functions N_c, its pantograph weights w_c of this step, and gap_free = h_ref + w_c · up_free
    - z0 - N_c · u_free [m] (positive: the head would be above the wire, so the point presses).
    Returns whether a point entered an element whose influence columns are not at hand
    (:func:`_element_columns`).
    """
    n_w = point_dofs.shape[1]
    y_u, y_v, y_a, inv_q = sc.y_u, sc.y_v, sc.y_a, sc.inv_q
    node_x, cw_static = line.node_x, line.cw_static
    entered = False
    for c in range(offset.size):
        x = x_ref + offset[c]
        wire = point_wire[c]
        e = _element_of(node_x, x, contact_element[c])
        contact_element[c] = e
        length = node_x[e + 1] - node_x[e]
        _hermite((x - node_x[e]) / length, length, shape[c])
        _element_dofs(line, wire, e, dofs[c])
        z0 = (shape[c, 0] * cw_static[wire, e, 0]
              + shape[c, 1] * cw_static[wire, e, 1]
              + shape[c, 2] * cw_static[wire, e + 1, 0]
              + shape[c, 3] * cw_static[wire, e + 1, 1])
        if e != cached_element[c]:
            entered = True
        cw_free = 0.0
        for j in range(4):
            if dofs[c, j] >= 0:
                cw_free += shape[c, j] * (_y_over_q(u, v, a, dofs[c, j], y_u, y_v, y_a, inv_q)
                                          + rhs[dofs[c, j]])
        up_point = 0.0
        for j in range(n_w):
            weight[c, j] = weights[row_now, c, j]
            dof = point_dofs[c, j]
            if dof >= 0:
                up_point += weight[c, j] * up_free[dof]
        gap_free[c] = line.reference_height + up_point - z0 - cw_free
    return entered


@njit(cache=True)
def _element_columns(op: LinearOperator, line: ContactLine, work: Workspace,
                     counters: NDArray[np.int64], point_wire: NDArray[np.int64],
                     contact_element: NDArray[np.int64], cached_element: NDArray[np.int64],
                     needed: NDArray[np.int64], slot_of: NDArray[np.int64],
                     comp_of: NDArray[np.int64], win_lo: NDArray[np.int64],
                     win_hi: NDArray[np.int64]) -> None:
    """Influence columns S⁻¹ e of the two nodes of each point's element, from the cache or
    computed (:func:`_node_slot`), for the points that entered a new element; their slots and
    the window [win_lo, win_hi) of their columns. A call, not inlined: it runs only on the steps
    where a point changes element."""
    n = op.inv_diag.size
    n_nodes = line.node_x.size
    node_win = work.node_win
    for c in range(point_wire.size):
        e = contact_element[c]
        if e == cached_element[c]:
            continue
        wire = point_wire[c]
        needed[2 * c] = wire * n_nodes + e
        needed[2 * c + 1] = wire * n_nodes + e + 1
        slot_left = _node_slot(op, line, work, wire, e, needed, counters)
        slot_right = _node_slot(op, line, work, wire, e + 1, needed, counters)
        slot_of[c, 0] = slot_left
        slot_of[c, 1] = slot_left
        slot_of[c, 2] = slot_right
        slot_of[c, 3] = slot_right
        cached_element[c] = e
        lo_c = n
        hi_c = 0
        for m in range(4):
            lo_c = min(lo_c, node_win[slot_of[c, m], comp_of[m], 0])
            hi_c = max(hi_c, node_win[slot_of[c, m], comp_of[m], 1])
        win_lo[c] = lo_c
        win_hi[c] = hi_c


@njit(cache=True, inline="always")
def _contact_couplings(moving_load: bool, point_dofs: NDArray[np.int64],
                       s_inv: NDArray[np.float64], node_cols: NDArray[np.float64],
                       node_win: NDArray[np.int64], shape: NDArray[np.float64],
                       dofs: NDArray[np.int64], weight: NDArray[np.float64],
                       slot_of: NDArray[np.int64], comp_of: NDArray[np.int64],
                       coupling: NDArray[np.float64]) -> None:
    """Compliance between contact points [m/N]: coupling[c, c'] = w_c S_p⁻¹ w_c'ᵀ (through
    the pantographs, zero between pantographs and under a moving force) + N_c S⁻¹ N_c' (through
    the catenary, zero where the columns' windows do not reach)."""
    n_c = shape.shape[0]
    n_w = point_dofs.shape[1]
    for c in range(n_c):
        for c2 in range(n_c):
            h = 0.0
            if not moving_load:
                for j in range(n_w):
                    dj = point_dofs[c, j]
                    if dj < 0:
                        continue
                    for m in range(n_w):
                        dm = point_dofs[c2, m]
                        if dm >= 0:
                            h += weight[c, j] * weight[c2, m] * s_inv[dj, dm]
            for j in range(4):
                if dofs[c, j] < 0:
                    continue
                for m in range(4):
                    h += shape[c, j] * shape[c2, m] * _col_at(
                        node_cols, node_win, slot_of[c2, m], comp_of[m], dofs[c, j])
            coupling[c, c2] = h


@njit(cache=True, inline="always")
def _dropper_couplings(drop: DropperOps, sc: Scheme, u: NDArray[np.float64],
                       v: NDArray[np.float64], a: NDArray[np.float64], rhs: NDArray[np.float64],
                       node_cols: NDArray[np.float64], node_win: NDArray[np.int64],
                       shape: NDArray[np.float64], slot_of: NDArray[np.int64],
                       comp_of: NDArray[np.int64], win_lo: NDArray[np.int64],
                       win_hi: NDArray[np.int64], t_corr: NDArray[np.float64],
                       g_wc: NDArray[np.float64]) -> None:
    """Every dropper's tension of the free motion, t_corr [N] (:func:`dropper_tension`), and
    its stretch per unit contact force, g_wc[d, c] = g_d · S⁻¹ N_c [m/N] (zero for droppers
    outside the point's column window). Only when droppers can slacken."""
    n = u.size
    n_c = shape.shape[0]
    a1, a4, a5 = sc.a1, sc.a4, sc.a5
    y_u, y_v, y_a, inv_q, ck = sc.y_u, sc.y_v, sc.y_a, sc.inv_q, sc.ck
    mw_dofs, cw_dofs = drop.mw_dof, drop.cw_dof
    for d in range(mw_dofs.size):
        mw, cw = mw_dofs[d], cw_dofs[d]
        um = (_y_over_q(u, v, a, mw, y_u, y_v, y_a, inv_q) + rhs[mw]) if mw >= 0 else 0.0
        uc = (_y_over_q(u, v, a, cw, y_u, y_v, y_a, inv_q) + rhs[cw]) if cw >= 0 else 0.0
        history = 0.0  # g · (a1 u[n] + a4 v[n] + a5 a[n]), u, v, a still at step n
        if mw >= 0:
            history += a1 * u[mw] + a4 * v[mw] + a5 * a[mw]
        if cw >= 0:
            history -= a1 * u[cw] + a4 * v[cw] + a5 * a[cw]
        t_corr[d] = dropper_tension(drop.preload[d], drop.stiffness[d], ck, um - uc, a1, history)
        low = min(mw if mw >= 0 else n, cw if cw >= 0 else n)
        for c in range(n_c):
            g = 0.0
            # droppers outside a contact column's window have no coupling with it
            if max(mw, cw) >= win_lo[c] and low < win_hi[c]:
                for m in range(4):
                    g += shape[c, m] * (
                        _col_at(node_cols, node_win, slot_of[c, m], comp_of[m], mw)
                        - _col_at(node_cols, node_win, slot_of[c, m], comp_of[m], cw))
            g_wc[d, c] = g


@njit(cache=True, inline="always")
def _active_set(line: ContactLine, drop: DropperOps, sc: Scheme,
                contact_active: NDArray[np.int64], slack: NDArray[np.int8],
                shape: NDArray[np.float64], dofs: NDArray[np.int64],
                coupling: NDArray[np.float64], gap_free: NDArray[np.float64],
                touching: NDArray[np.int64], t_corr: NDArray[np.float64],
                g_wc: NDArray[np.float64], active: NDArray[np.int64], sa: NDArray[np.float64],
                sb: NDArray[np.float64]) -> tuple[int, bool, int]:
    """Contact forces and slack droppers' correction forces of the step (SIA eq 22).

    Fixed-point iteration on the active set: solve the small system of the current set (a row
    per contact point: penalty contact f_c = k_c (gap_free - (1 + alpha) compliance · forces),
    or f_c = 0 off contact, or the prescribed force; a row per slack dropper: c_d =
    :func:`slack_correction` of its tension), then let touching points whose force would pull
    lift off, points whose gap closes touch, and droppers slacken or tighten by
    :func:`dropper_slack`; until the set does not change. The solution is left in sb
    (contact forces first, then the slack droppers listed in ``active``), the set in
    ``touching`` and ``slack`` (state.slack). Returns (iterations, converged, number of slack
    droppers).
    """
    n_c = gap_free.size
    n_d = drop.mw_dof.size
    beta1, ck, a1 = sc.beta1, sc.ck, sc.a1
    moving_load = line.moving_load
    kc, prescribed = line.contact_stiffness, line.moving_force
    ratio = drop.compression_ratio
    slack_modelled = drop.slack_modelled
    # a dropper's tension per unit stretch k (1 + ck a1), its viscous part through Newmark's v
    viscous_scale = 1.0 + ck * a1
    col_start, col_ptr, col_val = drop.col_start, drop.col_ptr, drop.col_val
    mw_dofs, cw_dofs = drop.mw_dof, drop.cw_dof
    for c in range(n_c):
        touching[c] = 1 if (contact_active[c] == 1 or moving_load) else 0
    iterations = 0
    converged = False
    n_act = 0
    while iterations < MAX_ACTIVE_SET_ITERATIONS:
        iterations += 1
        n_act = 0
        if slack_modelled:
            for d in range(n_d):
                if slack[d] == 1:
                    active[n_act] = d
                    n_act += 1
        m_sys = n_c + n_act
        for r in range(m_sys):
            for c in range(m_sys):
                sa[r, c] = 0.0
            sb[r] = 0.0
        # rows 0 .. P-1: contact forces
        for c in range(n_c):
            if moving_load:
                sa[c, c] = 1.0
                sb[c] = prescribed
            elif touching[c] == 1:
                for c2 in range(n_c):
                    sa[c, c2] = kc * beta1 * coupling[c, c2]
                sa[c, c] += 1.0
                sb[c] = kc * gap_free[c]
                for r in range(n_act):
                    sa[c, n_c + r] = kc * beta1 * _point_on_dropper(
                        shape, dofs, c, col_start, col_ptr, col_val, active[r])
            else:
                sa[c, c] = 1.0
        # rows of slack droppers: c_d - d(c_d)/d(forces) · forces = slack_correction(t_corr)
        for r in range(n_act):
            d = active[r]
            scale = (1.0 - ratio) * drop.stiffness[d] * viscous_scale * beta1
            for c in range(n_c):
                sa[n_c + r, c] = -scale * g_wc[d, c]
            for c in range(n_act):
                sa[n_c + r, n_c + c] = -scale * _dropper_on_dropper(
                    col_start, col_ptr, col_val, active[c], mw_dofs[d], cw_dofs[d])
            sa[n_c + r, n_c + r] += 1.0
            sb[n_c + r] = slack_correction(t_corr[d], ratio)
        _solve_small(sa, sb, m_sys)
        # check the active set
        changed = False
        if not moving_load:
            for c in range(n_c):
                if touching[c] == 1:
                    if sb[c] <= 0.0:
                        touching[c] = 0
                        changed = True
                else:
                    gap = gap_free[c]
                    for c2 in range(n_c):
                        gap -= beta1 * coupling[c, c2] * sb[c2]
                    for r in range(n_act):
                        gap -= beta1 * sb[n_c + r] * _point_on_dropper(
                            shape, dofs, c, col_start, col_ptr, col_val, active[r])
                    if gap > 0.0:
                        touching[c] = 1
                        changed = True
        if slack_modelled:
            for d in range(n_d):
                # the tension with this iteration's forces: t_corr plus their stretch
                kv = dropper_stretch_stiffness(drop.stiffness[d], ck, a1)
                tension = t_corr[d]
                for c in range(n_c):
                    tension += kv * beta1 * sb[c] * g_wc[d, c]
                for r in range(n_act):
                    gw = _dropper_on_dropper(col_start, col_ptr, col_val, active[r],
                                             mw_dofs[d], cw_dofs[d])
                    if gw != 0.0:
                        tension += kv * beta1 * sb[n_c + r] * gw
                now_slack = 1 if dropper_slack(tension) else 0
                if now_slack != slack[d]:
                    slack[d] = now_slack
                    changed = True
        if not changed:
            converged = True
            break
    return iterations, converged, n_act


@njit(cache=True, inline="always")
def _count_step(counters: NDArray[np.int64], point_pantograph: NDArray[np.int64],
                fcs: NDArray[np.float64], iterations: int, converged: bool,
                n_panto: int) -> None:
    """Add the step to the solver counters (C_ITER, C_MAX_ITER, C_NONCONV, C_LOSS)."""
    counters[C_ITER] += iterations
    if iterations > counters[C_MAX_ITER]:
        counters[C_MAX_ITER] = iterations
    if not converged:
        counters[C_NONCONV] += 1
    # a contact loss: some pantograph touches at none of its points
    lost = False
    for pn in range(n_panto):
        pressed = False
        for c in range(fcs.size):
            if point_pantograph[c] == pn and fcs[c] > 0.0:
                pressed = True
        if not pressed:
            lost = True
    if lost:
        counters[C_LOSS] += 1


@njit(cache=True, inline="always")
def _catenary_update(drop: DropperOps, sc: Scheme, n_act: int, u: NDArray[np.float64],
                     v: NDArray[np.float64], a: NDArray[np.float64], rhs: NDArray[np.float64],
                     z: NDArray[np.float64], fcs: NDArray[np.float64],
                     slack_force: NDArray[np.float64], node_cols: NDArray[np.float64],
                     node_win: NDArray[np.int64], shape: NDArray[np.float64],
                     dofs: NDArray[np.int64], slot_of: NDArray[np.int64],
                     comp_of: NDArray[np.int64], active: NDArray[np.int64],
                     sb: NDArray[np.float64]) -> None:
    """u[n+1] = u_free + (1 + alpha) sum_i f_i S⁻¹ b_i (SIA eq 21), then Newmark's
    update of v and a, fused with the predictor term z of the next step (see
    :func:`_predictor_term`); stores the slack droppers' correction forces (state.slack_force)."""
    beta1 = sc.beta1
    n_c = fcs.size
    for c in range(n_c):
        if fcs[c] == 0.0:
            continue
        for m in range(4):
            if dofs[c, m] < 0:
                continue
            s = slot_of[c, m]
            cmp = comp_of[m]
            lo = node_win[s, cmp, 0]
            hi = node_win[s, cmp, 1]
            col = node_cols[s, cmp]
            w = beta1 * fcs[c] * shape[c, m]
            for i in range(lo, hi):
                rhs[i] += w * col[i]
    for d in range(slack_force.size):
        slack_force[d] = 0.0
    col_start, col_ptr, col_val = drop.col_start, drop.col_ptr, drop.col_val
    for r in range(n_act):
        d = active[r]
        c_d = sb[n_c + r]
        slack_force[d] = c_d
        start = col_start[d]
        ptr0 = col_ptr[d]
        for i in range(col_ptr[d + 1] - ptr0):
            rhs[start + i] += beta1 * c_d * col_val[ptr0 + i]
    a0, a2, a3, dt, gamma = sc.a0, sc.a2, sc.a3, sc.dt, sc.gamma
    y_u, y_v, y_a, inv_q = sc.y_u, sc.y_v, sc.y_a, sc.inv_q
    x_u, x_v, x_a, p_over_q = sc.x_u, sc.x_v, sc.x_a, sc.p_over_q
    for i in range(u.size):
        u_new = _y_over_q(u, v, a, i, y_u, y_v, y_a, inv_q) + rhs[i]
        a_new = a0 * (u_new - u[i]) - a2 * v[i] - a3 * a[i]
        v_new = v[i] + dt * ((1.0 - gamma) * a[i] + gamma * a_new)
        u[i] = u_new
        v[i] = v_new
        a[i] = a_new
        yi = y_u * u_new + y_v * v_new + y_a * a_new
        z[i] = x_u * u_new + x_v * v_new + x_a * a_new - p_over_q * yi


@njit(cache=True, inline="always")
def _pantograph_update(sc: Scheme, up: NDArray[np.float64], vp: NDArray[np.float64],
                       ap: NDArray[np.float64], up_free: NDArray[np.float64],
                       s_inv: NDArray[np.float64], fcs: NDArray[np.float64],
                       point_dofs: NDArray[np.int64], weight: NDArray[np.float64]) -> None:
    """up[n+1] = up_free - (1 + alpha) S_p⁻¹ sum_c w_cᵀ f_c [m] (the contact forces push the
    pantographs down), then Newmark's update of vp and ap."""
    n_w = point_dofs.shape[1]
    beta1, a0, a2, a3, dt, gamma = sc.beta1, sc.a0, sc.a2, sc.a3, sc.dt, sc.gamma
    for i in range(up.size):
        up_new = up_free[i]
        for c in range(fcs.size):
            if fcs[c] == 0.0:
                continue
            for j in range(n_w):
                dof = point_dofs[c, j]
                if dof >= 0:
                    up_new -= beta1 * fcs[c] * weight[c, j] * s_inv[i, dof]
        ap_new = a0 * (up_new - up[i]) - a2 * vp[i] - a3 * ap[i]
        vp[i] += dt * ((1.0 - gamma) * ap[i] + gamma * ap_new)
        ap[i] = ap_new
        up[i] = up_new


@njit(cache=True)
def run_steps(op: LinearOperator, line: ContactLine, points: ContactPoints, drop: DropperOps,
              panto: PantographOps, state: State, work: Workspace, rec: Recorder, k_begin: int,
              k_end: int) -> None:
    """Advance the state from step k_begin to k_end (exclusive of k_begin, inclusive of k_end).

    Each step is the bilinear split of SIA eq 21-22 in stages: the free motions of the
    catenary (:func:`_linear_predictor`) and of the pantographs (:func:`_pantograph_predictor`),
    the contact points' geometry and gaps (:func:`_contact_geometry`, with
    :func:`_element_columns` when a point enters a new element), the couplings of the small
    system (:func:`_contact_couplings`, :func:`_dropper_couplings`), its active-set solution
    (:func:`_active_set`), and the update (:func:`_catenary_update`,
    :func:`_pantograph_update`). The small system has one row per contact point (penalty
    contact, SIA eq 14, or 0 = f where the point does not touch) and one per slack
    dropper. The stages are inlined into this loop (Numba ``inline="always"``): one compiled
    function, as fast as the loop written out.
    """
    sc = _scheme(op.coef)
    n_c = points.offset.size
    n_w = points.dofs.shape[1]
    varying_weights = points.weights.shape[0] > 1
    n_panto = 0  # points.pantograph.max() + 1, without compiling NumPy's reduction for it
    for c in range(n_c):
        n_panto = max(n_panto, points.pantograph[c] + 1)
    moving_load = line.moving_load
    slack_modelled = drop.slack_modelled
    counters = rec.counters
    record_every = rec.record_every[0]
    # what the stages know about the contact points (P of them)
    shape = np.zeros((n_c, 4))  # Hermite shape functions N_c at the point
    dofs = np.zeros((n_c, 4), dtype=np.int64)  # the element's contact-wire DOFs, -1 fixed
    prev_dofs = np.zeros(4, dtype=np.int64)
    slot_of = np.zeros((n_c, 4), dtype=np.int64)  # node-column slot of each shape function
    comp_of = np.array([0, 1, 0, 1])  # component (0: w, 1: theta) of each shape function
    cached_element = np.full(n_c, -1, dtype=np.int64)  # element slot_of refers to
    needed = np.full(2 * n_c, -1, dtype=np.int64)  # node keys in use (see _node_slot)
    gap_free = np.zeros(n_c)  # gap of the free motions [m]
    coupling = np.zeros((n_c, n_c))  # w S_p⁻¹ wᵀ + N S⁻¹ Nᵀ between contact points [m/N]
    win_lo = np.zeros(n_c, dtype=np.int64)  # window [win_lo, win_hi) of the point's columns
    win_hi = np.zeros(n_c, dtype=np.int64)
    touching = np.zeros(n_c, dtype=np.int64)  # 1 where the point is in the active set
    weight = np.zeros((n_c, n_w))  # pantograph weights w_c of the point at this step
    z = np.empty(state.u.size)
    u, v, a, up, vp, ap = state.u, state.v, state.a, state.up, state.vp, state.ap
    fcs = state.contact_force
    rhs, node_cols, node_win = work.rhs, work.node_cols, work.node_win
    point_wire, point_dofs, weights = points.wire, points.dofs, points.weights

    # z of the first step; later steps get it from the fused update loop
    _predictor_term(u, v, a, sc, z)

    for k in range(k_begin + 1, k_end + 1):
        t = k * sc.dt
        x_ref = line.start_position + line.speed * t
        row_now = k if varying_weights else 0
        row_prev = k - 1 if varying_weights else 0

        _linear_predictor(op, line, sc, z, rhs, point_wire, fcs, state.contact_element,
                          state.prev_shape, drop.mw_dof, drop.cw_dof, state.slack_force,
                          prev_dofs)
        _end_dashpots(line, sc, u, v, a, rhs)  # moving window's cut ends (none elsewhere)
        _pantograph_predictor(panto, sc, k, row_prev, up, vp, ap, fcs, point_dofs, weights,
                              work.rhs_p, work.up_free)
        if _contact_geometry(line, sc, x_ref, row_now, points.offset, point_wire, point_dofs,
                             weights, state.contact_element, u, v, a, rhs, work.up_free, shape,
                             dofs, weight, gap_free, cached_element):
            _element_columns(op, line, work, counters, point_wire, state.contact_element,
                             cached_element, needed, slot_of, comp_of, win_lo, win_hi)
        _contact_couplings(moving_load, point_dofs, panto.s_inv, node_cols, node_win, shape,
                           dofs, weight, slot_of, comp_of, coupling)
        if slack_modelled:
            _dropper_couplings(drop, sc, u, v, a, rhs, node_cols, node_win, shape, slot_of,
                               comp_of, win_lo, win_hi, work.t_corr, work.g_wc)
        iterations, converged, n_act = _active_set(
            line, drop, sc, state.contact_active, state.slack, shape, dofs, coupling, gap_free,
            touching, work.t_corr, work.g_wc, work.active, work.small_a, work.small_b)
        for c in range(n_c):
            fcs[c] = work.small_b[c] if touching[c] == 1 else 0.0
        _count_step(counters, points.pantograph, fcs, iterations, converged, n_panto)
        _catenary_update(drop, sc, n_act, u, v, a, rhs, z, fcs, state.slack_force, node_cols,
                         node_win, shape, dofs, slot_of, comp_of, work.active, work.small_b)
        if not moving_load:  # no pantograph under a moving force
            _pantograph_update(sc, up, vp, ap, work.up_free, panto.s_inv, fcs, point_dofs,
                               weight)
        state.scalars[S_TIME] = t
        for c in range(n_c):
            state.contact_active[c] = 1 if (touching[c] == 1 and fcs[c] > 0.0) else 0
            for j in range(4):
                state.prev_shape[c, j] = shape[c, j]
        counters[C_STEPS] += 1

        if k % record_every == 0:
            record_sample(rec, line, points, drop, state, k // record_every)


@njit(cache=True)
def contact_wire_height_at(line: ContactLine, u: NDArray[np.float64], wire: int, x: float,
                           guess: int) -> float:
    """Height [m] of contact wire ``wire`` at position x for displacements u."""
    e = _element_of(line.node_x, x, guess)
    length = line.node_x[e + 1] - line.node_x[e]
    shape = np.empty(4)
    _hermite((x - line.node_x[e]) / length, length, shape)
    height = 0.0
    for j in range(4):
        node = e + j // 2
        comp = j % 2
        value = line.cw_static[wire, node, comp]
        dof = line.cw_dof[wire, node, comp]
        if dof >= 0:
            value += u[dof]
        height += shape[j] * value
    return height


@njit(cache=True)
def record_sample(rec: Recorder, line: ContactLine, points: ContactPoints, drop: DropperOps,
                  state: State, r: int) -> None:
    """Write the current state into row r of the recorder."""
    u = state.u
    t = state.scalars[S_TIME]
    x = line.start_position + line.speed * t
    rec.time[r] = t
    rec.position[r] = x
    for c in range(points.offset.size):
        rec.contact_force[r, c] = state.contact_force[c]
        rec.contact_height[r, c] = contact_wire_height_at(line, u, points.wire[c],
                                                          x + points.offset[c],
                                                          state.contact_element[c])
    for i in range(state.up.size):
        rec.pantograph_displacement[r, i] = state.up[i]
        rec.pantograph_acceleration[r, i] = state.ap[i]
        rec.pantograph_velocity[r, i] = state.vp[i]
    for s in range(rec.support_dof.size):
        dof = rec.support_dof[s]
        rec.support_uplift[r, s] = u[dof] if dof >= 0 else 0.0
    v = state.v
    for d in range(drop.mw_dof.size):
        mw, cw = drop.mw_dof[d], drop.cw_dof[d]
        stretch = (u[mw] if mw >= 0 else 0.0) - (u[cw] if cw >= 0 else 0.0)
        rate = (v[mw] if mw >= 0 else 0.0) - (v[cw] if cw >= 0 else 0.0)
        # a known rate: a1 = 0, history = -rate (see dropper_tension)
        tension = dropper_tension(drop.preload[d], drop.stiffness[d], drop.rayleigh_beta,
                                  stretch, 0.0, -rate)
        rec.dropper_force[r, d] = dropper_force(tension, drop.compression_ratio)
    a = state.a
    for s in range(rec.sensor_dofs.shape[0]):
        w = 0.0
        acc = 0.0
        for j in range(4):
            dof = rec.sensor_dofs[s, j]
            if dof >= 0:
                w += rec.sensor_shape[s, j] * u[dof]
                acc += rec.sensor_shape[s, j] * a[dof]
        rec.sensor_displacement[r, s] = w
        rec.sensor_acceleration[r, s] = acc
