"""Closed-form solutions of tensioned strings and beams (SI units throughout).

The wires of the catenary model are tensioned Euler–Bernoulli beams,

    rho A w_tt + EI w_xxxx - T w_xx = q(x, t),

with w the upward displacement [m], T the tension [N], rho A the mass per length [kg/m], EI the
bending stiffness [N·m²] and q the upward load per length [N/m]. The functions below solve this
equation in closed form on a single span pinned at both ends (w = 0 and, for EI > 0, w_xx = 0 at
x = 0 and x = L), for the verification cases of the finite-element model:

* natural frequencies of the taut string (EI = 0) and of the tensioned beam;
* the static deflection of the tensioned beam under a point force;
* the transient response of the taut string to a constant force moving at constant speed.

References
----------
* L. Fryba, *Vibration of Solids and Structures under Moving Loads*, 3rd ed., Thomas Telford,
  1999: ch. 1, the simply supported beam under a moving constant force (modal solution; the
  string differs only in its natural frequencies).
* R. D. Blevins, *Formulas for Natural Frequency and Mode Shape*, Krieger, 1979: the taut
  string and the pinned beam with axial load.
* S. P. Timoshenko, J. M. Gere, *Theory of Elastic Stability*, 2nd ed., McGraw-Hill, 1961,
  ch. 1: beam-columns under a lateral point load (for tension the trigonometric functions of
  the compressed case become hyperbolic).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "moving_force_on_string",
    "taut_string_frequencies",
    "tensioned_beam_frequencies",
    "tensioned_beam_point_load_deflection",
]


def _check_positive(**values: float) -> None:
    for name, value in values.items():
        if not value > 0:
            raise ValueError(f"{name} must be > 0, got {value!r}")


def _mode_numbers(n_modes: int) -> NDArray[np.float64]:
    if int(n_modes) != n_modes or n_modes < 1:
        raise ValueError(f"n_modes must be a positive integer, got {n_modes!r}")
    return np.arange(1, int(n_modes) + 1, dtype=float)


def taut_string_frequencies(
    length: float, tension: float, mass_per_length: float, n_modes: int
) -> NDArray[np.float64]:
    """Natural frequencies [Hz] of a taut string pinned at both ends.

    ``f_n = n / (2 L) * sqrt(T / rho A)``, n = 1 .. n_modes (Blevins 1979, taut string).

    Parameters
    ----------
    length
        Span length L [m].
    tension
        Tension T [N].
    mass_per_length
        Mass per length rho A [kg/m].
    n_modes
        Number of modes returned.

    Returns
    -------
    numpy.ndarray
        Shape (n_modes,), increasing.
    """
    _check_positive(length=length, tension=tension, mass_per_length=mass_per_length)
    n = _mode_numbers(n_modes)
    return n / (2.0 * length) * np.sqrt(tension / mass_per_length)


def tensioned_beam_frequencies(
    length: float, tension: float, mass_per_length: float, bending_stiffness: float,
    n_modes: int,
) -> NDArray[np.float64]:
    """Natural frequencies [Hz] of a tensioned Euler–Bernoulli beam, simply supported.

    The modes of the pinned–pinned beam are ``sin(k_n x)`` with ``k_n = n pi / L``; substituted
    in ``rho A w_tt + EI w_xxxx - T w_xx = 0`` they give (Blevins 1979, beams with axial
    load)::

        omega_n² = (EI k_n⁴ + T k_n²) / (rho A),    f_n = omega_n / (2 pi).

    Parameters
    ----------
    length
        Span length L [m].
    tension
        Tension T [N] (>= 0; 0 gives the plain beam).
    mass_per_length
        Mass per length rho A [kg/m].
    bending_stiffness
        Bending stiffness EI [N·m²] (>= 0; 0 gives the taut string).
    n_modes
        Number of modes returned.

    Returns
    -------
    numpy.ndarray
        Shape (n_modes,), increasing.
    """
    _check_positive(length=length, mass_per_length=mass_per_length)
    if tension < 0 or bending_stiffness < 0 or tension + bending_stiffness <= 0:
        raise ValueError("tension and bending_stiffness must be >= 0 and not both zero")
    k = _mode_numbers(n_modes) * np.pi / length
    omega = np.sqrt((bending_stiffness * k**4 + tension * k**2) / mass_per_length)
    return omega / (2.0 * np.pi)


def _one_minus_exp(u: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """1 - exp(-u) without cancellation for small u >= 0."""
    return -np.expm1(-u)


def _sinh_product_term(
    s: NDArray[np.float64], c: NDArray[np.float64], length: float, lam: float
) -> NDArray[np.float64]:
    """``sinh(lam c) sinh(lam s) / (lam sinh(lam L))`` for 0 <= s <= L - c, without overflow.

    With ``sinh(u) = exp(u) (1 - exp(-2u)) / 2`` the exponentials combine into
    ``exp(-lam (L - c - s))``, whose argument is <= 0, so no term overflows for any lam L.
    """
    decay = np.exp(-lam * (length - c - s))
    return (decay * _one_minus_exp(2 * lam * c) * _one_minus_exp(2 * lam * s)
            / (2.0 * lam * _one_minus_exp(2 * lam * length)))


def tensioned_beam_point_load_deflection(
    x: ArrayLike, length: float, load_position: float, force: float, tension: float,
    bending_stiffness: float,
) -> NDArray[np.float64]:
    """Static deflection [m] of a pinned–pinned tensioned beam under an upward point force.

    Solves ``EI w'''' - T w'' = P delta(x - a)`` on [0, L] with ``w = w'' = 0`` at both ends
    (pinned, zero end moments). With ``lambda = sqrt(T / EI)`` and ``b = L - a``::

        w(x) = P / T [ b x / L - sinh(lambda b) sinh(lambda x) / (lambda sinh(lambda L)) ]
               for 0 <= x <= a,

    and the mirror image (x -> L - x, a -> L - a) for a <= x <= L. Each branch solves the
    homogeneous equation; w, w', w'' are continuous at a and the shear jumps by
    ``EI [w''']_a = P`` (Timoshenko & Gere 1961, ch. 1, beam-column in tension). For EI -> 0
    it tends to the taut-string tent ``P x (L - a) / (T L)`` (x <= a); EI = 0 returns that tent.
    The hyperbolic terms are evaluated in an exponential form that cannot overflow for large
    ``lambda L``. For very small ``lambda L`` (nearly a plain beam) the bracket loses about
    ``eps / (lambda L)²`` of relative accuracy to cancellation.

    Parameters
    ----------
    x
        Positions [m] in [0, L] (any shape).
    length
        Span length L [m].
    load_position
        Position a [m] of the force, 0 <= a <= L.
    force
        Upward force P [N].
    tension
        Tension T [N], > 0.
    bending_stiffness
        Bending stiffness EI [N·m²], >= 0.

    Returns
    -------
    numpy.ndarray
        Upward deflection w(x) [m], same shape as ``x``.
    """
    _check_positive(length=length, tension=tension)
    if bending_stiffness < 0:
        raise ValueError(f"bending_stiffness must be >= 0, got {bending_stiffness!r}")
    a = float(load_position)
    if not 0.0 <= a <= length:
        raise ValueError(f"load_position must be in [0, {length}], got {load_position!r}")
    x_arr = np.asarray(x, dtype=float)
    if np.any((x_arr < 0) | (x_arr > length)):
        raise ValueError(f"x must lie in [0, {length}]")
    b = length - a
    left = x_arr <= a
    # linear (string) part: the tent P x (L - a) / (T L) left of the load, mirrored right of it
    tent = np.where(left, b * x_arr / length, a * (length - x_arr) / length)
    if bending_stiffness == 0.0:
        return force / tension * tent
    lam = float(np.sqrt(tension / bending_stiffness))
    # distance to the nearer end on the load's side, and the span beyond the load on the far side
    s = np.where(left, x_arr, length - x_arr)
    c = np.where(left, b, a)
    hyperbolic = _sinh_product_term(s, c, length, lam)
    return force / tension * (tent - hyperbolic)


def moving_force_on_string(
    x: ArrayLike, t: ArrayLike, length: float, tension: float, mass_per_length: float,
    speed: float, force: float, n_modes: int,
) -> NDArray[np.float64]:
    """Displacement [m] of a taut string under a constant force moving at constant speed.

    The string (tension T, mass per length rho A, length L, pinned at both ends) is at rest at
    t = 0 when a constant upward force P enters at x = 0 and moves at speed v < c,
    ``c = sqrt(T / rho A)``. Modal superposition of ``rho A w_tt - T w_xx = P delta(x - v t)``
    with ``w = sum_n q_n(t) sin(n pi x / L)`` gives (Fryba 1999, ch. 1, with the string's
    natural frequencies)::

        w(x, t) = sum_n  2 P / (rho A L) / (omega_n² - Omega_n²)
                         [sin(Omega_n t) - (Omega_n / omega_n) sin(omega_n t)] sin(n pi x / L),

        Omega_n = n pi v / L  (forcing frequency),   omega_n = n pi c / L  (natural frequency),

    valid while the force is on the string, 0 <= t <= L / v. The terms decay like 1 / n², so
    the series truncated after N modes is accurate to about ``P L / (T N)`` near the load.

    Parameters
    ----------
    x, t
        Positions [m] in [0, L] and times [s] in [0, L / v]; broadcast against each other.
    length
        Span length L [m].
    tension
        Tension T [N].
    mass_per_length
        Mass per length rho A [kg/m].
    speed
        Force speed v [m/s], 0 < v < c.
    force
        Upward force P [N].
    n_modes
        Number of modes summed.

    Returns
    -------
    numpy.ndarray
        Upward displacement w(x, t) [m], of the broadcast shape of x and t.
    """
    _check_positive(length=length, tension=tension, mass_per_length=mass_per_length, speed=speed)
    n = _mode_numbers(n_modes)
    c = np.sqrt(tension / mass_per_length)
    if speed >= c:
        raise ValueError(f"speed must be below the wave speed sqrt(T / rho A) = {c:.6g} m/s")
    x_arr, t_arr = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(t, dtype=float))
    slack = 1e-12  # relative round-off allowed past the ends (e.g. x = v t at t = L / v)
    if np.any((x_arr < -slack * length) | (x_arr > length * (1 + slack))):
        raise ValueError(f"x must lie in [0, {length}]")
    if np.any((t_arr < 0) | (t_arr > length / speed * (1 + slack))):
        raise ValueError(f"t must lie in [0, L / v] = [0, {length / speed:.6g}] s")
    shape = x_arr.shape
    xs = x_arr.ravel()
    ts = t_arr.ravel()
    out = np.zeros(xs.size)
    amplitude = 2.0 * force / (mass_per_length * length)
    # chunks of modes keep the (points x modes) work array near 4 million entries
    chunk = max(1, 4_000_000 // max(xs.size, 1))
    for start in range(0, n.size, chunk):
        nn = n[start:start + chunk]
        k = nn * np.pi / length
        big_omega = k * speed
        omega = k * c
        coefficient = amplitude / (omega**2 - big_omega**2)
        time_part = (np.sin(np.outer(ts, big_omega))
                     - (big_omega / omega) * np.sin(np.outer(ts, omega)))
        out += np.sum(coefficient * time_part * np.sin(np.outer(xs, k)), axis=1)
    return out.reshape(shape)
