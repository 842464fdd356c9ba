"""Non-linear static equilibrium of the catenary under a vertical point load or a raised pantograph.

The catenary is linear about its form-found configuration except for the droppers, which go slack
when their tension would become negative (seed 002 eq 15). As in the dynamic solver, a slack
dropper is the linear dropper plus a correcting force ``c_d (e_mw - e_cw)`` with
``c_d = (1 - r) T_d``, T_d the linear tension and r the compression stiffness ratio (seed 002 eq 16).
The static problem ``K u = f N(x) + sum_d c_d g_d`` is solved exactly by an active-set iteration
on the small system of the point force and the slack-dropper forces, using the influence columns
K⁻¹ N(x) and K⁻¹ g_d.

With a pantograph, its chain is in static equilibrium with its uplift force and the penalty
contact force ``f = k_c (z_head - z_wire)`` (seed 002 eq 14), so that a dynamic run started from
this state starts in exact equilibrium of the discrete equations.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from pantocat.errors import CaseError, SimulationError
from pantocat.fem.assembly import CatenarySystem
from pantocat.fem.banded import cho_solve, cholesky
from pantocat.fem.elements.beam_tensioned import hermite_shape_functions
from pantocat.fem.mesh import CW_THETA, CW_W

_MAX_ITERATIONS = 200


@dataclass(frozen=True)
class StaticState:
    """Static equilibrium about the form-found configuration.

    Attributes
    ----------
    displacement
        Catenary displacement from the form-found configuration [m, rad], free DOFs.
    pantograph_displacement
        Pantograph mass positions above the nominal contact-wire height [m] (empty without one).
    contact_force
        Force at the load point [N] (the penalty contact force with a pantograph).
    slack
        Which droppers are slack, shape (n_droppers,), bool.
    slack_force
        Correcting forces c_d of the slack droppers [N] (zero elsewhere).
    """

    displacement: NDArray[np.float64]
    pantograph_displacement: NDArray[np.float64]
    contact_force: float
    slack: NDArray[np.bool_]
    slack_force: NDArray[np.float64]


def take(vector: NDArray[np.float64], dofs: NDArray[np.int64]) -> NDArray[np.float64]:
    """vector[dofs] with 0 where a DOF is fixed (-1)."""
    return np.where(dofs >= 0, vector[np.maximum(dofs, 0)], 0.0)


def contact_wire_element(system: CatenarySystem, x: float
                         ) -> tuple[list[int], NDArray[np.float64], NDArray[np.float64]]:
    """The contact-wire element at x [m]: its 4 free DOFs (-1 if fixed), the Hermite shape
    functions at x and the element's static nodal values (height [m], slope)."""
    mesh = system.mesh
    e = mesh.element_at(x)
    length = mesh.node_x[e + 1] - mesh.node_x[e]
    shape = hermite_shape_functions((x - mesh.node_x[e]) / length, length)
    dofs = [int(system.dof_of[e, CW_W]), int(system.dof_of[e, CW_THETA]),
            int(system.dof_of[e + 1, CW_W]), int(system.dof_of[e + 1, CW_THETA])]
    static = system.contact_wire_static[e:e + 2].ravel()
    return dofs, shape, static


def contact_load_vector(system: CatenarySystem, x: float) -> NDArray[np.float64]:
    """Consistent nodal load N(x) of a unit upward point force on the contact wire at x [m]."""
    dofs, shape, _ = contact_wire_element(system, x)
    load = np.zeros(system.n_dofs)
    for dof, value in zip(dofs, shape, strict=True):
        if dof >= 0:
            load[dof] += value
    return load


def static_contact_wire_height(system: CatenarySystem, x: float) -> float:
    """Form-found contact-wire height [m] at x (Hermite interpolation of nodal height and slope)."""
    _, shape, static = contact_wire_element(system, x)
    return float(shape @ static)


class StaticSolver:
    """Static solutions of one catenary system; factorizes K once and caches dropper columns."""

    def __init__(self, system: CatenarySystem) -> None:
        self.system = system
        self._factor = cholesky(system.stiffness)

    def with_system(self, system: CatenarySystem) -> StaticSolver:
        """A solver for ``system``, which must have the same stiffness matrix and droppers (only
        its static contact-wire geometry may differ); the factor and dropper columns are shared."""
        if system.stiffness.shape != self.system.stiffness.shape or not np.array_equal(
                system.stiffness, self.system.stiffness):
            raise ValueError("with_system needs the same stiffness matrix")
        other = object.__new__(StaticSolver)
        other.system = system
        other._factor = self._factor
        if "dropper_columns" in self.__dict__:
            other.__dict__["dropper_columns"] = self.__dict__["dropper_columns"]
        return other

    @cached_property
    def dropper_columns(self) -> NDArray[np.float64]:
        """K⁻¹ (e_mw - e_cw) for every dropper, shape (n_dofs, n_droppers)."""
        drop = self.system.droppers
        sources = np.zeros((self.system.n_dofs, drop.node.size))
        cols = np.arange(drop.node.size)
        has_mw, has_cw = drop.messenger_dof >= 0, drop.contact_dof >= 0
        sources[drop.messenger_dof[has_mw], cols[has_mw]] += 1.0
        sources[drop.contact_dof[has_cw], cols[has_cw]] -= 1.0
        return cho_solve(self._factor, sources)

    def solve(self, x: float, force: float | None = None,
              pantograph: tuple[NDArray[np.float64], NDArray[np.float64], float] | None = None,
              ) -> StaticState:
        """Equilibrium under a point force at x, or against a raised pantograph at x.

        Parameters
        ----------
        x
            Load position along the line [m].
        force
            Prescribed upward force [N] on the contact wire (elasticity).
        pantograph
            ``(stiffness matrix [N/m], external force vector [N], contact stiffness [N/m])`` of a
            pantograph pressing at x; then the contact force is part of the solution.
        """
        system = self.system
        drop = system.droppers
        slack_modelled = drop.compression_ratio < 1.0
        load = contact_load_vector(system, x)
        contact_column = cho_solve(self._factor, load)
        compliance = float(load @ contact_column)
        columns = self.dropper_columns if slack_modelled else np.zeros((system.n_dofs, 0))
        # couplings of every dropper with the point load and with each other (all small)
        g_point = take(contact_column, drop.messenger_dof) - take(contact_column,
                                                                    drop.contact_dof)
        n_p = 0 if pantograph is None else pantograph[0].shape[0]
        gap0 = 0.0
        if pantograph is not None:
            gap0 = system.reference_height - static_contact_wire_height(system, x)
        slack = np.zeros(drop.node.size, dtype=bool)
        ratio = drop.compression_ratio
        for _ in range(_MAX_ITERATIONS):
            active = np.flatnonzero(slack)
            m = n_p + 1 + active.size
            a = np.zeros((m, m))
            b = np.zeros(m)
            f_row = n_p
            if pantograph is not None:
                k_p, f_ext, k_c = pantograph
                a[:n_p, :n_p] = k_p
                a[0, f_row] = 1.0
                b[:n_p] = f_ext
                # f - k_c (u_head - N·u) = k_c (h_ref - z0)
                a[f_row, f_row] = 1.0 + k_c * compliance
                a[f_row, 0] = -k_c
                a[f_row, f_row + 1:] = k_c * (load @ columns[:, active])
                b[f_row] = k_c * gap0
            else:
                a[f_row, f_row] = 1.0
                b[f_row] = 0.0 if force is None else force
            if active.size:
                g_active = (_take_rows(columns[:, active], drop.messenger_dof[active])
                            - _take_rows(columns[:, active], drop.contact_dof[active]))
                scale = ((1.0 - ratio) * drop.stiffness[active])[:, None]
                a[f_row + 1:, f_row] = -scale[:, 0] * g_point[active]
                a[f_row + 1:, f_row + 1:] = np.eye(active.size) - scale * g_active
                b[f_row + 1:] = (1.0 - ratio) * drop.preload[active]
            solution = np.linalg.solve(a, b)
            up = solution[:n_p]
            f = float(solution[f_row])
            c = solution[f_row + 1:]
            u = f * contact_column + columns[:, active] @ c
            tension = drop.preload + drop.stiffness * (take(u, drop.messenger_dof)
                                                       - take(u, drop.contact_dof))
            new_slack = (tension < 0.0) & slack_modelled
            if np.array_equal(new_slack, slack):
                break
            slack = new_slack
        else:
            raise SimulationError(
                f"the static equilibrium at x = {x:g} m did not converge: the set of slack "
                f"droppers still changed after {_MAX_ITERATIONS} iterations")
        if pantograph is not None and f <= 0.0:
            raise CaseError("pantograph.static_force", f"{f:.3g} N of static contact force",
                            "a positive static contact force: the pantograph does not reach the "
                            "contact wire in static equilibrium (check the static and "
                            "aerodynamic forces and the contact-wire height)")
        slack_force = np.zeros(drop.node.size)
        slack_force[active] = c
        return StaticState(displacement=u, pantograph_displacement=up, contact_force=f,
                           slack=slack, slack_force=slack_force)


def _take_rows(matrix: NDArray[np.float64], dofs: NDArray[np.int64]) -> NDArray[np.float64]:
    rows = matrix[np.maximum(dofs, 0)]
    rows[dofs < 0] = 0.0
    return rows
