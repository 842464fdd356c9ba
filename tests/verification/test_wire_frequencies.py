"""Natural frequencies of one pinned wire: finite elements against closed forms.

The generalized eigenvalues of (K, M) from :func:`pantocat.fem.assembly.wire_band_matrices`
(cubic Hermite elements, consistent mass) are compared with

* the taut string, ``f_n = n / (2 L) sqrt(T / rho A)`` (Blevins 1979, taut string), and
* the simply supported tensioned beam, ``omega_n² = (EI k⁴ + T k²) / rho A``, ``k = n pi / L``
  (Blevins 1979, beams with axial load),

and the order of convergence in the element length h is measured. For cubic elements with
consistent mass the eigenvalue error of a 2m-th order operator is O(h^(2(p + 1 - m))) with p = 3
(Strang & Fix, *An Analysis of the Finite Element Method*, 1973, §6.3): h^6 for the string
(m = 1), h^4 for the beam (m = 2). Measured: slope 5.7-6.0 for the string, 3.95-4.0 for a
bending-dominated beam, 5.65-5.9 for the tension-dominated EN 50318 contact wire (bending adds
3e-4 to f_5, so the string-like h^6 error dominates at practical h).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from numpy.typing import NDArray

from pantocat.fem.assembly import wire_band_matrices
from pantocat.fem.banded import band_to_dense
from pantocat.model.catenary import Wire
from pantocat.verification.analytic import taut_string_frequencies, tensioned_beam_frequencies

LENGTH = 60.0  # [m], one EN 50318 span
TENSION = 20000.0  # [N]
MASS = 1.35  # [kg/m]
EI_CONTACT = 195.0  # [N·m²]
N_MODES = 5


def fe_frequencies(wire: Wire, n_elements: int, n_modes: int = N_MODES) -> NDArray[np.float64]:
    """Lowest natural frequencies [Hz] of the pinned wire on a uniform mesh."""
    node_x = np.linspace(0.0, LENGTH, n_elements + 1)
    k_lower, m_lower = wire_band_matrices(node_x, wire, pinned_ends=True)
    eig = scipy.linalg.eigh(band_to_dense(k_lower), band_to_dense(m_lower), eigvals_only=True,
                            subset_by_index=[0, n_modes - 1])
    return np.sqrt(eig) / (2.0 * np.pi)


def slopes(wire: Wire, exact: NDArray[np.float64], meshes: list[int],
           first_mode: int = 1) -> NDArray[np.float64]:
    """Least-squares log-log slope of |relative error| vs h for modes first_mode .. exact.size."""
    h = LENGTH / np.asarray(meshes, dtype=float)
    errors = np.array([np.abs(fe_frequencies(wire, n, exact.size) - exact) / exact
                       for n in meshes])[:, first_mode - 1:]
    return np.array([np.polyfit(np.log(h), np.log(errors[:, m]), 1)[0]
                     for m in range(errors.shape[1])])


def test_closed_forms_agree_with_each_other() -> None:
    # the tensioned beam with EI = 0 is the taut string; f_1 of the string is c / (2 L)
    string = taut_string_frequencies(LENGTH, TENSION, MASS, N_MODES)
    np.testing.assert_allclose(tensioned_beam_frequencies(LENGTH, TENSION, MASS, 0.0, N_MODES),
                               string, rtol=1e-15)
    assert string[0] == pytest.approx(np.sqrt(TENSION / MASS) / (2 * LENGTH), rel=1e-15)
    np.testing.assert_allclose(string / string[0], np.arange(1, N_MODES + 1), rtol=1e-15)
    # bending only: omega_n = (n pi / L)² sqrt(EI / rho A)
    beam = tensioned_beam_frequencies(LENGTH, 0.0, MASS, EI_CONTACT, 3)
    k = np.arange(1, 4) * np.pi / LENGTH
    np.testing.assert_allclose(beam, k**2 * np.sqrt(EI_CONTACT / MASS) / (2 * np.pi), rtol=1e-15)


def test_taut_string_frequencies() -> None:
    wire = Wire(tension=TENSION, mass_per_length=MASS, bending_stiffness=0.0)
    exact = taut_string_frequencies(LENGTH, TENSION, MASS, N_MODES)
    fe = fe_frequencies(wire, 32)
    # f_n = n c / (2L); measured max relative error 2.1e-7 (mode 5, h = 1.875 m)
    np.testing.assert_allclose(fe, exact, rtol=1e-6)
    assert np.all(fe >= exact)  # consistent mass, conforming elements: upper bounds


def test_contact_wire_tensioned_beam_frequencies() -> None:
    wire = Wire(tension=TENSION, mass_per_length=MASS, bending_stiffness=EI_CONTACT)
    exact = tensioned_beam_frequencies(LENGTH, TENSION, MASS, EI_CONTACT, N_MODES)
    fe = fe_frequencies(wire, 64)
    # omega_n² = (EI k⁴ + T k²) / rho A; measured max relative error 5.2e-9 (mode 5, h = 0.94 m)
    np.testing.assert_allclose(fe, exact, rtol=2e-8)
    # the FE error is far below the bending effect that separates beam from string (3.3e-4 at n=5)
    string = taut_string_frequencies(LENGTH, TENSION, MASS, N_MODES)
    assert np.all(np.abs(fe - exact) < 1e-3 * (exact - string))


def test_string_convergence_rate_is_h6() -> None:
    wire = Wire(tension=TENSION, mass_per_length=MASS, bending_stiffness=0.0)
    exact = taut_string_frequencies(LENGTH, TENSION, MASS, 3)
    # asymptotic and above the round-off floor (~1e-12): 8 to 32 elements;
    # measured slopes 5.97, 5.87, 5.73 (modes 1-3)
    rate = slopes(wire, exact, [8, 16, 32])
    assert np.all(rate >= 6.0 - 0.5), rate
    assert np.all(rate <= 6.0 + 0.5), rate


def test_bending_dominated_beam_convergence_rate_is_h4() -> None:
    # T = 1 N: bending dominates every mode (EI k²/T = 0.53 for n = 1), the h^4 regime
    wire = Wire(tension=1.0, mass_per_length=MASS, bending_stiffness=EI_CONTACT)
    exact = tensioned_beam_frequencies(LENGTH, 1.0, MASS, EI_CONTACT, 5)
    # modes 2-5 (mode 1 reaches the round-off floor at 64 elements); measured 3.95-4.00
    rate = slopes(wire, exact, [8, 16, 32, 64], first_mode=2)
    assert np.all(rate >= 4.0 - 0.5), rate
    assert np.all(rate <= 4.0 + 0.5), rate


def test_contact_wire_convergence_rate_at_least_h4() -> None:
    wire = Wire(tension=TENSION, mass_per_length=MASS, bending_stiffness=EI_CONTACT)
    exact = tensioned_beam_frequencies(LENGTH, TENSION, MASS, EI_CONTACT, 3)
    rate = slopes(wire, exact, [8, 16, 32])
    # asymptotic rate h^4 (beam operator); tension-dominated, it is ~h^6 at these h
    # (measured 5.88, 5.79, 5.65)
    assert np.all(rate >= 4.0 - 0.5), rate
