"""Partitioned banded Cholesky solve: independent chains for the time loop's critical path.

A triangular sweep of a banded factor is one long chain of dependent multiply-adds: each row
waits for the previous one, so the processor's arithmetic units sit mostly idle (the sweep costs
the same per row whether the matrix fits in L1 or not, measured in ``benchmarks``). Cutting the
matrix into P parts by P - 1 separators of kd rows (nested dissection of a band) gives P
independent chains that one core runs side by side:

    S = [A_1          E_1 ]      y_j = A_j⁻¹ r_j                         (P chains in lockstep)
        [     ...     ... ]      (S_ss - Σ E_jᵀ A_j⁻¹ E_j) x_s = r_s - Σ E_jᵀ y_j   (small, dense)
        [          A_P E_P]      x_j = y_j - W_j x_s,   W_j = A_j⁻¹ E_j
        [E_1ᵀ ... E_Pᵀ S_ss]

E_j couples part j to its neighbouring separators only through the kd rows at its ends, so the
spike columns W_j start there and decay into the part like the columns of S⁻¹ (S is dominated by
its mass term); they are kept down to ``tol`` of their peak, which is round-off level, as for the
influence columns of the time loop. The result equals the plain solve to round-off (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

CHAINS = 4
"""Parts of the partitioned solve; the compiled sweep ``_four_chains`` is written for four."""

MIN_PART_ROWS = 64
"""Below this many rows per part the plain single-chain solve is used."""


@dataclass(frozen=True)
class PartitionedFactor:
    """Factors of the parts and the separator system of a partitioned banded matrix.

    Attributes
    ----------
    part_start, part_length
        First row and row count of each part, shape (P,). Separator j holds the kd rows after
        part j.
    factor_lower
        Cholesky factors of the parts A_j in LAPACK lower storage, placed at the parts' global
        columns (columns of separator rows are unused), shape (kd + 1, n).
    separator_inverse
        Inverse of the separator Schur complement, shape ((P - 1) kd, (P - 1) kd).
    coupling_left, coupling_right
        S[separator j, last kd rows of part j] and S[separator j, first kd rows of part j + 1],
        shape (P - 1, kd, kd).
    spike_left, spike_right
        W_j restricted to its window: the columns for the separator before part j start at the
        part's first row, those for the separator after it end at the part's last row; lists of
        arrays of shape (window, kd) (empty for the first / last part).
    """

    part_start: NDArray[np.int64]
    part_length: NDArray[np.int64]
    factor_lower: NDArray[np.float64]
    separator_inverse: NDArray[np.float64]
    coupling_left: NDArray[np.float64]
    coupling_right: NDArray[np.float64]
    spike_left: list[NDArray[np.float64]]
    spike_right: list[NDArray[np.float64]]

    @property
    def n_parts(self) -> int:
        return int(self.part_start.size)


def _block(lower: NDArray[np.float64], rows: NDArray[np.int64],
           cols: NDArray[np.int64]) -> NDArray[np.float64]:
    """Dense block A[rows][:, cols] of a symmetric matrix in lower band storage."""
    kd = lower.shape[0] - 1
    r, c = np.broadcast_arrays(rows[:, None], cols[None, :])
    lo = np.minimum(r, c)
    offset = np.abs(r - c)
    inside = offset <= kd
    out = np.zeros((rows.size, cols.size))
    out[inside] = lower[offset[inside], lo[inside]]
    return out


def _window(spike: NDArray[np.float64], tol: float, from_start: bool) -> NDArray[np.float64]:
    """Rows of ``spike`` from its source end until every later row is below tol of the peak."""
    peak = np.abs(spike).max(initial=0.0)
    if peak == 0.0:
        return spike[:0]
    big = np.flatnonzero(np.abs(spike).max(axis=1) > tol * peak)
    if from_start:
        return np.ascontiguousarray(spike[: big[-1] + 1])
    return np.ascontiguousarray(spike[big[0]:])


def partition(lower: NDArray[np.float64], n_parts: int = CHAINS,
              tol: float = 1e-17) -> PartitionedFactor | None:
    """Partition and factor the SPD band matrix ``lower`` (LAPACK lower storage).

    Returns None when the matrix is too small for ``n_parts`` parts of ``MIN_PART_ROWS`` rows.
    """
    kd1, n = lower.shape
    kd = kd1 - 1
    usable = n - (n_parts - 1) * kd
    if kd == 0 or n_parts < 2 or usable < n_parts * max(MIN_PART_ROWS, 2 * kd):
        return None
    base = usable // n_parts
    lengths = np.full(n_parts, base, dtype=np.int64)
    lengths[-1] += usable - base * n_parts
    starts = np.zeros(n_parts, dtype=np.int64)
    for j in range(1, n_parts):
        starts[j] = starts[j - 1] + lengths[j - 1] + kd
    sep_rows = [np.arange(starts[j] + lengths[j], starts[j + 1]) for j in range(n_parts - 1)]

    factor = np.zeros_like(lower)
    n_sep = (n_parts - 1) * kd
    schur = np.zeros((n_sep, n_sep))
    for j in range(n_parts - 1):
        schur[j * kd:(j + 1) * kd, j * kd:(j + 1) * kd] = _block(lower, sep_rows[j], sep_rows[j])
    coupling_left = np.zeros((n_parts - 1, kd, kd))
    coupling_right = np.zeros((n_parts - 1, kd, kd))
    spike_left: list[NDArray[np.float64]] = []
    spike_right: list[NDArray[np.float64]] = []
    for j in range(n_parts):
        rows = np.arange(starts[j], starts[j] + lengths[j])
        sub = lower[:, rows].copy()
        for k in range(1, kd1):  # entries that would couple past the part's end
            sub[k, lengths[j] - k:] = 0.0
        part_factor = scipy.linalg.cholesky_banded(sub, lower=True, check_finite=False)
        factor[:, rows] = part_factor
        neighbours = [s for s in (j - 1, j) if 0 <= s < n_parts - 1]
        sep_cols = np.concatenate([sep_rows[s] for s in neighbours])
        coupling = _block(lower, rows, sep_cols)  # E_j, nonzero in its corner rows only
        spikes = scipy.linalg.cho_solve_banded((part_factor, True), coupling, check_finite=False)
        index = np.concatenate([np.arange(s * kd, (s + 1) * kd) for s in neighbours])
        schur[np.ix_(index, index)] -= coupling.T @ spikes
        column = 0
        if j > 0:
            spike_left.append(_window(spikes[:, :kd], tol, from_start=True))
            column = kd
        else:
            spike_left.append(np.zeros((0, kd)))
        if j < n_parts - 1:
            spike_right.append(_window(spikes[:, column:column + kd], tol, from_start=False))
        else:
            spike_right.append(np.zeros((0, kd)))
    for j in range(n_parts - 1):
        coupling_left[j] = _block(lower, sep_rows[j], np.arange(sep_rows[j][0] - kd,
                                                                sep_rows[j][0]))
        coupling_right[j] = _block(lower, sep_rows[j], np.arange(sep_rows[j][-1] + 1,
                                                                 sep_rows[j][-1] + 1 + kd))
    return PartitionedFactor(starts, lengths, factor, np.linalg.inv(schur), coupling_left,
                             coupling_right, spike_left, spike_right)


def partitioned_solve(parts: PartitionedFactor, b: NDArray[np.float64]) -> NDArray[np.float64]:
    """NumPy twin of the compiled partitioned solve (tests): x = S⁻¹ b."""
    kd = parts.coupling_left.shape[1]
    x = np.array(b, dtype=float)
    p = parts.n_parts
    for j in range(p):
        rows = slice(parts.part_start[j], parts.part_start[j] + parts.part_length[j])
        f = parts.factor_lower[:, rows]
        x[rows] = scipy.linalg.cho_solve_banded((f, True), x[rows], check_finite=False)
    g = np.zeros((p - 1) * kd)
    for j in range(p - 1):
        end = parts.part_start[j] + parts.part_length[j]
        nxt = parts.part_start[j + 1]
        g[j * kd:(j + 1) * kd] = (x[end:end + kd] - parts.coupling_left[j] @ x[end - kd:end]
                                  - parts.coupling_right[j] @ x[nxt:nxt + kd])
    xs = parts.separator_inverse @ g
    for j in range(p - 1):
        end = parts.part_start[j] + parts.part_length[j]
        x[end:end + kd] = xs[j * kd:(j + 1) * kd]
    for j in range(p):
        start, end = parts.part_start[j], parts.part_start[j] + parts.part_length[j]
        left, right = parts.spike_left[j], parts.spike_right[j]
        if j > 0:
            x[start:start + left.shape[0]] -= left @ xs[(j - 1) * kd:j * kd]
        if j < p - 1:
            x[end - right.shape[0]:end] -= right @ xs[j * kd:(j + 1) * kd]
    return x


__all__ = ["CHAINS", "PartitionedFactor", "partition", "partitioned_solve"]
