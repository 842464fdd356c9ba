"""The time step's low-traffic building blocks (issue 18, item 3) against independent references.

The parts' factor in one array (``chain_factor``, S_j = U D Uᵀ) and the mass product by constant
stencils with exception rows, compared with SciPy's banded solve and the NumPy band product
:func:`pantocat.fem.banded.band_matvec`. The catenary is three EN 50318 spans (0.25 m elements,
kd = 5, 2900 DOFs): large enough to be partitioned into four chains.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from numpy.typing import NDArray

from pantocat.dynamics import _kernels as kernels
from pantocat.fem.banded import band_matvec
from pantocat.model.case import Case
from pantocat.system.build import build_system

RTOL = 1e-12
"""Relative tolerance: the same products and sweeps in another operation order, round-off only
(1e-16 per operation on a well-conditioned, mass-dominated S; measured ~3e-16)."""


def _coefficients(dt: float = 5e-4, alpha: float = -0.05) -> NDArray[np.float64]:
    """HHT coefficients as ``time_loop_operators`` lays them out (A0 .. GAMMA), cm = ck = 0."""
    gamma = 0.5 - alpha
    beta = 0.25 * (1.0 - alpha) ** 2
    a0, a1 = 1.0 / (beta * dt**2), gamma / (beta * dt)
    a2, a3 = 1.0 / (beta * dt), 1.0 / (2.0 * beta) - 1.0
    a4, a5 = gamma / beta - 1.0, dt / 2.0 * (gamma / beta - 2.0)
    p, q = a0, 1.0 + alpha
    return np.array([a0, a1, a2, a3, a4, a5, alpha, 0.0, 0.0, p, q, dt, gamma])


@pytest.fixture(scope="module")
def catenary(three_span_case: Case) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                             NDArray[np.float64]]:
    """(M, S, coefficients) of three EN 50318 spans, S = p M + q K, lower band storage."""
    system, _ = build_system(three_span_case)
    coef = _coefficients()
    s_lower = coef[kernels.P] * system.mass + coef[kernels.Q] * system.stiffness
    return system.mass, s_lower, coef


def _operator(catenary: tuple[NDArray[np.float64], ...], **options: bool
              ) -> kernels.LinearOperator:
    mass, s_lower, coef = catenary
    factor = scipy.linalg.cholesky_banded(s_lower, lower=True)
    return kernels.linear_operator(factor, mass, coef, s_lower, **options)


def test_stencil_mass_product_equals_band_product(catenary: tuple[NDArray[np.float64], ...]
                                                  ) -> None:
    op = _operator(catenary)
    n = op.inv_diag.size
    lo, hi = op.stencil_rows
    # the stencils cover the line but for its ends, and the droppers' rows are exceptions
    assert lo < 16 and hi > n - 16 and 0 < op.stencil_fix_rows.size < n // 10
    x = np.random.default_rng(5).normal(size=n)
    out = np.full(n, np.nan)  # every row must be written
    kernels.mass_product(op, x, out)
    expected = band_matvec(catenary[0], x)
    assert np.max(np.abs(out - expected)) <= RTOL * np.max(np.abs(expected))
    # the earlier zero-free rows give the same product
    before = np.empty(n)
    kernels.mass_product(_operator(catenary, stencil_mass=False), x, before)
    assert np.max(np.abs(out - before)) <= RTOL * np.max(np.abs(expected))


def test_one_factor_array_solves_like_lapack_and_the_two_copies(
        catenary: tuple[NDArray[np.float64], ...]) -> None:
    op = _operator(catenary)
    two = _operator(catenary, single_factor=False)
    assert op.part_start.size == kernels.CHAINS and op.chain_factor.shape[0] > 0
    assert two.chain_factor.shape[0] == 0  # the two scaled copies: the earlier sweeps
    b = np.random.default_rng(6).normal(size=op.inv_diag.size)
    expected = scipy.linalg.cho_solve_banded(
        (scipy.linalg.cholesky_banded(catenary[1], lower=True), True), b)
    x, x_two = b.copy(), b.copy()
    kernels.cholesky_solve_inplace(op, x)
    kernels.cholesky_solve_inplace(two, x_two)
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(x - expected)) <= RTOL * scale
    assert np.max(np.abs(x - x_two)) <= RTOL * scale


def test_irregular_mass_keeps_the_zero_free_rows(catenary: tuple[NDArray[np.float64], ...]
                                                 ) -> None:
    # every column of M scaled by its own factor (as if each element had its own mass): no
    # stencil repeats, so the operator must fall back to the zero-free rows, still exact
    mass, s_lower, coef = catenary
    rng = np.random.default_rng(8)
    irregular = mass * rng.uniform(0.9, 1.1, size=mass.shape[1])
    op = _operator((irregular, s_lower, coef))
    assert op.stencil_rows[1] == op.stencil_rows[0]
    assert op.sparse_rows[1] > op.sparse_rows[0]
    x = rng.normal(size=mass.shape[1])
    out = np.full(x.size, np.nan)
    kernels.mass_product(op, x, out)
    expected = band_matvec(irregular, x)
    assert np.max(np.abs(out - expected)) <= RTOL * np.max(np.abs(expected))
