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
    """Constant external forces on the masses [N]: static uplift plus aerodynamic c·v².

    Parameters
    ----------
    speed
        Train speed [m/s].
    """
    force = np.zeros(len(pantograph.masses))
    force[pantograph.force_mass_index] += pantograph.static_force
    force[pantograph.aerodynamic.mass_index] += pantograph.aerodynamic.coefficient * speed**2
    return force
