"""From a case to a recorded simulation: the Model -> System -> Result pipeline.

``prepare`` builds everything that does not change during the run (mesh, form finding, assembled
and factorized matrices, influence columns, initial static equilibrium); ``integrate`` runs the
compiled time loop in chunks, so that a progress bar can follow it; ``simulate`` does both and
returns an :class:`xarray.Dataset`.
"""

from __future__ import annotations

import dataclasses
import time as _time
import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from pantocat import __version__
from pantocat.dynamics import _kernels as kernels
from pantocat.dynamics import window as _window
from pantocat.dynamics.conventions import add_static_geometry, apply_conventions
from pantocat.dynamics.domain import shift_result, trim_case, trimmed_domain
from pantocat.dynamics.feasibility import check_runnable
from pantocat.dynamics.pantograph import (
    contact_weight_table,
    head_dof_count,
    pantograph_dof_count,
    pantograph_dof_names,
    pantograph_external_force,
    pantograph_matrices,
    rigid_translation,
)
from pantocat.errors import CaseErrors, SimulationError
from pantocat.fem.assembly import CatenarySystem
from pantocat.fem.elements.beam_tensioned import hermite_shape_functions
from pantocat.fem.mesh import CW2_THETA, CW2_W, CW_THETA, CW_W, MW_THETA, MW_W
from pantocat.model.case import Case, dump_case
from pantocat.statics.equilibrium import (
    PantographContact,
    StaticSolver,
    StaticState,
    contact_wire_element,
)
from pantocat.statics.form_finding import StaticConfiguration
from pantocat.system.integrators import IntegratorCoefficients
from pantocat.system.shared import SharedSystem, prepare_shared, shared_key

COLUMN_TOLERANCE = 1e-17
"""Influence columns are cut where they fall below this fraction of their peak (round-off level)."""

CHUNK_STEPS = 500
"""Time steps per call of the compiled loop (progress granularity)."""


@dataclass
class PreparedRun:
    """Everything the time loop needs, built once per case."""

    case: Case
    system: CatenarySystem
    configuration: StaticConfiguration
    initial: StaticState
    coefficients: IntegratorCoefficients
    operator: kernels.LinearOperator
    line: kernels.ContactLine
    points: kernels.ContactPoints
    contact_strip: NDArray[np.int64]  # (P,) strip of each contact point (0 without a pan head)
    droppers: kernels.DropperOps
    pantograph: kernels.PantographOps
    n_steps: int
    moving_force: float | None
    # (n_pantographs,) the base springs' preload [N] on each frame ("contact" convention)
    base_preload: NDArray[np.float64] = dataclasses.field(
        default_factory=lambda: np.zeros(0))

    @property
    def record_every(self) -> int:
        return self.case.run.record_every

    @property
    def contact_pantograph(self) -> NDArray[np.int64]:
        """Pantograph of each contact point, shape (P,)."""
        return self.points.pantograph


_OPERATORS: weakref.WeakKeyDictionary[SharedSystem, tuple[kernels.LinearOperator,
                                                          kernels.DropperOps]] = (
    weakref.WeakKeyDictionary())


def time_loop_operators(shared: SharedSystem
                        ) -> tuple[kernels.LinearOperator, kernels.DropperOps]:
    """The compiled loop's operators built from a shared system's factor: the scaled factor and
    mass rows of the time step, and the dropper influence columns. Built once per shared system
    (kept while it lives) and reused by every run prepared with it.

    Parameters
    ----------
    shared
        From :func:`pantocat.system.shared.prepare_shared`.

    Returns
    -------
    tuple of LinearOperator and DropperOps
        The kernel's linear operator and dropper operators.
    """
    cached = _OPERATORS.get(shared)
    if cached is not None:
        return cached
    system, coefficients = shared.system, shared.coefficients
    p, q = coefficients.effective_scalars(system.damping_alpha, system.damping_beta)
    coef = np.array([
        coefficients.a0, coefficients.a1, coefficients.a2, coefficients.a3, coefficients.a4,
        coefficients.a5, coefficients.alpha, system.damping_alpha, system.damping_beta, p, q,
        coefficients.dt, coefficients.gamma,
    ])
    operator = kernels.linear_operator(shared.factor, system.mass, coef, shared.effective_matrix)
    drop = system.droppers
    starts, ptr, values = kernels.dropper_columns(operator, drop.messenger_dof, drop.contact_dof,
                                                  COLUMN_TOLERANCE)
    droppers = kernels.DropperOps(
        mw_dof=drop.messenger_dof, cw_dof=drop.contact_dof, stiffness=drop.stiffness,
        preload=drop.preload, col_start=starts, col_ptr=ptr, col_val=values,
        compression_ratio=float(drop.compression_ratio),
        slack_modelled=bool(drop.compression_ratio < 1.0), rayleigh_beta=float(system.damping_beta),
    )
    _OPERATORS[shared] = (operator, droppers)
    return operator, droppers


def contact_wire_offset_at_nodes(node_x: NDArray[np.float64], position: NDArray[np.float64],
                                 offset: NDArray[np.float64]) -> NDArray[np.float64]:
    """Height offset [m] and slope offset [-] of the contact wire at every node, shape (n, 2).

    ``offset`` [m] is given at increasing ``position`` [m] and interpolated linearly (held
    constant beyond the ends); the slope is the derivative of that interpolant at the nodes
    (central differences of the node values).

    Parameters
    ----------
    node_x
        Mesh node positions [m].
    position
        Positions of the given offsets [m], strictly increasing, at least 2.
    offset
        Vertical offset of the contact wire at ``position`` [m].

    Returns
    -------
    numpy.ndarray
        Height offset [m] and slope offset [-] at every node, shape (n_nodes, 2).

    Raises
    ------
    ValueError
        When the arrays are malformed, not finite, or the positions do not increase.
    """
    position = np.asarray(position, dtype=float)
    offset = np.asarray(offset, dtype=float)
    if position.ndim != 1 or position.shape != offset.shape or position.size < 2:
        raise ValueError("position and offset must be 1-D arrays of equal length >= 2")
    if not np.all(np.diff(position) > 0):
        raise ValueError("offset positions must be strictly increasing")
    if not (np.isfinite(position).all() and np.isfinite(offset).all()):
        raise ValueError("offset positions and values must be finite")
    dz = np.interp(node_x, position, offset)
    return np.column_stack([dz, np.gradient(dz, node_x)])


def contact_points(case: Case, n_steps: int) -> tuple[kernels.ContactPoints, NDArray[np.int64]]:
    """Where the train's pantographs touch the wire, and with which weights on their DOFs.

    One point per pantograph, collector strip and contact wire: pantograph p
    (``train.pantograph_distances`` [p] behind the leading one) and strip s
    (``PanHead.strip_offsets`` [s] ahead of the pantograph's centre) touch at
    ``offset = strip offset - distance`` from the reference position. The lateral position is
    the stagger there (:meth:`Catenary.stagger_at`; twin contact wires at ± half their spacing
    from it), which sets the point's weights on the strip's heave, roll and modes at every time
    step.

    Parameters
    ----------
    case
        The case (train, pantograph, catenary stagger [m], run).
    n_steps
        Number of time steps (the weights follow the stagger at every step).

    Returns
    -------
    points : pantocat.dynamics._kernels.ContactPoints
        Each point's offset from the reference position [m], wire, pantograph, DOFs and
        weights (per step where the stagger moves the point).
    strip : numpy.ndarray
        The collector strip of each point (0 without a pan head).
    """
    panto = case.pantograph
    run = case.run
    catenary = case.catenary
    n_dof = pantograph_dof_count(panto)
    strip_offsets = panto.head.strip_offsets() if panto.head is not None else (0.0,)
    n_wires = catenary.contact_wires
    triples = [(p, s, w) for p in range(len(case.train.pantograph_distances))
               for s in range(len(strip_offsets)) for w in range(n_wires)]
    pairs = [(p, s) for p, s, _ in triples]
    wire = np.array([w for _, _, w in triples], dtype=np.int64)
    offset = np.array([strip_offsets[s] - case.train.pantograph_distances[p] for p, s in pairs])
    # lateral offset of each wire from the stagger line: two wires at -/+ half their separation
    wire_shift = (wire - (n_wires - 1) / 2.0) * catenary.contact_wire_separation
    table_dofs = []
    weights = []
    if panto.head is None:
        step_lateral = np.zeros((1, offset.size))
    else:
        steps = np.arange(n_steps + 1)
        x = run.start_position + run.speed * (steps * run.time_step)
        step_lateral = catenary.stagger_at(x[:, None] + offset[None, :]) + wire_shift
        if np.all(step_lateral == step_lateral[:1]):
            step_lateral = step_lateral[:1]
    for c, (p, s) in enumerate(pairs):
        dofs, table = contact_weight_table(panto, s, step_lateral[:, c])
        table_dofs.append(dofs + p * n_dof)
        weights.append(table)
    points = kernels.ContactPoints(
        offset=offset, wire=wire, pantograph=np.array([p for p, _ in pairs], dtype=np.int64),
        dofs=np.ascontiguousarray(np.stack(table_dofs)),
        weights=np.ascontiguousarray(np.stack(weights, axis=1)))
    return points, np.array([s for _, s in pairs], dtype=np.int64)


def contact_weight_matrix(points: kernels.ContactPoints, n_dofs: int, k: int
                          ) -> NDArray[np.float64]:
    """Dense weights of the contact points on the ``n_dofs`` pantograph DOFs at step k, shape
    (P, n_dofs): row c gives point c's vertical position ``w_c @ u_p``.

    Parameters
    ----------
    points
        The contact points (:func:`contact_points`).
    n_dofs
        Number of pantograph DOFs of the train.
    k
        Time step index (ignored when the weights do not change with the step).

    Returns
    -------
    numpy.ndarray
        The weights [m per m or rad of the DOFs], shape (P, n_dofs).
    """
    row = k if points.weights.shape[0] > 1 else 0
    weights = np.zeros((points.offset.size, n_dofs))
    for c in range(points.offset.size):
        used = points.dofs[c] >= 0
        weights[c, points.dofs[c][used]] = points.weights[row, c][used]
    return weights


def train_matrices(case: Case) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                        NDArray[np.float64], NDArray[np.float64]]:
    """Mass, damping, stiffness (block diagonal, one block per pantograph of the train) and
    the constant external force of all pantographs (static and aerodynamic uplift).

    Parameters
    ----------
    case
        The case (its pantograph, the train's pantograph count and the speed [m/s]).

    Returns
    -------
    mass, damping, stiffness : numpy.ndarray
        Matrices of all pantographs' DOFs [kg, N·s/m, N/m], shape (n, n).
    force : numpy.ndarray
        Constant external force on each DOF [N], shape (n,).
    """
    n_panto = len(case.train.pantograph_distances)
    blocks = pantograph_matrices(case.pantograph)
    eye = np.eye(n_panto)
    mass, damping, stiffness = (np.asarray(np.kron(eye, block), dtype=np.float64)
                                for block in blocks)
    force = np.tile(pantograph_external_force(case.pantograph, case.run.speed), n_panto)
    return mass, damping, stiffness, force


PRELOAD_TOLERANCE_N = 1e-6
"""The contact convention's static contact force at rest matches static_force to this [N]."""


def base_preload(case: Case, solver: StaticSolver, contact: PantographContact
                 ) -> NDArray[np.float64]:
    """The constant force [N] the base spring's reference length puts on each pantograph's
    frame under the ``"contact"`` static-force convention (zero under ``"unstretched"``).

    The base spring (the chain's last, stiffness k_b, frame to roof) pulls the frame with
    -k_b (z - z_ref); with z_ref = 0 (``"unstretched"``) the static contact force at rest is the
    static force minus k_b z_frame. The ``"contact"`` convention chooses z_ref so that, with the
    train at rest at the run's start position (static uplift only, no aerodynamic force), each
    pantograph's static contact force summed over its contact points equals ``static_force``.
    The preload k_b z_ref per pantograph is found by Newton steps on the static equilibrium of
    the catenary and the pantographs (linear while the sets of slack droppers and touching
    points stay the same, so one or two steps).

    Parameters
    ----------
    case
        The case (its pantograph, train and run).
    solver
        The static solver of the run's catenary (with any contact-wire offset).
    contact
        The raised pantographs at the start position (its ``force`` is replaced here).

    Returns
    -------
    numpy.ndarray
        Force on every pantograph DOF [N], shape (n,): k_b z_ref on each frame, else 0.

    Raises
    ------
    SimulationError
        When the Newton steps do not reach the static force.
    """
    pantograph = case.pantograph
    n_panto = len(case.train.pantograph_distances)
    n_dof = pantograph_dof_count(pantograph)
    preload = np.zeros(n_panto * n_dof)
    if pantograph.static_force_convention != "contact" or pantograph.stiffnesses[-1] == 0.0:
        return preload
    frame = np.arange(n_panto) * n_dof + n_dof - 1
    rest = np.zeros(n_dof)
    rest[head_dof_count(pantograph) + pantograph.force_mass_index] = pantograph.static_force
    rest = np.tile(rest, n_panto)

    def totals(load: NDArray[np.float64]) -> NDArray[np.float64]:
        force = rest.copy()
        force[frame] += load
        state = solver.solve_pantographs(dataclasses.replace(contact, force=force))
        return np.asarray(np.bincount(contact.pantograph_of_contact,
                                      weights=state.contact_force, minlength=n_panto),
                          dtype=np.float64)

    load = np.zeros(n_panto)
    for _ in range(10):
        current = totals(load)
        residual = pantograph.static_force - current
        if np.max(np.abs(residual)) < PRELOAD_TOLERANCE_N:
            preload[frame] = load
            return preload
        jacobian = np.column_stack([totals(load + np.eye(n_panto)[j]) - current
                                    for j in range(n_panto)])
        load = load + np.linalg.solve(jacobian, residual)
    raise SimulationError("the base-spring preload of the 'contact' static-force convention did "
                          "not converge: the static contact force at rest does not reach "
                          f"static_force = {pantograph.static_force:g} N")


def prepare(case: Case, moving_force: float | None = None, shared: SharedSystem | None = None,
            contact_wire_offset: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
            aerodynamic_force: NDArray[np.float64] | None = None,
            base_motion: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
            ) -> PreparedRun:
    """Build the time-loop operators and the initial static equilibrium of ``case``.

    Parameters
    ----------
    case
        The case to run (SI units throughout: lengths [m], speed [m/s], forces [N], time [s]).
    moving_force
        If given, a constant vertical force [N] (positive upwards) moves along the contact wire
        instead of the pantograph (the moving-load verification problem); the pantograph is then
        not integrated and its recorded signals stay zero.
    shared
        Matrices and factor from :func:`pantocat.system.shared.prepare_shared` for a case with
        the same :func:`pantocat.system.shared.shared_key`; built here when omitted.
    contact_wire_offset
        ``(position [m], offset [m])``: a vertical offset of the contact wire's static height
        (a geometric irregularity of the wire, or the wear offset dz of Vo Van 2014 eq 3.2). It
        changes the contact gap and the initial equilibrium, not the matrices: the linear model
        about the form-found configuration is kept (offsets of millimetres to centimetres).
    aerodynamic_force
        An extra vertical force [N] on each pantograph's aerodynamic mass at every time step,
        shape (n_steps + 1,) or (n_steps + 1, n_pantographs): the random aerodynamic force of
        Vo Van 2014 §3.3 (e.g. from :func:`pantocat.variability.random_signals.synthesize`) around
        the mean of the pantograph's aerodynamic law. The static equilibrium uses its value at
        t = 0.
    base_motion
        ``(displacement [m], velocity [m/s])`` of each pantograph's base (the roof under it,
        absolute, positive up) at every time step, shape (n_steps + 1,) or
        (n_steps + 1, n_pantographs) each, at rest at t = 0 (the static equilibrium is the one
        on a still roof). The base springs and dampers then pull the pantograph with
        K t z_b + C t z_b' (t the rigid translation,
        :func:`pantocat.dynamics.pantograph.rigid_translation`): exact for the linear chain,
        whose DOFs stay absolute (Carnicero 2012 §4; the coupling is one-way, see
        :mod:`pantocat.vehicle.dynamics`).

    Returns
    -------
    PreparedRun
        The operators, the contact points and the initial static state, ready for
        :func:`integrate`.

    Raises
    ------
    CaseErrors
        When the case's fields are inconsistent or the solver cannot run it
        (:func:`pantocat.dynamics.feasibility.check_runnable`).
    ValueError
        When ``shared`` was built for another catenary, element length, time step or
        integrator, or a moving force is asked for on a line with an overlap.
    """
    check_runnable(case)
    if shared is None:
        shared = prepare_shared(case)
    else:
        if shared_key(case) != shared.key:
            raise ValueError("the case does not match the shared system: its catenary, element "
                             "length, time step or integrator differ")
    run = case.run
    system = shared.system
    solver = shared.static_solver
    if contact_wire_offset is not None:
        offset = contact_wire_offset_at_nodes(system.mesh.node_x, *contact_wire_offset)
        system = dataclasses.replace(system,
                                     contact_wire_static=system.contact_wire_static + offset[None])
        solver = solver.with_system(system)
    coefficients = shared.coefficients

    n_wires = system.contact_wire_dof.shape[0]
    if moving_force is not None and not system.shared_contact:
        raise ValueError("a moving force runs on a line with one contact wire or twin wires, "
                         "not through an overlap")
    line = kernels.ContactLine(
        node_x=system.mesh.node_x.copy(),
        cw_dof=np.ascontiguousarray(system.contact_wire_dof),
        cw_static=np.ascontiguousarray(system.contact_wire_static),
        reference_height=float(system.reference_height), speed=float(run.speed),
        start_position=float(run.start_position), contact_stiffness=float(run.contact_stiffness),
        # a moving force is shared by twin contact wires, as in the static solution
        moving_force=0.0 if moving_force is None else float(moving_force) / n_wires,
        column_tolerance=COLUMN_TOLERANCE, moving_load=moving_force is not None,
    )
    mass_p, damping_p, stiffness_p, force_p = train_matrices(case)
    force_rows = force_p[None, :]
    if aerodynamic_force is not None:
        force_rows = _with_aerodynamic_force(case, force_p, aerodynamic_force)
        force_p = force_rows[0]
    if base_motion is not None:
        force_rows = _with_base_motion(case, force_rows, stiffness_p, damping_p, base_motion)

    if moving_force is None:
        points, point_strip = contact_points(case, run.n_steps)
        contact = PantographContact(
            stiffness=stiffness_p, force=force_p, contact_stiffness=run.contact_stiffness,
            positions=run.start_position + points.offset, wires=points.wire,
            weights=contact_weight_matrix(points, mass_p.shape[0], 0),
            pantograph_of_contact=points.pantograph)
        preload = base_preload(case, solver, contact)
        if np.any(preload != 0.0):  # the base springs' reference lengths
            force_p = force_p + preload
            force_rows = force_rows + preload[None, :]
            contact = dataclasses.replace(contact, force=force_p)
        initial = solver.solve_pantographs(contact)
    else:  # one point per contact wire, no pantograph
        preload = np.zeros(mass_p.shape[0])
        points = kernels.ContactPoints(offset=np.zeros(n_wires),
                                       wire=np.arange(n_wires, dtype=np.int64),
                                       pantograph=np.zeros(n_wires, dtype=np.int64),
                                       dofs=np.full((n_wires, 1), -1, np.int64),
                                       weights=np.zeros((1, n_wires, 1)))
        point_strip = np.zeros(n_wires, dtype=np.int64)
        initial = solver.solve(run.start_position, force=moving_force)
        initial = StaticState(initial.displacement, np.zeros(mass_p.shape[0]),
                              initial.contact_force, initial.slack, initial.slack_force)
    s_p = coefficients.a0 * mass_p + (1 + coefficients.alpha) * (
        coefficients.a1 * damping_p + stiffness_p)
    s_p_inv = np.asarray(np.linalg.inv(s_p), dtype=np.float64)
    pantograph = kernels.PantographOps(mass_p, damping_p, stiffness_p, s_p_inv,
                                       np.ascontiguousarray(force_rows))
    operator, droppers = time_loop_operators(shared)
    return PreparedRun(case, system, shared.configuration, initial, coefficients,
                       operator, line, points, point_strip,
                       droppers, pantograph, run.n_steps, moving_force,
                       _frame_values(case, preload))


def _frame_values(case: Case, per_dof: NDArray[np.float64]) -> NDArray[np.float64]:
    """The entries of a train's pantograph DOF vector on each pantograph's frame (last mass)."""
    n_dof = pantograph_dof_count(case.pantograph)
    return np.asarray(per_dof[n_dof - 1::n_dof], dtype=float)


def _with_aerodynamic_force(case: Case, force: NDArray[np.float64],
                            extra: NDArray[np.float64]) -> NDArray[np.float64]:
    """The external force of every DOF at every step: ``force`` plus ``extra`` on each
    pantograph's aerodynamic mass (see :func:`prepare`)."""
    n_panto = len(case.train.pantograph_distances)
    extra = np.asarray(extra, dtype=float)
    if extra.ndim == 1:
        extra = np.repeat(extra[:, None], n_panto, axis=1)
    rows = case.run.n_steps + 1
    if extra.shape != (rows, n_panto) or not np.isfinite(extra).all():
        raise ValueError(f"aerodynamic_force must be finite with shape ({rows},) or "
                         f"({rows}, {n_panto}) (one value per time step and pantograph), got "
                         f"{extra.shape}")
    n_dof = pantograph_dof_count(case.pantograph)
    mass = head_dof_count(case.pantograph) + case.pantograph.aerodynamic.mass_index
    table = np.repeat(force[None, :], rows, axis=0)
    for p in range(n_panto):
        table[:, p * n_dof + mass] += extra[:, p]
    return table


def _with_base_motion(case: Case, force: NDArray[np.float64], stiffness: NDArray[np.float64],
                      damping: NDArray[np.float64],
                      motion: tuple[NDArray[np.float64], NDArray[np.float64]]
                      ) -> NDArray[np.float64]:
    """The external force table with each pantograph's base motion added (see
    :func:`prepare`)."""
    n_panto = len(case.train.pantograph_distances)
    rows = case.run.n_steps + 1
    columns = []
    for name, values in zip(("displacement", "velocity"), motion, strict=True):
        table = np.asarray(values, dtype=float)
        if table.ndim == 1:
            table = np.repeat(table[:, None], n_panto, axis=1)
        if table.shape != (rows, n_panto) or not np.isfinite(table).all():
            raise ValueError(f"base_motion {name} must be finite with shape ({rows},) or "
                             f"({rows}, {n_panto}), got {table.shape}")
        columns.append(table)
    displacement, velocity = columns
    if np.any(np.abs(displacement[0]) > 1e-9) or np.any(np.abs(velocity[0]) > 1e-9):
        raise ValueError("base_motion must start at rest (zero displacement and velocity at "
                         "t = 0): the initial equilibrium is on a still roof")
    t = rigid_translation(case.pantograph)
    n_dof = t.size
    out = np.repeat(force[:1], rows, axis=0) if force.shape[0] == 1 else force.copy()
    for p in range(n_panto):
        block = slice(p * n_dof, (p + 1) * n_dof)
        k_t = stiffness[block, block] @ t
        c_t = damping[block, block] @ t
        out[:, block] += displacement[:, p:p + 1] * k_t[None] + velocity[:, p:p + 1] * c_t[None]
    return out


def _initial_state(prepared: PreparedRun) -> kernels.State:
    n = prepared.system.n_dofs
    n_p = prepared.pantograph.mass.shape[0]
    initial = prepared.initial
    positions = prepared.case.run.start_position + prepared.points.offset
    mesh = prepared.system.mesh
    return kernels.State(
        u=initial.displacement.copy(), v=np.zeros(n), a=np.zeros(n),
        up=initial.pantograph_displacement.astype(float).copy(), vp=np.zeros(n_p),
        ap=np.zeros(n_p),
        slack_force=initial.slack_force.copy(), slack=initial.slack.astype(np.int8),
        scalars=np.zeros(1),
        contact_force=initial.contact_force.astype(float).copy(),
        contact_active=(initial.contact_force > 0).astype(np.int64),
        contact_element=np.array([mesh.element_at(float(x)) for x in positions], dtype=np.int64),
        prev_shape=np.array([contact_wire_element(prepared.system, float(x), int(w))[1]
                             for x, w in zip(positions, prepared.points.wire, strict=True)]),
    )


def _workspace(prepared: PreparedRun) -> kernels.Workspace:
    n = prepared.system.n_dofs
    n_d = prepared.droppers.mw_dof.size
    n_p = prepared.pantograph.mass.shape[0]
    n_c = prepared.points.offset.size
    return kernels.Workspace(
        rhs=np.zeros(n), source=np.zeros(n), node_cols=np.zeros((2 * n_c, 2, n)),
        node_win=np.zeros((2 * n_c, 2, 2), dtype=np.int64),
        node_of_slot=np.full(2 * n_c, -1, dtype=np.int64),
        t_corr=np.zeros(n_d), g_wc=np.zeros((n_d, n_c)), active=np.zeros(n_d, dtype=np.int64),
        small_a=np.zeros((n_d + n_c, n_d + n_c)), small_b=np.zeros(n_d + n_c),
        rhs_p=np.zeros(n_p), up_free=np.zeros(n_p),
    )


def sensor_elements(prepared: PreparedRun) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """DOFs (w, theta at both nodes of the element; -1 where fixed) and Hermite shape functions
    of every virtual sensor of the case, shapes (n_sensors, 4).

    Parameters
    ----------
    prepared
        The prepared run.

    Returns
    -------
    dofs : numpy.ndarray
        Height and slope DOFs at both nodes of each sensor's element (-1 where fixed).
    shapes : numpy.ndarray
        Hermite shape functions at each sensor's position.
    """
    system = prepared.system
    mesh = system.mesh
    sensors = prepared.case.sensors
    dofs = np.full((len(sensors), 4), -1, dtype=np.int64)
    shapes = np.zeros((len(sensors), 4))
    for i, sensor in enumerate(sensors):
        w_comp, theta_comp = {"contact": (CW_W, CW_THETA), "messenger": (MW_W, MW_THETA),
                              "contact2": (CW2_W, CW2_THETA)}[sensor.wire]
        e = mesh.element_at(sensor.position)
        length = mesh.node_x[e + 1] - mesh.node_x[e]
        xi = min(max((sensor.position - mesh.node_x[e]) / length, 0.0), 1.0)
        shapes[i] = hermite_shape_functions(xi, length)
        dofs[i] = [system.dof_of[e, w_comp], system.dof_of[e, theta_comp],
                   system.dof_of[e + 1, w_comp], system.dof_of[e + 1, theta_comp]]
    return dofs, shapes


def _recorder(prepared: PreparedRun) -> kernels.Recorder:
    n_rec = prepared.n_steps // prepared.record_every + 1
    n_p = prepared.pantograph.mass.shape[0]
    n_s = prepared.system.support_contact_dof.size
    n_d = prepared.droppers.mw_dof.size
    n_c = prepared.points.offset.size
    sensor_dofs, sensor_shape = sensor_elements(prepared)
    return kernels.Recorder(
        record_every=np.array([prepared.record_every], dtype=np.int64),
        support_dof=prepared.system.support_contact_dof.copy(),
        time=np.zeros(n_rec), position=np.zeros(n_rec), contact_force=np.zeros((n_rec, n_c)),
        contact_height=np.zeros((n_rec, n_c)), pantograph_displacement=np.zeros((n_rec, n_p)),
        pantograph_acceleration=np.zeros((n_rec, n_p)), pantograph_velocity=np.zeros((n_rec, n_p)),
        support_uplift=np.zeros((n_rec, n_s)),
        dropper_force=np.zeros((n_rec, n_d)),
        counters=np.zeros(len(kernels.COUNTER_NAMES), dtype=np.int64),
        sensor_dofs=sensor_dofs, sensor_shape=sensor_shape,
        sensor_displacement=np.zeros((n_rec, sensor_dofs.shape[0])),
        sensor_acceleration=np.zeros((n_rec, sensor_dofs.shape[0])),
    )


def integrate(prepared: PreparedRun,
              progress: Callable[[int, int], None] | None = None) -> tuple[kernels.Recorder, float]:
    """Run the time loop; return the recorder and the time-stepping wall time [s].

    The wall time excludes the one-off compilation (or cache load) of the compiled loop.

    Parameters
    ----------
    prepared
        The run built by :func:`prepare`.
    progress
        Called as ``progress(done_steps, total_steps)`` after every chunk of
        :data:`CHUNK_STEPS` time steps.

    Returns
    -------
    recorder : pantocat.dynamics._kernels.Recorder
        The recorded signals, every ``case.run.record_every`` steps (SI units: m, m/s, m/s², N).
    wall_s : float
        Wall time of the time stepping [s].

    Raises
    ------
    SimulationError
        When the solution diverges (non-finite displacements or contact forces).
    """
    state = _initial_state(prepared)
    work = _workspace(prepared)
    rec = _recorder(prepared)
    kernels.record_sample(rec, prepared.line, prepared.points, prepared.droppers, state, 0)
    # a zero-step call compiles the loop (or loads it from Numba's cache) outside the timing
    kernels.run_steps(prepared.operator, prepared.line, prepared.points, prepared.droppers,
                      prepared.pantograph, state, work, rec, 0, 0)
    start = _time.perf_counter()
    k = 0
    while k < prepared.n_steps:
        k_next = min(prepared.n_steps, k + CHUNK_STEPS)
        kernels.run_steps(prepared.operator, prepared.line, prepared.points, prepared.droppers,
                          prepared.pantograph, state, work, rec, k, k_next)
        k = k_next
        if not (np.isfinite(state.contact_force).all() and np.isfinite(state.u).all()):
            raise SimulationError(
                f"the solution diverged before t = {k * prepared.coefficients.dt:.3f} s "
                "(non-finite displacements): check the integrator parameters and the time step")
        if progress is not None:
            progress(k, prepared.n_steps)
    wall = _time.perf_counter() - start
    return rec, wall


COUNTER_NAMES = kernels.COUNTER_NAMES
"""Names of the solver counters (defined with their indices in the kernel module)."""


def to_dataset(prepared: PreparedRun, rec: kernels.Recorder, wall_s: float) -> xr.Dataset:
    """Self-describing result: signals with units, the normalized case and solver counters.

    Parameters
    ----------
    prepared
        The run built by :func:`prepare`.
    rec
        Its recorder, from :func:`integrate`.
    wall_s
        Wall time of the time stepping [s], stored as the ``wall_s`` attribute.

    Returns
    -------
    xarray.Dataset
        Dimension ``time`` [s] and the signals with their ``units`` attribute: ``position`` [m]
        of the leading pantograph, ``contact_force`` [N] (raw, leading pantograph),
        ``contact_point_force`` [N] and ``contact_height`` [m] per contact point,
        ``pantograph_displacement`` [m or rad], ``pantograph_velocity`` [m/s] and
        ``pantograph_acceleration`` [m/s²] per pantograph DOF, ``support_uplift`` [m] per
        steady arm, ``dropper_force`` [N] per dropper, ``sensor_displacement`` [m] and
        ``sensor_acceleration`` [m/s²] per virtual sensor. Attributes: the case as TOML
        (``case_toml``), ``simulated_s`` and ``wall_s`` [s], model sizes and solver counters
        (``counter_*``). ``position`` is a coordinate along ``time``, the filtered contact
        force ``contact_force_filtered`` [N] lies beside the raw one, and the CF attributes
        are set (:func:`pantocat.dynamics.conventions.apply_conventions`).
    """
    system = prepared.system
    mesh = system.mesh
    counters = {name: int(v) for name, v in zip(COUNTER_NAMES, rec.counters, strict=True)}
    n_rec = int(rec.time.size)
    simulated_s = float(prepared.n_steps * prepared.coefficients.dt)
    n_panto = len(prepared.case.train.pantograph_distances)
    n_dof = pantograph_dof_count(prepared.case.pantograph)
    ds = xr.Dataset(
        data_vars={
            "position": ("time", rec.position, {"units": "m",
                                                "long_name": "position of the leading pantograph"}),
            "contact_force": ("time", rec.contact_force[:, prepared.contact_pantograph == 0].sum(
                axis=1), {"units": "N", "long_name": "total contact force on the leading "
                          "pantograph (raw)"}),
            "contact_point_force": (("time", "contact"), rec.contact_force, {
                "units": "N", "long_name": "contact force at each contact point (raw)"}),
            "contact_height": (("time", "contact"), rec.contact_height, {
                "units": "m", "long_name": "contact-wire height at each contact point (100 m "
                "where the point's wire does not exist, beyond an overlap's anchor)"}),
            "pantograph_displacement": (("time", "mass"), rec.pantograph_displacement, {
                "units": "m", "long_name": "pantograph DOF position above nominal wire height "
                "(rad for a roll)"}),
            "pantograph_acceleration": (("time", "mass"), rec.pantograph_acceleration, {
                "units": "m/s^2", "long_name": "pantograph DOF acceleration"}),
            "pantograph_velocity": (("time", "mass"), rec.pantograph_velocity, {
                "units": "m/s", "long_name": "pantograph DOF velocity"}),
            "support_uplift": (("time", "support"), rec.support_uplift, {
                "units": "m", "long_name": "contact-wire uplift at the steady arm"}),
            "dropper_force": (("time", "dropper"), rec.dropper_force.astype(np.float32), {
                "units": "N", "long_name": "dropper tension"}),
            "sensor_displacement": (("time", "sensor"), rec.sensor_displacement, {
                "units": "m", "long_name": "wire displacement at the virtual sensor (from the "
                "form-found static configuration, positive upwards)"}),
            "sensor_acceleration": (("time", "sensor"), rec.sensor_acceleration, {
                "units": "m/s^2", "long_name": "wire acceleration at the virtual sensor"}),
        },
        coords={
            "time": ("time", rec.time, {"units": "s"}),
            "mass": ("mass", np.arange(rec.pantograph_displacement.shape[1]),
                     {"long_name": "pantograph DOF index (pan-head DOFs, then chain masses, "
                      "per pantograph)"}),
            "mass_pantograph": ("mass", np.repeat(np.arange(n_panto), n_dof)),
            "mass_name": ("mass", np.array(pantograph_dof_names(prepared.case.pantograph)
                                           * n_panto, dtype=str)),
            "contact_offset": ("contact", prepared.points.offset, {
                "units": "m", "long_name": "contact point ahead of the reference position"}),
            "contact_pantograph": ("contact", prepared.contact_pantograph),
            "contact_strip": ("contact", prepared.contact_strip),
            "pantograph_distance": ("pantograph", np.asarray(
                prepared.case.train.pantograph_distances, dtype=float), {
                "units": "m", "long_name": "distance behind the leading pantograph"}),
            "support_position": ("support", mesh.support_x, {"units": "m"}),
            "node_x": ("node", mesh.node_x, {"units": "m", "long_name": "mesh node position"}),
            "dropper_position": ("dropper", mesh.node_x[system.droppers.node], {"units": "m"}),
            "dropper_wire": ("dropper", system.droppers.wire, {
                "long_name": "contact wire the dropper holds"}),
            "contact_wire": ("contact", prepared.points.wire, {
                "long_name": "contact wire the point touches"}),
            "sensor": ("sensor", np.array([s.name for s in prepared.case.sensors], dtype=str)),
            "sensor_position": ("sensor", np.array([s.position for s in prepared.case.sensors],
                                                   dtype=float), {"units": "m"}),
            "sensor_wire": ("sensor", np.array([s.wire for s in prepared.case.sensors],
                                               dtype=str)),
        },
        attrs={
            "title": prepared.case.title or "pantocat simulation",
            "pantocat_version": __version__,
            "case_toml": dump_case(prepared.case),
            "simulated_s": simulated_s,
            "wall_s": float(wall_s),
            "n_dofs": system.n_dofs,
            "half_bandwidth": system.bandwidth,
            "n_samples": n_rec,
            "moving_force_N": -1.0 if prepared.moving_force is None else prepared.moving_force,
            "base_preload_N": np.asarray(prepared.base_preload, dtype=float),
            **{f"counter_{k}": v for k, v in counters.items()},
        },
    )
    ds = add_static_geometry(ds, prepared.case, prepared.configuration, system.droppers)
    return apply_conventions(ds, prepared.case)


def simulate(case: Case, progress: Callable[[int, int], None] | None = None,
             moving_force: float | None = None) -> xr.Dataset:
    """Simulate ``case`` and return the recorded signals (see :func:`to_dataset`).

    Parameters
    ----------
    case
        The case to run, e.g. from :func:`pantocat.io.case_file.load_case` (SI units: lengths
        [m], speed [m/s], forces [N], time [s]).
    progress
        Called as ``progress(done_steps, total_steps)`` during the time loop.
    moving_force
        If given, a constant vertical force [N] (positive upwards) moves along the contact wire
        instead of the pantograph (see :func:`prepare`).

    Returns
    -------
    xarray.Dataset
        The recorded signals with their units, the case and the solver counters
        (:func:`to_dataset`); :func:`pantocat.signals.statistics.contact_force_statistics`
        turns it into the EN 50317 / EN 50318 statistics.

    Raises
    ------
    CaseErrors
        When the case is inconsistent or the solver cannot run it.
    SimulationError
        When the solution diverges.

    Notes
    -----
    By default (``run.domain`` unset or ``"trimmed"``) only the spans of
    :func:`pantocat.dynamics.domain.trimmed_domain` are simulated and the pass stops just after
    the section; the result keeps the original positions, ``case_toml`` the original case,
    ``domain_case_toml`` the trimmed one and the ``domain_*`` attributes say what was cut
    (``domain = "full"`` with ``domain_reason`` where nothing could be cut). ``run.domain =
    "full"``, a ``moving_force`` run and, unless ``run.domain`` is set, a case with virtual
    sensors (they record the whole run) simulate the whole line.

    Examples
    --------
    The EN 50318 reference model at 250 km/h, its contact force against position, and its
    statistics and verdicts (``examples/tutorial.py`` walks through it):

    >>> import pantocat
    >>> case = pantocat.replace(pantocat.load_case("en50318-2002"), {"run.speed_kmh": 250.0})
    >>> result = pantocat.simulate(case)                        # doctest: +SKIP
    >>> result.contact_force_filtered.plot(x="position")        # doctest: +SKIP
    >>> stats = pantocat.contact_force_statistics(result, case.statistics)  # doctest: +SKIP
    >>> stats.mean_N > 0                                          # doctest: +SKIP
    True
    """
    domain = case.run.domain or "trimmed"
    if moving_force is not None:
        return _simulate_full(case, progress, moving_force, {
            "domain": "full", "domain_reason": "a moving force runs on the full line"})
    if case.run.domain is None and case.sensors:
        # the rule covers the section's statistics; virtual sensors record the whole run
        return _simulate_full(case, progress, None, {"domain": "full", "domain_reason": (
            "virtual sensors record the whole run (run.domain = 'trimmed' trims anyway)")})
    if domain == "trimmed":
        return _simulate_trimmed(case, progress)
    if domain == "window":  # pantocat.dynamics.window
        return _window.simulate_window(case, progress)
    return _simulate_full(case, progress, None, {"domain": "full",
                                                 "domain_reason": "run.domain = 'full'"})


def _simulate_full(case: Case, progress: Callable[[int, int], None] | None,
                   moving_force: float | None, domain_attrs: dict[str, object]) -> xr.Dataset:
    """The whole line of ``case``, with ``domain_attrs`` saying why."""
    prepared = prepare(case, moving_force=moving_force)
    rec, wall = integrate(prepared, progress)
    ds = to_dataset(prepared, rec, wall)
    ds.attrs.update(domain_attrs)
    return ds


def _simulate_trimmed(case: Case, progress: Callable[[int, int], None] | None) -> xr.Dataset:
    """The spans of :func:`trimmed_domain` only; the full line where nothing can be cut."""
    try:
        report = trimmed_domain(case)
    except (ValueError, ArithmeticError) as exc:  # a case the rule cannot judge: run it all
        return _simulate_full(case, progress, None, {"domain": "full", "domain_reason": (
            f"the domain rule could not judge this case ({exc}); the full line was simulated")})
    if not report.trimmed:
        return _simulate_full(case, progress, None, {
            **report.attrs(), "domain": "full",
            "domain_reason": f"nothing to cut ({report.reason})"})
    try:
        trimmed = trim_case(case, report)
    except CaseErrors as exc:  # the full model stays the reference: run it, say why
        return _simulate_full(case, progress, None, {"domain": "full", "domain_reason": (
            f"trimmed case invalid ({exc}); the full line was simulated")})
    prepared = prepare(trimmed)
    rec, wall = integrate(prepared, progress)
    ds = shift_result(to_dataset(prepared, rec, wall), report)
    ds.attrs["domain_case_toml"] = ds.attrs["case_toml"]
    ds.attrs["case_toml"] = dump_case(case)
    return ds
