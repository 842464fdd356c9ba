"""Matrices of the lumped-mass pantograph chain (seed 002 eq 3 and eq 9-10 without collector modes)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pantocat.model.pantograph import Pantograph


def pantograph_matrices(
    pantograph: Pantograph,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Mass [kg], damping [N·s/m] and stiffness [N/m] matrices of the chain, head first.

    Element ``i`` (spring and damper) joins mass ``i`` to mass ``i + 1``; the last one joins the last
    mass to the fixed base.
    """
    n = len(pantograph.masses)
    mass = np.diag(np.asarray(pantograph.masses, dtype=float))
    damping = _chain(np.asarray(pantograph.dampings, dtype=float), n)
    stiffness = _chain(np.asarray(pantograph.stiffnesses, dtype=float), n)
    return mass, damping, stiffness


def _chain(values: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    matrix = np.zeros((n, n))
    for i, value in enumerate(values):
        matrix[i, i] += value
        if i + 1 < n:
            matrix[i + 1, i + 1] += value
            matrix[i, i + 1] -= value
            matrix[i + 1, i] -= value
    return matrix


def pantograph_external_force(pantograph: Pantograph, speed: float) -> NDArray[np.float64]:
    """Constant external forces on the masses [N]: static uplift plus the aerodynamic uplift.

    Parameters
    ----------
    speed
        Train speed [m/s].
    """
    force = np.zeros(len(pantograph.masses))
    force[pantograph.force_mass_index] += pantograph.static_force
    force[pantograph.aerodynamic.mass_index] += pantograph.aerodynamic.force(speed)
    return force


def pantograph_frequency_response(pantograph: Pantograph, frequency: NDArray[np.float64]
                                  ) -> NDArray[np.complex128]:
    """Receptance matrix H(f) = [-ω² M + iω C + K]⁻¹ [m/N] of the pantograph (seed 002 eq 11).

    Returns shape (len(frequency), n, n): entry [k, i, j] is the displacement of mass i per unit
    harmonic force on mass j at ``frequency[k]`` [Hz]; [:, 0, 0] is the receptance at the head.
    Frequencies must be > 0 when the chain has no spring to the base (then H(0) is infinite).
    """
    mass, damping, stiffness = pantograph_matrices(pantograph)
    f = np.asarray(frequency, dtype=float)
    omega = 2.0 * np.pi * f
    dynamic = (-(omega**2)[:, None, None] * mass + 1j * omega[:, None, None] * damping
               + stiffness).astype(np.complex128)
    return np.asarray(np.linalg.inv(dynamic), dtype=np.complex128)


def pantograph_natural_frequencies(pantograph: Pantograph) -> NDArray[np.float64]:
    """Undamped natural frequencies [Hz] of the pantograph on its base, ascending."""
    mass, _, stiffness = pantograph_matrices(pantograph)
    scale = 1.0 / np.sqrt(np.diag(mass))
    eigenvalues = np.linalg.eigvalsh(stiffness * scale[:, None] * scale[None, :])
    return np.sqrt(np.clip(eigenvalues, 0.0, None)) / (2.0 * np.pi)
