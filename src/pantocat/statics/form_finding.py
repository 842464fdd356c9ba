"""Form finding of the catenary's initial configuration (SIA §2.3.1.2.2, eq 12-13).

From the design geometry (contact-wire height at the supports, pre-sag, system height) and the
wire tensions and masses, find the dropper forces, the messenger-wire shape and the dropper
lengths such that the contact wire hangs exactly at its target heights at the droppers:

1. The contact wire alone, held at its target heights at the supports (steady arms) and at the
   droppers, under its own weight and the clamp masses (eq 12): the reactions at the dropper nodes
   are the dropper forces, those at the supports the steady-arm loads.
2. The messenger wire alone (with its stitch wires, if any, clamped to it), held at the supports
   at contact-wire height + system height, under its own weight, the clamp masses and the dropper
   forces: its shape, and the messenger-support loads. Droppers near a support may hang from its
   stitch wire, whose sag then sets their length.
3. The dropper lengths from the distance between the wires (eq 13):
   ``L_d = (z_mw - z_cw) / (1 + f_d / EA)``, or ``L_d = (z_mw - z_cw) - f_d / k_d`` for a given
   spring rate k_d.

Twin contact wires hang at the same targets, each on its own droppers: each carries what one
wire alone would, and the messenger wire the droppers of both (the configuration's dropper arrays
are per dropper position, the same for either wire).

The wire statics are linear (tensioned beams under small slopes), the same theory as the dynamic
model, so the assembled system is in exact equilibrium at this configuration. A dropper would
have to push (negative force) or be shorter than zero when the geometry is impossible; both are
reported as :class:`~pantocat.errors.CaseError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.sparse
import scipy.sparse.linalg
from numpy.typing import NDArray

from pantocat.errors import CaseError, CaseErrors
from pantocat.fem.assembly import (
    GRAVITY,
    component_present,
    full_catenary_triplets,
    stitch_triplets,
    stitch_wire_dofs,
    upper_dropper_dofs,
    wire_gravity_load,
    wire_stiffness_sparse,
    wire_triplets,
)
from pantocat.fem.mesh import (
    MW_W,
    LineMesh,
    component_count,
    contact_wire_components,
    stitch_components,
)
from pantocat.model.catenary import Catenary

DROPPER_FORCE_TOLERANCE = 0.1
"""Dropper force [N] below which (negative) form finding refuses a geometry. A dropper that
hangs without tension (a line built with a too-long dropper, as the installation errors of SIA
level 3 make) comes out within a few hundredths of a newton of zero; real tensions are tens
of newtons."""
_DROPPER_WEIGHT_ITERATIONS = 20
_SLACK_ITERATIONS = 50


@dataclass(frozen=True)
class StaticConfiguration:
    """Static shape of the catenary without pantograph.

    Attributes
    ----------
    contact_wire, messenger_wire
        Height above rail [m] and slope [-] at every node, shape (n_nodes, 2).
    dropper_force
        Dropper tension [N], shape (n_droppers,).
    dropper_length
        Unstretched dropper length [m].
    dropper_stiffness
        Dropper spring rate [N/m].
    steady_arm_force, messenger_support_force
        Upward force carried at each support [N], shape (n_supports,); at the two line ends these
        are the anchor reactions.
    contact_wire_target
        Target contact-wire height at the droppers [m].
    """

    contact_wire: NDArray[np.float64]
    messenger_wire: NDArray[np.float64]
    dropper_force: NDArray[np.float64]
    dropper_length: NDArray[np.float64]
    dropper_stiffness: NDArray[np.float64]
    steady_arm_force: NDArray[np.float64]
    messenger_support_force: NDArray[np.float64]
    contact_wire_target: NDArray[np.float64]


def support_heights(catenary: Catenary, mesh: LineMesh) -> NDArray[np.float64]:
    """Contact-wire height [m] at every support: the design height, or the measured geometry.

    Parameters
    ----------
    catenary
        The catenary declaration.
    mesh
        Its mesh (:func:`pantocat.fem.mesh.build_mesh`).

    Returns
    -------
    numpy.ndarray
        Contact-wire height above rail [m] at each support, shape (n_supports,).
    """
    geometry = catenary.measured_geometry
    if geometry is not None:
        return np.interp(mesh.support_x, geometry.position, geometry.height)
    return np.full(mesh.support_nodes.size, catenary.contact_wire_height)


def contact_wire_targets(catenary: Catenary, mesh: LineMesh) -> NDArray[np.float64]:
    """Contact-wire height [m] to reach at every dropper: the measured geometry interpolated
    there (Vo Van 2014 §3.1), else the support height minus the pre-sag parabola.

    Parameters
    ----------
    catenary
        The catenary declaration.
    mesh
        Its mesh.

    Returns
    -------
    numpy.ndarray
        Target contact-wire height above rail [m] at each dropper, shape (n_droppers,).
    """
    geometry = catenary.measured_geometry
    if geometry is not None:
        return np.interp(mesh.dropper_x, geometry.position, geometry.height)
    targets = np.empty(mesh.dropper_nodes.size)
    spans = catenary.expanded_spans
    span_start = np.asarray(catenary.support_positions[:-1])
    for i, (x, span_index) in enumerate(zip(mesh.dropper_x, mesh.dropper_span, strict=True)):
        span = spans[span_index]
        s = x - span_start[span_index]
        if catenary.pre_sag_shape == "supports":
            a, b = 0.0, span.length
        else:
            a, b = span.dropper_positions[0], span.dropper_positions[-1]
        shape = 4.0 * (s - a) * (b - s) / (b - a) ** 2 if b > a else 0.0
        targets[i] = catenary.contact_wire_height - catenary.pre_sag * shape
    return targets


class _PrescribedSystem:
    """K z = f + r with z given at the ``prescribed`` DOFs, for many loads f: the free block
    of K is factorized once (SuperLU, as ``scipy.sparse.linalg.spsolve`` does for one load),
    because the dropper-weight iteration of :func:`form_find` changes only the load."""

    def __init__(self, stiffness: scipy.sparse.csr_matrix, prescribed: NDArray[np.int64]
                 ) -> None:
        n = stiffness.shape[0]
        is_free = np.ones(n, dtype=bool)
        is_free[prescribed] = False
        self.free = np.flatnonzero(is_free)
        self.prescribed = prescribed
        k = stiffness.tocsc()
        rows_free = k[self.free]
        self.k_free_prescribed = rows_free[:, prescribed]
        self.k_prescribed = k[prescribed]
        self.lu = scipy.sparse.linalg.splu(rows_free[:, self.free].tocsc())

    def solve(self, load: NDArray[np.float64], values: NDArray[np.float64]
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """z and the reactions r at the prescribed DOFs for the load f and the given values."""
        z = np.zeros(load.size)
        z[self.prescribed] = values
        z[self.free] = self.lu.solve(load[self.free] - self.k_free_prescribed @ values)
        return z, self.k_prescribed @ z - load[self.prescribed]


def _solve_prescribed(
    stiffness: scipy.sparse.csr_matrix, load: NDArray[np.float64], prescribed: NDArray[np.int64],
    values: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Solve K z = f + r with z given at ``prescribed`` DOFs; return z and the reactions r there."""
    return _PrescribedSystem(stiffness, prescribed).solve(load, values)


def form_find(catenary: Catenary, mesh: LineMesh) -> StaticConfiguration:
    """Find the static configuration of ``catenary`` on ``mesh`` (SIA eq 12-13).

    Parameters
    ----------
    catenary
        The catenary declaration (design heights and pre-sag, or a measured geometry).
    mesh
        Its mesh.

    Returns
    -------
    StaticConfiguration
        Wire heights [m] and slopes at every node, dropper tensions [N], unstretched lengths [m]
        and spring rates [N/m], support forces [N] and the contact-wire targets [m].

    Raises
    ------
    CaseErrors
        When the geometry needs a dropper to push (naming ``catenary.pre_sag`` or
        ``catenary.measured_geometry.height``) or the messenger sags to the contact wire
        (``catenary.system_height``).
    """
    node_x = mesh.node_x
    n = mesh.n_nodes
    droppers = catenary.droppers
    dropper_nodes, support_nodes = mesh.dropper_nodes, mesh.support_nodes
    targets = contact_wire_targets(catenary, mesh)
    support_cw = support_heights(catenary, mesh)
    support_mw = support_cw + catenary.system_height

    k_cw = wire_stiffness_sparse(node_x, catenary.contact_wire)
    gravity_cw = wire_gravity_load(node_x, catenary.contact_wire.mass_per_length).ravel()
    gravity_cw[2 * dropper_nodes] -= droppers.clamp_mass_contact_wire * GRAVITY
    upper = _upper_wires(catenary, mesh)

    prescribed_cw = np.concatenate([2 * support_nodes, 2 * dropper_nodes])
    values_cw = np.concatenate([support_cw, targets])
    order = np.argsort(prescribed_cw)
    prescribed_cw, values_cw = prescribed_cw[order], values_cw[order]
    is_dropper = np.isin(prescribed_cw, 2 * dropper_nodes)

    length = np.full(dropper_nodes.size, catenary.system_height)
    lower_system = _PrescribedSystem(k_cw, prescribed_cw)
    upper_system = _PrescribedSystem(upper.stiffness, upper.support)
    for _ in range(_DROPPER_WEIGHT_ITERATIONS):
        half_weight = 0.5 * droppers.mass_per_length * length * GRAVITY
        load_cw = gravity_cw.copy()
        load_cw[2 * dropper_nodes] -= half_weight
        z_cw, reactions_cw = lower_system.solve(load_cw, values_cw)
        dropper_force = reactions_cw[is_dropper]
        support_force_cw = reactions_cw[~is_dropper]

        load_up = upper.load.copy()
        # every contact wire hangs on its own droppers, each with its clamp on the wire above
        np.subtract.at(load_up, upper.dropper, catenary.contact_wire_count * (
            half_weight + dropper_force + droppers.clamp_mass_messenger_wire * GRAVITY))
        z_up, support_force_mw = upper_system.solve(load_up, support_mw)
        z_mw = z_up[upper.messenger]

        gap = z_up[upper.dropper] - z_cw[2 * dropper_nodes]
        if droppers.stiffness is not None:
            stiffness = np.full(dropper_nodes.size, droppers.stiffness)
            new_length = gap - dropper_force / stiffness
        else:
            assert droppers.axial_stiffness is not None
            new_length = gap / (1.0 + dropper_force / droppers.axial_stiffness)
            stiffness = droppers.axial_stiffness / np.where(new_length > 0, new_length, np.inf)
        converged = bool(np.all(np.abs(new_length - length) < 1e-10))
        length = new_length
        if droppers.mass_per_length == 0.0 or converged:
            break

    _check_geometry(catenary, mesh, dropper_force, gap, length)
    return StaticConfiguration(
        contact_wire=z_cw.reshape(n, 2),
        messenger_wire=z_mw.reshape(n, 2),
        dropper_force=dropper_force,
        dropper_length=length,
        dropper_stiffness=stiffness,
        steady_arm_force=support_force_cw,
        messenger_support_force=support_force_mw,
        contact_wire_target=targets,
    )


class _UpperWires(NamedTuple):
    """The messenger wire and the stitch wires clamped to it, over their own DOFs."""

    stiffness: scipy.sparse.csr_matrix
    load: NDArray[np.float64]  # gravity of the wires [N, N·m]
    messenger: NDArray[np.int64]  # index of the messenger's (w, theta) at every node, flattened
    dropper: NDArray[np.int64]  # index of each dropper position's upper end
    support: NDArray[np.int64]  # index of the messenger at each support
    full: NDArray[np.int64]  # full DOF number (c node + component) of each of their DOFs


def _upper_wires(catenary: Catenary, mesh: LineMesh) -> _UpperWires:
    """The messenger wire and the stitch wires clamped to it, alone (see :class:`_UpperWires`)."""
    n = mesh.n_nodes
    c = component_count(catenary)
    present = component_present(catenary, mesh)
    upper = np.zeros((n, c), dtype=bool)
    upper[:, [MW_W, MW_W + 1]] = True
    if catenary.stitch_wire is not None:
        comps = list(stitch_components(catenary))
        upper[:, comps] = present[:, comps]
    compact = np.full(n * c, -1, dtype=np.int64)
    compact[upper.ravel()] = np.arange(int(upper.sum()))
    size = int(upper.sum())
    node = np.arange(n)
    parts = [wire_triplets(mesh.node_x, catenary.messenger_wire, c * node + MW_W,
                           c * node + MW_W + 1), *stitch_triplets(catenary, mesh)]
    rows = compact[np.concatenate([p[0] for p in parts])]
    cols = compact[np.concatenate([p[1] for p in parts])]
    k_vals = np.concatenate([p[2] for p in parts])
    stiffness = scipy.sparse.csr_matrix((k_vals, (rows, cols)), shape=(size, size))
    load = np.zeros(size)
    mw_load = wire_gravity_load(mesh.node_x, catenary.messenger_wire.mass_per_length)
    load[compact[c * node + MW_W]] += mw_load[:, 0]
    load[compact[c * node + MW_W + 1]] += mw_load[:, 1]
    for nodes, dof_w, dof_theta in stitch_wire_dofs(catenary, mesh):
        assert catenary.stitch_wire is not None
        sw_load = wire_gravity_load(mesh.node_x[nodes], catenary.stitch_wire.mass_per_length)
        np.add.at(load, compact[dof_w], sw_load[:, 0])
        np.add.at(load, compact[dof_theta], sw_load[:, 1])
    mw_index = np.column_stack([compact[c * node + MW_W], compact[c * node + MW_W + 1]]).ravel()
    return _UpperWires(stiffness, load, mw_index, compact[upper_dropper_dofs(catenary, mesh)],
                       compact[c * mesh.support_nodes + MW_W], np.flatnonzero(upper.ravel()))


def _check_geometry(
    catenary: Catenary, mesh: LineMesh, force: NDArray[np.float64], gap: NDArray[np.float64],
    length: NDArray[np.float64],
) -> None:
    errors: list[CaseError] = []
    # a dropper may hang without tension (a line built with a too-long dropper, which the
    # forward solve leaves just slack): only a pushing one is impossible
    bad_force = np.flatnonzero(force < -DROPPER_FORCE_TOLERANCE)
    if bad_force.size and catenary.measured_geometry is not None:
        i = bad_force[0]
        errors.append(CaseError(
            "catenary.measured_geometry.height", f"{bad_force.size} dropper(s)",
            f"the measured geometry needs droppers to push (first at x = "
            f"{mesh.dropper_x[i]:.2f} m, force {force[i]:.1f} N); droppers can only pull: the "
            "heights kink upwards at a dropper more than the wire's weight allows (check the "
            "measurements or smooth them)"))
    elif bad_force.size:
        i = bad_force[0]
        errors.append(CaseError(
            "catenary.pre_sag", catenary.pre_sag,
            f"the design geometry needs {bad_force.size} dropper(s) to push (first at x = "
            f"{mesh.dropper_x[i]:.2f} m, force {force[i]:.1f} N); droppers can only pull: reduce "
            "the pre-sag or move the droppers"))
    bad_gap = np.flatnonzero((gap <= 0.0) | (length <= 0.0))
    if bad_gap.size:
        i = bad_gap[0]
        errors.append(CaseError(
            "catenary.system_height", catenary.system_height,
            f"the messenger wire sags to or below the contact wire ({bad_gap.size} dropper(s), "
            f"first at x = {mesh.dropper_x[i]:.2f} m, wire gap {gap[i] * 1000:.0f} mm): increase "
            "the system height or the messenger tension"))
    if errors:
        raise CaseErrors(errors)


def static_shape(catenary: Catenary, mesh: LineMesh, configuration: StaticConfiguration,
                 support_offset: NDArray[np.float64] | None = None,
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Forward static solve from the dropper lengths: heights [m] of both wires at every node.

    An independent check of :func:`form_find`: the assembled catenary (wires, dropper springs of
    unstretched length ``dropper_length``, steady arms and messenger supports carrying their
    form-found loads at their design heights) is solved for its equilibrium under gravity, in
    absolute heights, with tension-only droppers. It must reproduce the target contact-wire
    heights (Vo Van 2014 §3.1 asks for 0.1 mm).

    ``support_offset`` [m] (one per support) raises each mast: its steady arm and messenger
    support hold the wires that much higher (the mast-height deviations of SIA §2.3.1.3).
    With changed dropper lengths in ``configuration`` this is the line as built with
    installation errors.

    Parameters
    ----------
    catenary
        The catenary declaration.
    mesh
        Its mesh.
    configuration
        The dropper lengths [m] and support forces [N] to build the line with (from
        :func:`form_find`, possibly with changed dropper lengths).
    support_offset
        Height offset of each mast [m], shape (n_supports,); none if None.

    Returns
    -------
    contact_wire : numpy.ndarray
        Height above rail of the (first) contact wire at every node [m], shape (n_nodes,).
    messenger_wire : numpy.ndarray
        Height above rail of the messenger wire at every node [m], shape (n_nodes,).
    """
    n = mesh.n_nodes
    droppers = catenary.droppers
    c = component_count(catenary)
    n_wires = catenary.contact_wire_count

    load = np.zeros(c * n)
    gw_cw = wire_gravity_load(mesh.node_x, catenary.contact_wire.mass_per_length)
    upper = _upper_wires(catenary, mesh)
    load[upper.full] = upper.load  # the messenger's and the stitch wires' weight
    design_cw = support_heights(catenary, mesh)
    if support_offset is not None:
        design_cw = design_cw + np.asarray(support_offset, dtype=float)
    design_mw = design_cw + catenary.system_height
    half_weight = 0.5 * droppers.mass_per_length * configuration.dropper_length * GRAVITY
    mw = np.tile(upper_dropper_dofs(catenary, mesh), n_wires)
    cw = np.concatenate([c * mesh.dropper_nodes + contact_wire_components(w)[0]
                         for w in range(n_wires)])
    fixed = []
    fixed_values = []
    for wire in range(n_wires):
        w_comp, theta_comp = contact_wire_components(wire)
        load[w_comp::c], load[theta_comp::c] = gw_cw[:, 0], gw_cw[:, 1]
        dropper_w = c * mesh.dropper_nodes + w_comp
        load[dropper_w] -= droppers.clamp_mass_contact_wire * GRAVITY + half_weight
        np.subtract.at(load, upper_dropper_dofs(catenary, mesh),
                       droppers.clamp_mass_messenger_wire * GRAVITY + half_weight)
        support_w = c * mesh.support_nodes + w_comp
        load[support_w] += (catenary.steady_arm_properties()[0] * design_cw
                            + configuration.steady_arm_force)
        fixed += [support_w[0], support_w[-1]]
        fixed_values += [design_cw[0], design_cw[-1]]
    support_mw = c * mesh.support_nodes + MW_W
    load[support_mw] += (catenary.messenger_support.stiffness * design_mw
                         + configuration.messenger_support_force)
    spring_term = np.tile(configuration.dropper_stiffness * configuration.dropper_length, n_wires)
    stiffness = np.tile(configuration.dropper_stiffness, n_wires)
    length = np.tile(configuration.dropper_length, n_wires)
    fixed += [support_mw[0], support_mw[-1]]
    fixed_values += [design_mw[0], design_mw[-1]]
    absent = np.flatnonzero(~component_present(catenary, mesh).ravel())  # no DOF there
    fixed += absent.tolist()
    fixed_values += [0.0] * absent.size
    order = np.argsort(fixed)
    fixed_dofs = np.asarray(fixed)[order]
    fixed_z = np.asarray(fixed_values)[order]
    taut = np.ones(mw.size, dtype=bool)
    for _ in range(_SLACK_ITERATIONS):
        rows, cols, k_vals, _ = full_catenary_triplets(
            catenary, mesh, configuration.dropper_stiffness, configuration.dropper_length, taut)
        k = scipy.sparse.csr_matrix((k_vals, (rows, cols)), shape=(c * n, c * n))
        rhs = load.copy()
        np.add.at(rhs, mw, np.where(taut, spring_term, 0.0))
        np.subtract.at(rhs, cw, np.where(taut, spring_term, 0.0))
        z, _ = _solve_prescribed(k, rhs, fixed_dofs, fixed_z)
        tension = stiffness * (z[mw] - z[cw] - length)
        new_taut = tension >= 0.0
        if np.array_equal(new_taut, taut):
            break
        taut = new_taut
    return z[0::c].copy(), z[MW_W::c].copy()
