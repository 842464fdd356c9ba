"""Static deflection of a pinned tensioned wire under a point force.

Reference: :func:`pantocat.verification.analytic.tensioned_beam_point_load_deflection`, the
closed-form solution of ``EI w'''' - T w'' = P delta(x - a)`` with ``w = w'' = 0`` at both ends
(Timoshenko & Gere 1961, ch. 1, beam-column in tension). The formula itself is first checked
(limits, boundary conditions, the differential equation, the shear jump, reciprocity), then
the finite-element solution of ``K w = f`` from :func:`pantocat.fem.assembly.wire_band_matrices`
is compared at the nodes.

Measured nodal errors (max |w_FE - w| / max |w|), EN 50318 contact wire (T = 20 kN,
EI = 195 N·m², L = 60 m): 2.5e-4, 3.0e-5, 2.4e-6, 1.6e-7, 1.0e-8 for h = 0.4 .. 0.025 m
(rate -> 4 once lambda h < 1, lambda = sqrt(T/EI) = 10.1 /m). A taut string (EI = 0) converges
only at rate 1: its exact solution has a kink at the load, which C1 Hermite elements cannot
represent.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from pantocat.fem.assembly import wire_band_matrices
from pantocat.fem.banded import cho_solve, cholesky
from pantocat.model.catenary import Wire
from pantocat.verification.analytic import tensioned_beam_point_load_deflection

LENGTH = 60.0  # [m]
TENSION = 20000.0  # [N]
EI = 195.0  # [N·m²]
FORCE = 100.0  # [N], upwards


def w_exact(x: NDArray[np.float64] | float, a: float, tension: float = TENSION,
            ei: float = EI, length: float = LENGTH) -> NDArray[np.float64]:
    return tensioned_beam_point_load_deflection(x, length, a, FORCE, tension, ei)


def fe_nodal_deflection(tension: float, ei: float, n_elements: int, load_fraction: float,
                        length: float = LENGTH) -> tuple[NDArray[np.float64], float,
                                                         NDArray[np.float64]]:
    """(node_x, load position, nodal w) of K w = P e_load for the pinned wire."""
    wire = Wire(tension=tension, mass_per_length=1.35, bending_stiffness=ei)
    node_x = np.linspace(0.0, length, n_elements + 1)
    k_lower, _ = wire_band_matrices(node_x, wire, pinned_ends=True)
    load_node = round(load_fraction * n_elements)
    assert 0 < load_node < n_elements
    # free DOFs [t0, w1, t1, ..., w_{n-1}, t_{n-1}, t_n]: w_i is DOF 2 i - 1
    f = np.zeros(k_lower.shape[1])
    f[2 * load_node - 1] = FORCE
    u = cho_solve(cholesky(k_lower), f)
    w = np.concatenate([[0.0], u[1:-1:2], [0.0]])
    return node_x, float(node_x[load_node]), w


def nodal_error(tension: float, ei: float, n_elements: int, load_fraction: float,
                length: float = LENGTH) -> float:
    node_x, a, w = fe_nodal_deflection(tension, ei, n_elements, load_fraction, length)
    exact = w_exact(node_x, a, tension, ei, length)
    return float(np.max(np.abs(w - exact)) / np.max(np.abs(exact)))


# ---- the closed form itself ----------------------------------------------------------------


def test_formula_boundary_values_and_sign() -> None:
    x = np.linspace(0.0, LENGTH, 601)
    w = w_exact(x, 21.3)
    assert w[0] == 0.0 and abs(w[-1]) < 1e-18
    assert np.all(w[1:-1] > 0)  # upward force lifts the whole span
    assert np.argmax(w) == np.argmin(np.abs(x - 21.3))


def test_formula_string_limit() -> None:
    # EI -> 0: the taut-string tent P x (L - a) / (T L) for x <= a (and mirrored)
    x = np.linspace(0.0, LENGTH, 601)
    a = 21.3
    tent = FORCE / TENSION * np.where(x <= a, x * (LENGTH - a) / LENGTH,
                                      a * (LENGTH - x) / LENGTH)
    np.testing.assert_array_equal(w_exact(x, a, ei=0.0), tent)
    # lambda L = 6e5: no overflow, and the boundary layer of width 1 / lambda vanishes
    w = w_exact(x, a, ei=1e-6)
    assert np.all(np.isfinite(w))
    assert np.max(np.abs(w - tent)) < 1e-6 * tent.max()


def test_formula_beam_limit() -> None:
    # T -> 0 (lambda L = 1.4e-3): the simply supported beam, x <= a:
    # w = P b x (L² - b² - x²) / (6 EI L), b = L - a (Roark, Formulas for Stress and Strain:
    # simply supported beam, intermediate point load)
    x = np.linspace(0.0, LENGTH, 601)
    a, b = 21.3, LENGTH - 21.3
    tension = 1e-7
    beam = np.where(
        x <= a, FORCE * b * x * (LENGTH**2 - b**2 - x**2) / (6 * EI * LENGTH),
        FORCE * a * (LENGTH - x) * (LENGTH**2 - a**2 - (LENGTH - x) ** 2) / (6 * EI * LENGTH))
    w = w_exact(x, a, tension=tension)
    # tension effect ~ (lambda L)²/10 = 2e-7, cancellation ~ eps / (lambda L)² = 1e-10
    assert np.max(np.abs(w - beam)) < 1e-6 * beam.max()


@pytest.mark.parametrize("side", [-1, 1])
def test_formula_solves_the_equation_near_the_load(side: int) -> None:
    # T w'' - EI w'''' = 0 away from the load; central differences (h = 5 mm) 0.1-0.3 m from it,
    # inside the boundary layer where both terms are large (|T w''| ~ 50-200 N)
    a = 21.3
    h = 5e-3
    for d in (0.1, 0.2, 0.3):
        x0 = a + side * d
        f = w_exact(x0 + h * np.arange(-2, 3), a)
        d2 = (f[3] - 2 * f[2] + f[1]) / h**2
        d4 = (f[4] - 4 * f[3] + 6 * f[2] - 4 * f[1] + f[0]) / h**4
        assert abs(TENSION * d2 - EI * d4) < 2e-3 * abs(TENSION * d2)


def test_formula_continuity_and_shear_jump() -> None:
    # w, w' continuous at the load; EI [w''']_a = P (integrate the equation across a)
    a = 21.3
    lam = np.sqrt(TENSION / EI)
    h = 1e-4 / lam
    left = w_exact(a - h * np.arange(0, 4), a)  # w(a), w(a - h), ...
    right = w_exact(a + h * np.arange(0, 4), a)
    # one-sided derivatives of order 1 and 3 (second-order accurate)
    d1_left = (3 * left[0] - 4 * left[1] + left[2]) / (2 * h)
    d1_right = (-3 * right[0] + 4 * right[1] - right[2]) / (2 * h)
    assert abs(d1_right - d1_left) < 1e-6 * abs(d1_left) + 1e-12
    # w''' is smooth on each side: use the exact hyperbolic branch derivative in closed form
    b = LENGTH - a
    sinh_l = np.sinh(lam * LENGTH)
    w3_left = -FORCE / TENSION * lam**2 * np.sinh(lam * b) * np.cosh(lam * a) / sinh_l
    w3_right = FORCE / TENSION * lam**2 * np.sinh(lam * a) * np.cosh(lam * b) / sinh_l
    assert EI * (w3_right - w3_left) == pytest.approx(FORCE, rel=1e-12)


def test_formula_reciprocity() -> None:
    # Maxwell-Betti: deflection at x due to the load at a equals deflection at a due to load at x
    points = np.array([0.7, 5.0, 21.3, 30.0, 44.4, 59.9])
    for a in points:
        for x in points:
            assert w_exact(x, a) == pytest.approx(w_exact(a, x), rel=1e-12)


def test_formula_overflow_free_for_large_lambda() -> None:
    # lambda L = 6e3: sinh(lambda L) overflows a float; the exponential form does not
    x = np.linspace(0.0, LENGTH, 1201)
    w = w_exact(x, 30.0, ei=195.0 * 1e-2)
    assert np.all(np.isfinite(w))
    assert w.max() == pytest.approx(FORCE * 30.0 * 30.0 / (TENSION * LENGTH), rel=1e-3)


# ---- finite elements against the closed form -----------------------------------------------


@pytest.mark.parametrize("load_fraction", [0.1, 0.35, 0.5])
def test_contact_wire_point_load(load_fraction: float) -> None:
    # EN 50318 contact wire, h = 5 cm (lambda h = 0.5); measured nodal errors 4.1e-7, 1.6e-7,
    # 1.5e-7 for a = 0.1, 0.35, 0.5 L
    assert nodal_error(TENSION, EI, 1200, load_fraction) < 1e-6


def test_nearly_pure_beam_is_nodally_exact() -> None:
    # T = 1 N (lambda L = 4.3): Hermite cubics are nodally exact for the pure beam; the small
    # tension part still converges as h^4: measured 1.4e-8 at h = 1 m, 7.7e-10 at h = 0.5 m
    assert nodal_error(1.0, EI, 120, 0.35) < 1e-8
    # T = 1e-3 N (lambda L = 0.14): exact up to round-off (K is ill-conditioned, ~(L/h)^4) and
    # the formula's cancellation; measured 8e-12 at h = 2 m, 5.7e-10 at h = 0.5 m
    assert nodal_error(1e-3, EI, 30, 0.35) < 1e-10
    assert nodal_error(1e-3, EI, 120, 0.35) < 1e-8


def test_contact_wire_convergence_rate() -> None:
    h = np.array([0.2, 0.1, 0.05, 0.025])
    errors = np.array([nodal_error(TENSION, EI, round(LENGTH / hh), 0.35) for hh in h])
    slope = np.polyfit(np.log(h), np.log(errors), 1)[0]
    # cubic Hermite, nodal values: rate 4 once lambda h < 1; measured slope 3.85
    # (errors 3.0e-5, 2.4e-6, 1.6e-7, 1.0e-8)
    assert slope >= 4.0 - 0.5, (slope, errors)
    assert errors[-1] < 5e-8


def test_taut_string_converges_at_first_order() -> None:
    # EI = 0: the exact tent has a slope jump P/T at the load; the C1 FE solution cannot follow
    # it and converges only as h (measured 8.8e-3, 4.3e-3, 2.2e-3, 1.1e-3 for h = 2 .. 0.25 m)
    n_el = np.array([30, 60, 120, 240])
    errors = np.array([nodal_error(TENSION, 0.0, n, 0.35) for n in n_el])
    slope = np.polyfit(np.log(LENGTH / n_el), np.log(errors), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.1)
    assert errors[-1] < 2e-3
