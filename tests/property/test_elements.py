"""Property-based tests of the beam element and the banded storage (hypothesis).

Element properties follow from the energies the matrices discretize: for a field w on the
element, ``uᵀ K u = ∫ (EI w''² + T w'²) dx`` and ``uᵀ M u = ∫ rho A w² dx``, exactly for
cubics (the Hermite space). Hence K is symmetric positive semidefinite with the rigid translation
in its null space, M is symmetric positive definite and carries the element mass rho A L.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pantocat.fem.banded import band_from_triplets, band_matvec, band_to_dense
from pantocat.fem.elements.beam_tensioned import (
    hermite_shape_functions,
    mass_matrix,
    stiffness_matrix,
    uniform_load_vector,
)

SETTINGS = settings(max_examples=60, deadline=None)

lengths = st.floats(0.01, 10.0)
tensions = st.floats(0.0, 1e5)
bending = st.floats(0.0, 1e4)
masses = st.floats(0.01, 10.0)

TRANSLATION = np.array([1.0, 0.0, 1.0, 0.0])


def rotation(length: float) -> np.ndarray:
    """Nodal values of the rigid rotation w = x (unit slope)."""
    return np.array([0.0, 1.0, length, 1.0])


def scale_k(length: float, tension: float, ei: float) -> float:
    """Size of the largest entries of K, for absolute tolerances."""
    return max(ei / length**3 * max(1.0, length**2), tension / length * max(1.0, length**2),
               1e-300)


@SETTINGS
@given(lengths, tensions, bending)
def test_stiffness_symmetric_psd_with_translation_null(length: float, tension: float,
                                                       ei: float) -> None:
    k = stiffness_matrix(length, tension, ei)
    scale = scale_k(length, tension, ei)
    np.testing.assert_array_equal(k, k.T)
    eig = np.linalg.eigvalsh(k)
    assert eig.min() >= -1e-12 * scale
    np.testing.assert_allclose(k @ TRANSLATION, 0.0, atol=1e-12 * scale)


@SETTINGS
@given(lengths, st.floats(1e-3, 1e5), bending)
def test_stiffness_energies_of_exact_fields(length: float, tension: float, ei: float) -> None:
    # w = x: w' = 1, w'' = 0 -> uᵀ K u = T L (only the geometric part, rotation not free)
    u = rotation(length)
    k = stiffness_matrix(length, tension, ei)
    assert np.isclose(u @ k @ u, tension * length, rtol=1e-12)
    # w = x² / 2: w' = x, w'' = 1 -> uᵀ K u = EI L + T L³ / 3
    u = np.array([0.0, 0.0, length**2 / 2, length])
    assert np.isclose(u @ k @ u, ei * length + tension * length**3 / 3, rtol=1e-12)
    # pure bending: translation and rotation both in the null space
    kb = stiffness_matrix(length, 0.0, ei)
    np.testing.assert_allclose(kb @ rotation(length), 0.0, atol=1e-12 * scale_k(length, 0, ei))


@SETTINGS
@given(lengths, masses)
def test_mass_symmetric_positive_definite_total_mass(length: float, rho: float) -> None:
    m = mass_matrix(length, rho)
    np.testing.assert_array_equal(m, m.T)
    assert np.linalg.eigvalsh(m).min() > 0.0
    # translation: ∫ rho A dx = rho A L
    assert np.isclose(TRANSLATION @ m @ TRANSLATION, rho * length, rtol=1e-13)
    # w = x: ∫ rho A x² dx = rho A L³ / 3
    u = rotation(length)
    assert np.isclose(u @ m @ u, rho * length**3 / 3, rtol=1e-12)


@SETTINGS
@given(lengths, st.floats(-1e4, 1e4), st.floats(0.0, 1.0))
def test_shape_functions_and_load_vector(length: float, q: float, xi: float) -> None:
    n = hermite_shape_functions(xi, length)
    # partition of unity and exact interpolation of the linear field w = x
    assert np.isclose(n @ TRANSLATION, 1.0, rtol=0, atol=1e-14)
    assert np.isclose(n @ rotation(length), xi * length, rtol=1e-12, atol=1e-14 * length)
    # consistent load: its work on the translation is the resultant q L, on w = x the moment
    f = uniform_load_vector(length, q)
    assert np.isclose(f @ TRANSLATION, q * length, rtol=1e-13, atol=1e-300)
    assert np.isclose(f @ rotation(length), q * length**2 / 2, rtol=1e-12, atol=1e-300)


@st.composite
def bands(draw: st.DrawFn) -> np.ndarray:
    n = draw(st.integers(1, 40))
    kd = draw(st.integers(0, min(6, n - 1)))
    lower = draw(arrays(np.float64, (kd + 1, n),
                        elements=st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)))
    for k in range(kd + 1):
        lower[k, n - k:] = 0.0  # outside the matrix
    return lower


@SETTINGS
@given(bands(), st.data())
def test_band_matvec_equals_dense(lower: np.ndarray, data: st.DataObject) -> None:
    n = lower.shape[1]
    x = data.draw(arrays(np.float64, n, elements=st.floats(-1e3, 1e3)))
    dense = band_to_dense(lower)
    np.testing.assert_array_equal(dense, dense.T)
    scale = max(np.abs(dense).sum(axis=1).max() * np.abs(x).max(), 1e-300)
    np.testing.assert_allclose(band_matvec(lower, x), dense @ x, rtol=0, atol=1e-13 * scale)


@SETTINGS
@given(st.integers(1, 30), st.integers(0, 5), st.data())
def test_band_from_triplets_round_trip(n: int, kd: int, data: st.DataObject) -> None:
    kd = min(kd, n - 1)
    # random symmetric band, then its triplets in random order (duplicates summed)
    n_trip = data.draw(st.integers(0, 60))
    rows, cols, vals = [], [], []
    for _ in range(n_trip):
        j = data.draw(st.integers(0, n - 1))
        i = data.draw(st.integers(j, min(n - 1, j + kd)))
        v = data.draw(st.floats(-10.0, 10.0))
        if data.draw(st.booleans()):  # both orders, as an assembled element gives them
            rows += [i, j]
            cols += [j, i]
            vals += [v, v]
        else:
            rows.append(i)
            cols.append(j)
            vals.append(v)
    expected = np.zeros((n, n))
    for i, j, v in zip(rows, cols, vals, strict=True):
        if i >= j:
            expected[i, j] += v
            if i != j:
                expected[j, i] += v
    lower = band_from_triplets(np.array(rows, dtype=np.int64), np.array(cols, dtype=np.int64),
                               np.array(vals, dtype=float), n)
    assert lower.shape[1] == n
    np.testing.assert_allclose(band_to_dense(lower), expected, rtol=0, atol=1e-12)
    # and back: the dense matrix's lower band is the storage
    for k in range(lower.shape[0]):
        np.testing.assert_array_equal(lower[k, : n - k], np.diagonal(band_to_dense(lower), -k))
