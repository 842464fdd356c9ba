"""The time step's low-traffic building blocks (issue 18, item 3) against independent references.

The parts' factor in one array (``chain_factor``, S_j = U D Uᵀ) and the mass product by constant
stencils with exception rows, compared with SciPy's banded solve and the NumPy band product
:func:`pantocat.fem.banded.band_matvec`; the four chains of the solve in SIMD lanes, bit for bit
against the scalar lockstep. The catenary is three EN 50318 spans (0.25 m elements,
kd = 5, 2900 DOFs): large enough to be partitioned into four chains.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from numba import njit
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


# ---- the four chains in SIMD lanes (issue 18) -------------------------------------------------


def _diagonally_dominant_band(rng: np.random.Generator, n: int, kd: int = 5
                              ) -> NDArray[np.float64]:
    """A random SPD band (strictly diagonally dominant) in LAPACK lower storage."""
    lower = rng.uniform(-1.0, 1.0, size=(kd + 1, n))
    for k in range(kd + 1):
        lower[k, n - k:] = 0.0
    lower[0] = 2.0 * kd + rng.uniform(0.5, 1.0, size=n)  # > twice kd off-diagonal entries of 1
    return lower


def test_simd_lanes_solve_is_bit_identical_to_the_scalar_lockstep(
        catenary: tuple[NDArray[np.float64], ...]) -> None:
    op = _operator(catenary)
    scalar = _operator(catenary, lanes=False)
    m = int(op.part_length.min())
    assert op.chain_lanes.shape == (m, 6, 4) and scalar.chain_lanes.shape[0] == 0
    for c in range(4):  # the interleaved copy is the one-array factor's rows, chain-fastest
        first = op.part_start[c]
        assert np.array_equal(op.chain_lanes[:, :, c], op.chain_factor[first:first + m])
    b = np.random.default_rng(9).normal(size=op.inv_diag.size)
    x, x_scalar = b.copy(), b.copy()
    kernels.cholesky_solve_inplace(op, x)
    kernels.cholesky_solve_inplace(scalar, x_scalar)
    # each lane evaluates the scalar row's expression in its order (the same fused
    # multiply-adds): no tolerance, bit for bit
    assert np.array_equal(x, x_scalar)
    expected = scipy.linalg.cho_solve_banded(
        (scipy.linalg.cholesky_banded(catenary[1], lower=True), True), b)
    assert np.max(np.abs(x - expected)) <= RTOL * np.max(np.abs(expected))


@pytest.mark.parametrize("extra", [0, 1, 2, 3])
def test_simd_lanes_with_unequal_parts(extra: int) -> None:
    # n = 4 * 300 + 3 * 5 + extra rows: the last part is longer by ``extra`` rows (swept
    # outside the lanes; the parts' lengths differ by at most 3); bit-identical to the
    # scalar lockstep, LAPACK to round-off
    rng = np.random.default_rng(extra)
    lower = _diagonally_dominant_band(rng, 4 * 300 + 15 + extra)
    factor = scipy.linalg.cholesky_banded(lower, lower=True)
    op = kernels.linear_operator(factor, lower, np.zeros(13), lower)
    scalar = kernels.linear_operator(factor, lower, np.zeros(13), lower, lanes=False)
    assert op.chain_lanes.shape[0] == 300 and int(op.part_length.max()) == 300 + extra
    b = rng.normal(size=lower.shape[1])
    x, x_scalar = b.copy(), b.copy()
    kernels.cholesky_solve_inplace(op, x)
    kernels.cholesky_solve_inplace(scalar, x_scalar)
    assert np.array_equal(x, x_scalar)  # same operations in the same order (see above)
    expected = scipy.linalg.cho_solve_banded((factor, True), b)
    assert np.max(np.abs(x - expected)) <= RTOL * np.max(np.abs(expected))


@pytest.mark.slow  # ~3 s: a fresh compilation
def test_simd_lanes_compile_to_packed_multiply_adds() -> None:
    flags = Path("/proc/cpuinfo").read_text(encoding="utf-8") if Path("/proc/cpuinfo").exists() \
        else ""
    if not (" avx2" in flags and " fma" in flags):
        pytest.skip("needs an x86 CPU with AVX2 and FMA")
    # a fresh, uncached compilation of the kernel's source (cached code cannot be inspected)
    kernel = njit(fastmath={"contract"})(kernels._four_chains_lanes.py_func)
    lower = _diagonally_dominant_band(np.random.default_rng(0), 1300)
    op = kernels.linear_operator(scipy.linalg.cholesky_banded(lower, lower=True), lower,
                                 np.zeros(13), lower)
    kernel(op.chain_factor, op.chain_lanes, op.chain_lanes_work, op.part_start, op.part_length,
           np.ones(lower.shape[1]))
    asm = kernel.inspect_asm(kernel.signatures[0])
    # forward and backward rows: five multiply-adds each on four lanes in a ymm register
    assert len(re.findall(r"vf(n)?m(add|sub)\d*pd\s[^\n]*ymm", asm)) >= 10
