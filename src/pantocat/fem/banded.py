"""Symmetric banded matrices in LAPACK lower storage.

A symmetric matrix A with half-bandwidth kd is stored as ``lower`` of shape (kd + 1, n) with
``lower[k, j] = A[j + k, j]`` (the layout of LAPACK ``dpbtrf`` and
:func:`scipy.linalg.cholesky_banded` with ``lower=True``). Interleaving the contact- and
messenger-wire degrees of freedom node by node keeps kd at 5 for the whole catenary.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import NDArray


def band_from_triplets(
    rows: NDArray[np.int64], cols: NDArray[np.int64], values: NDArray[np.float64], n: int
) -> NDArray[np.float64]:
    """Sum (row, col, value) triplets of a symmetric matrix into lower band storage.

    Each symmetric pair must be given once with ``row >= col`` or in both orders; entries with
    ``row < col`` are ignored, so assemble full element matrices and let this keep the lower half.
    """
    rows = np.asarray(rows)
    cols = np.asarray(cols)
    values = np.asarray(values, dtype=float)
    keep = rows >= cols
    rows, cols, values = rows[keep], cols[keep], values[keep]
    kd = int((rows - cols).max()) if rows.size else 0
    lower = np.zeros((kd + 1, n))
    np.add.at(lower, (rows - cols, cols), values)
    return lower


def band_to_dense(lower: NDArray[np.float64]) -> NDArray[np.float64]:
    """Dense symmetric matrix from lower band storage (tests and small problems only)."""
    kd1, n = lower.shape
    dense = np.zeros((n, n))
    for k in range(min(kd1, n)):
        idx = np.arange(n - k)
        dense[idx + k, idx] = lower[k, : n - k]
        dense[idx, idx + k] = lower[k, : n - k]
    return dense


def band_matvec(lower: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """y = A x for A in lower band storage (NumPy reference of the compiled kernel)."""
    kd1, n = lower.shape
    y = lower[0] * x
    for k in range(1, min(kd1, n)):
        y[k:] += lower[k, : n - k] * x[: n - k]
        y[: n - k] += lower[k, : n - k] * x[k:]
    return y


def pad_band(lower: NDArray[np.float64], kd: int) -> NDArray[np.float64]:
    """Widen a band to half-bandwidth kd (zeros outside the old band)."""
    if lower.shape[0] == kd + 1:
        return lower
    out = np.zeros((kd + 1, lower.shape[1]))
    out[: lower.shape[0]] = lower
    return out


def cholesky(lower: NDArray[np.float64]) -> NDArray[np.float64]:
    """Banded Cholesky factor L (A = L Lᵀ) in the same storage; raises if A is not SPD."""
    return scipy.linalg.cholesky_banded(lower, lower=True, check_finite=False)


def cho_solve(factor: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Solve A x = b with the factor from :func:`cholesky` (b may have several columns)."""
    return scipy.linalg.cho_solve_banded((factor, True), b, check_finite=False)
