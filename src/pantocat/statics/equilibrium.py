"""Non-linear static equilibrium of the catenary under a vertical point load or a raised pantograph.

The catenary is linear about its form-found configuration except for the droppers, which go slack
when their tension would become negative (SIA eq 15). As in the dynamic solver, a slack
dropper is the linear dropper plus a correcting force ``c_d (e_mw - e_cw)`` with
``c_d = (1 - r) T_d``, T_d the linear tension and r the compression stiffness ratio (SIA eq 16).
The static problem ``K u = f N(x) + sum_d c_d g_d`` is solved exactly by an active-set iteration
on the small system of the point force and the slack-dropper forces, using the influence columns
K⁻¹ N(x) and K⁻¹ g_d.

With pantographs, their DOFs are in static equilibrium with their uplift forces and the penalty
contact forces ``f_c = k_c (z_c - z_wire)`` at every contact point that touches (SIA eq 14),
so that a dynamic run started from this state starts in exact equilibrium of the discrete
equations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pantocat.errors import CaseError, SimulationError
from pantocat.fem.assembly import CatenarySystem
from pantocat.fem.banded import cho_solve, cholesky
from pantocat.fem.elements.beam_tensioned import hermite_shape_functions

_MAX_ITERATIONS = 200


@dataclass(frozen=True)
class StaticState:
    """Static equilibrium about the form-found configuration.

    Attributes
    ----------
    displacement
        Catenary displacement from the form-found configuration [m, rad], free DOFs.
    pantograph_displacement
        Pantograph DOFs [m; rad for a strip's roll; modal coordinates] from the nominal
        contact-wire height (empty without a pantograph).
    contact_force
        Force at each load point [N] (the penalty contact forces with pantographs; 0 where a
        point does not touch), shape (n_points,).
    slack
        Which droppers are slack, shape (n_droppers,), bool.
    slack_force
        Correcting forces c_d of the slack droppers [N] (zero elsewhere).
    """

    displacement: NDArray[np.float64]
    pantograph_displacement: NDArray[np.float64]
    contact_force: NDArray[np.float64]
    slack: NDArray[np.bool_]
    slack_force: NDArray[np.float64]


def take(vector: NDArray[np.float64], dofs: NDArray[np.int64]) -> NDArray[np.float64]:
    """vector[dofs] with 0 where a DOF is fixed (-1).

    Parameters
    ----------
    vector
        Values per free DOF (any unit), shape (n_dofs,).
    dofs
        DOF indices, -1 for a fixed DOF.

    Returns
    -------
    numpy.ndarray
        ``vector`` at ``dofs``, 0 at the fixed ones; ``dofs``' shape.
    """
    return np.where(dofs >= 0, vector[np.maximum(dofs, 0)], 0.0)


def contact_wire_element(system: CatenarySystem, x: float, wire: int = 0
                         ) -> tuple[list[int], NDArray[np.float64], NDArray[np.float64]]:
    """The element of contact wire ``wire`` at x [m]: its 4 free DOFs (-1 if fixed), the Hermite
    shape functions at x and the element's static nodal values (height [m], slope; the same for
    twin wires).

    Parameters
    ----------
    system
        The assembled catenary.
    x
        Position along the line [m].
    wire
        Contact wire index (0; 1 for the second of twin wires or of an overlap).

    Returns
    -------
    dofs : list of int
        The element's 4 DOFs (height and slope at both nodes), -1 where fixed.
    shape : numpy.ndarray
        Hermite shape functions at x, shape (4,).
    static : numpy.ndarray
        The element's static nodal values: height [m] and slope [-] at both nodes, shape (4,).
    """
    mesh = system.mesh
    e = mesh.element_at(x)
    length = mesh.node_x[e + 1] - mesh.node_x[e]
    shape = hermite_shape_functions((x - mesh.node_x[e]) / length, length)
    wire_dof = system.contact_wire_dof[wire]
    dofs = [int(wire_dof[e, 0]), int(wire_dof[e, 1]), int(wire_dof[e + 1, 0]),
            int(wire_dof[e + 1, 1])]
    static = system.contact_wire_static[wire, e:e + 2].ravel()
    return dofs, shape, static


def contact_load_vector(system: CatenarySystem, x: float, wire: int = 0) -> NDArray[np.float64]:
    """Consistent nodal load N(x) of a unit upward point force on contact wire ``wire`` at x [m].

    Parameters
    ----------
    system
        The assembled catenary.
    x
        Position of the force along the line [m].
    wire
        Contact wire index.

    Returns
    -------
    numpy.ndarray
        Nodal load per unit force [N/N for heights, N·m/N for slopes], shape (n_dofs,).
    """
    dofs, shape, _ = contact_wire_element(system, x, wire)
    load = np.zeros(system.n_dofs)
    for dof, value in zip(dofs, shape, strict=True):
        if dof >= 0:
            load[dof] += value
    return load


def static_contact_wire_height(system: CatenarySystem, x: float, wire: int = 0) -> float:
    """Form-found height [m] of contact wire ``wire`` at x (Hermite interpolation of nodal
    height and slope).

    Parameters
    ----------
    system
        The assembled catenary.
    x
        Position along the line [m].
    wire
        Contact wire index.

    Returns
    -------
    float
        The static height of the contact wire at x [m].
    """
    _, shape, static = contact_wire_element(system, x, wire)
    return float(shape @ static)


@dataclass(frozen=True)
class PantographContact:
    """Raised pantographs pressing on the contact wire at P contact points.

    Attributes
    ----------
    stiffness
        Stiffness matrix of all pantographs' DOFs [N/m], shape (n, n).
    force
        Constant external forces on those DOFs [N] (static and aerodynamic uplift), shape (n,).
    contact_stiffness
        Penalty stiffness of every contact point [N/m] (SIA eq 14).
    positions
        Position of each contact point along the line [m], shape (P,).
    wires
        Contact wire each point touches (0, or 1 with twin wires), shape (P,).
    weights
        Row c gives the vertical displacement of contact point c from the pantograph DOFs
        (``weights[c] @ u``), shape (P, n).
    pantograph_of_contact
        Pantograph index of each contact point, shape (P,).
    """

    stiffness: NDArray[np.float64]
    force: NDArray[np.float64]
    contact_stiffness: float
    positions: NDArray[np.float64]
    wires: NDArray[np.int64]
    weights: NDArray[np.float64]
    pantograph_of_contact: NDArray[np.int64]


def loaded_wires(system: CatenarySystem, x: float) -> NDArray[np.int64]:
    """The contact wires a point force at x [m] acts on: all of twin wires (shared equally),
    the lowest one at x in an overlap.

    Parameters
    ----------
    system
        The assembled catenary.
    x
        Position of the force along the line [m].

    Returns
    -------
    numpy.ndarray
        Indices of the loaded contact wires.
    """
    n_wires = system.contact_wire_dof.shape[0]
    if system.shared_contact or n_wires == 1:
        return np.arange(n_wires, dtype=np.int64)
    heights = [static_contact_wire_height(system, x, w) for w in range(n_wires)]
    return np.array([int(np.argmin(heights))], dtype=np.int64)


class StaticSolver:
    """Static solutions of one catenary system; factorizes K once and caches the dropper
    columns it has needed."""

    def __init__(self, system: CatenarySystem) -> None:
        self.system = system
        self._factor = cholesky(system.stiffness)
        # K⁻¹ (e_mw - e_cw) of each dropper the active set has made slack, by dropper index:
        # solved on demand (a dense (n_dofs, n_droppers) block for all of them cost 0.13 s and
        # 28 MB on EN 50318, 70 GB on a 60 km line, and most equilibria have no slack dropper)
        self._columns: dict[int, NDArray[np.float64]] = {}

    def with_system(self, system: CatenarySystem) -> StaticSolver:
        """A solver for ``system``, which must have the same stiffness matrix and droppers (only
        its static contact-wire geometry may differ); the factor and dropper columns are shared."""
        if system.stiffness.shape != self.system.stiffness.shape or not np.array_equal(
                system.stiffness, self.system.stiffness):
            raise ValueError("with_system needs the same stiffness matrix")
        other = object.__new__(StaticSolver)
        other.system = system
        other._factor = self._factor
        other._columns = self._columns
        return other

    def dropper_columns(self, droppers: NDArray[np.int64]) -> NDArray[np.float64]:
        """K⁻¹ (e_mw - e_cw) of the given droppers, shape (n_dofs, droppers.size); the ones not
        yet cached are solved together and kept.

        Parameters
        ----------
        droppers
            Dropper indices (into ``system.droppers``).

        Returns
        -------
        numpy.ndarray
            One column per dropper [m/N].
        """
        missing = [int(d) for d in droppers if int(d) not in self._columns]
        if missing:
            drop = self.system.droppers
            sources = np.zeros((self.system.n_dofs, len(missing)))
            for col, d in enumerate(missing):
                if drop.messenger_dof[d] >= 0:
                    sources[drop.messenger_dof[d], col] += 1.0
                if drop.contact_dof[d] >= 0:
                    sources[drop.contact_dof[d], col] -= 1.0
            solved = cho_solve(self._factor, sources)
            for col, d in enumerate(missing):
                self._columns[d] = solved[:, col].copy()
        if droppers.size == 0:
            return np.zeros((self.system.n_dofs, 0))
        return np.column_stack([self._columns[int(d)] for d in droppers])

    def solve(self, x: float, force: float) -> StaticState:
        """Equilibrium under a prescribed upward point force ``force`` [N] on the contact wire
        at x [m] (elasticity, the moving-load problem); twin contact wires share it equally."""
        wires = loaded_wires(self.system, float(x))
        return self._solve(np.full(wires.size, float(x)), wires,
                           prescribed=float(force) / wires.size)

    def solve_pantographs(self, contact: PantographContact) -> StaticState:
        """Equilibrium of the catenary and the raised pantographs of ``contact``: the contact
        forces are part of the solution, each contact point in contact or not (active set)."""
        return self._solve(contact.positions, contact.wires, contact=contact)

    def _solve(self, positions: NDArray[np.float64], wires: NDArray[np.int64],
               prescribed: float | None = None, contact: PantographContact | None = None
               ) -> StaticState:
        system = self.system
        drop = system.droppers
        slack_modelled = drop.compression_ratio < 1.0
        n_c = positions.size
        loads = np.column_stack([contact_load_vector(system, float(x), int(w))
                                 for x, w in zip(positions, wires, strict=True)])
        contact_columns = cho_solve(self._factor, loads)
        # products over the DOFs by einsum, not BLAS: OpenBLAS threads these (n, P) by (n, P)
        # products over its cores, and their start-up cost 6-7 ms a product where the cores are
        # busy, against 0.1 ms in one thread (line-profiled on EN 50318; the run is one thread)
        compliance = np.einsum("ip,iq->pq", loads, contact_columns)  # (P, P) [m/N]
        # couplings of every dropper with the contact points and with each other (all small)
        g_point = (_take_rows(contact_columns, drop.messenger_dof)
                   - _take_rows(contact_columns, drop.contact_dof))
        n_p = 0 if contact is None else contact.stiffness.shape[0]
        gap0 = np.array([system.reference_height
                         - static_contact_wire_height(system, float(x), int(w))
                         for x, w in zip(positions, wires, strict=True)])
        slack = np.zeros(drop.node.size, dtype=bool)
        touching = np.ones(n_c, dtype=bool)
        ratio = drop.compression_ratio
        for _ in range(_MAX_ITERATIONS):
            active = np.flatnonzero(slack)
            columns = self.dropper_columns(active)  # (n_dofs, active.size)
            m = n_p + n_c + active.size
            a = np.zeros((m, m))
            b = np.zeros(m)
            f_rows = slice(n_p, n_p + n_c)
            d_rows = slice(n_p + n_c, m)
            if contact is not None:
                k_c = contact.contact_stiffness
                # pantographs: K_p u_p + sum_c w_c f_c = f_ext
                a[:n_p, :n_p] = contact.stiffness
                a[:n_p, f_rows] = contact.weights.T
                b[:n_p] = contact.force
                # touching point c: f_c - k_c (w_c · u_p - N_c · u) = k_c (h_ref - z0_c)
                for c in np.flatnonzero(touching):
                    row = n_p + c
                    a[row, f_rows] = k_c * compliance[c]
                    a[row, row] += 1.0
                    a[row, :n_p] = -k_c * contact.weights[c]
                    a[row, d_rows] = k_c * np.einsum("i,id->d", loads[:, c], columns)
                    b[row] = k_c * gap0[c]
                for c in np.flatnonzero(~touching):
                    a[n_p + c, n_p + c] = 1.0
            else:
                a[f_rows, f_rows] = np.eye(n_c)
                b[f_rows] = 0.0 if prescribed is None else prescribed
            if active.size:
                g_active = (_take_rows(columns, drop.messenger_dof[active])
                            - _take_rows(columns, drop.contact_dof[active]))
                scale = ((1.0 - ratio) * drop.stiffness[active])[:, None]
                a[d_rows, f_rows] = -scale * g_point[active]
                a[d_rows, d_rows] = np.eye(active.size) - scale * g_active
                b[d_rows] = (1.0 - ratio) * drop.preload[active]
            solution = np.linalg.solve(a, b)
            up = solution[:n_p]
            f = solution[f_rows]
            c_slack = solution[d_rows]
            u = (np.einsum("ip,p->i", contact_columns, f)
                 + np.einsum("id,d->i", columns, c_slack))
            tension = drop.preload + drop.stiffness * (take(u, drop.messenger_dof)
                                                       - take(u, drop.contact_dof))
            new_slack = (tension < 0.0) & slack_modelled
            new_touching = touching
            if contact is not None:
                gap = gap0 + contact.weights @ up - np.einsum("ip,i->p", loads, u)
                new_touching = np.where(touching, f > 0.0, gap > 0.0)
            if np.array_equal(new_slack, slack) and np.array_equal(new_touching, touching):
                break
            slack, touching = new_slack, new_touching
        else:
            raise SimulationError(
                f"the static equilibrium at x = {positions[0]:g} m did not converge: the set of "
                f"slack droppers or touching contact points still changed after "
                f"{_MAX_ITERATIONS} iterations")
        if contact is not None:
            f = np.where(touching, f, 0.0)
            totals = np.bincount(contact.pantograph_of_contact, weights=f)
            if np.any(totals <= 0.0):
                raise CaseError("pantograph.static_force", f"{totals.min():.3g} N of static "
                                "contact force", "a positive static contact force: the "
                                "pantograph does not reach the contact wire in static "
                                "equilibrium (check the static and aerodynamic forces and the "
                                "contact-wire height)")
        slack_force = np.zeros(drop.node.size)
        slack_force[active] = c_slack
        return StaticState(displacement=u, pantograph_displacement=up, contact_force=f,
                           slack=slack, slack_force=slack_force)


def _take_rows(matrix: NDArray[np.float64], dofs: NDArray[np.int64]) -> NDArray[np.float64]:
    rows = matrix[np.maximum(dofs, 0)]
    rows[dofs < 0] = 0.0
    return rows
