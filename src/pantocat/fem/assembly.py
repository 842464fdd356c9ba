"""Assembly of the wire and catenary matrices (SIA eq 5).

The catenary's degrees of freedom are numbered node by node as ``[cw_w, cw_theta, mw_w, mw_theta]``
(see :mod:`pantocat.fem.mesh`), which keeps the half-bandwidth of K and M at 5; twin contact
wires add ``[cw2_w, cw2_theta]`` to every node (half-bandwidth 7). The vertical displacements of
all wires at the two line ends are fixed (anchored wire ends); these degrees of freedom are
removed from the system.

Droppers are axial springs between the messenger and contact-wire nodes at the same position, with
half of the dropper mass and the clamp mass lumped at each end; with twin contact wires each wire
has its own dropper at every dropper position (the droppers of wire 0 first, then those of wire
1) and its own steady arm. Steady arms are springs to ground with a lumped mass on the contact
wire; messenger supports are springs to ground. Damping is Rayleigh damping of the whole
assembled catenary, C = alpha M + beta K.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.sparse
from numpy.typing import NDArray

from pantocat.fem.banded import band_from_triplets, pad_band
from pantocat.fem.elements import beam_tensioned
from pantocat.fem.mesh import (
    MW_THETA,
    MW_W,
    LineMesh,
    component_count,
    contact_wire_components,
    stitch_components,
)
from pantocat.model.catenary import Catenary, Wire


class StaticShape(Protocol):
    """What assembly needs of a static configuration (form finding's
    :class:`pantocat.statics.form_finding.StaticConfiguration` is one): the shape about which
    the matrices are built."""

    @property
    def contact_wire(self) -> NDArray[np.float64]:
        """Contact-wire height above rail [m] and slope [-] at every node, shape (n_nodes, 2)."""
        ...

    @property
    def dropper_force(self) -> NDArray[np.float64]:
        """Dropper tension [N], shape (n_droppers,)."""
        ...

    @property
    def dropper_length(self) -> NDArray[np.float64]:
        """Unstretched dropper length [m], shape (n_droppers,)."""
        ...

    @property
    def dropper_stiffness(self) -> NDArray[np.float64]:
        """Dropper spring rate [N/m], shape (n_droppers,)."""
        ...


GRAVITY = 9.81
"""Acceleration of gravity [m/s²]."""
ABSENT_HEIGHT = 100.0
"""Static height [m] given to a contact wire where it does not exist: out of any pantograph's
reach."""


def wire_triplets(
    node_x: NDArray[np.float64], wire: Wire, dof_w: NDArray[np.int64], dof_theta: NDArray[np.int64],
    section: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """Triplets (rows, cols, K values, M values) of one wire's beam elements.

    ``dof_w[i]`` and ``dof_theta[i]`` are the global numbers of node i's displacement and slope.
    ``section`` (one per element) is the remaining fraction a of the wire's cross-section (a
    worn wire, Vo Van 2014 §3.2): the element's mass per length is a m and its bending stiffness
    a² EI (the second moment of a shape scaled with its area); the tension is unchanged.
    """
    lengths = np.diff(node_x)
    n_el = lengths.size
    dofs = np.stack([dof_w[:-1], dof_theta[:-1], dof_w[1:], dof_theta[1:]], axis=1)
    k_el = np.empty((n_el, 4, 4))
    m_el = np.empty((n_el, 4, 4))
    # Elements of equal length share matrices; meshes have few distinct lengths.
    unique, inverse = np.unique(np.round(lengths, 12), return_inverse=True)
    for index, length in enumerate(unique):
        mask = inverse == index
        if section is None:
            k_el[mask] = beam_tensioned.stiffness_matrix(length, wire.tension,
                                                         wire.bending_stiffness)
            m_el[mask] = beam_tensioned.mass_matrix(length, wire.mass_per_length)
            continue
        a = np.asarray(section, dtype=float)[mask][:, None, None]
        geometric = beam_tensioned.stiffness_matrix(length, wire.tension, 0.0)
        bending = beam_tensioned.stiffness_matrix(length, 0.0, wire.bending_stiffness)
        k_el[mask] = geometric + a**2 * bending
        m_el[mask] = a * beam_tensioned.mass_matrix(length, wire.mass_per_length)
    rows = np.repeat(dofs, 4, axis=1).ravel()
    cols = np.tile(dofs, (1, 4)).ravel()
    return rows, cols, k_el.ravel(), m_el.ravel()


def wire_gravity_load(node_x: NDArray[np.float64], mass_per_length: float) -> NDArray[np.float64]:
    """Consistent nodal gravity load of one wire, shape (n_nodes, 2) as (force [N], moment [N·m])."""
    lengths = np.diff(node_x)
    q = -mass_per_length * GRAVITY
    load = np.zeros((node_x.size, 2))
    element = np.stack([q * lengths / 2, q * lengths**2 / 12, q * lengths / 2, -q * lengths**2 / 12],
                       axis=1)
    np.add.at(load[:, 0], np.arange(lengths.size), element[:, 0])
    np.add.at(load[:, 1], np.arange(lengths.size), element[:, 1])
    np.add.at(load[:, 0], np.arange(1, lengths.size + 1), element[:, 2])
    np.add.at(load[:, 1], np.arange(1, lengths.size + 1), element[:, 3])
    return load


def wire_stiffness_sparse(node_x: NDArray[np.float64], wire: Wire) -> scipy.sparse.csr_matrix:
    """Stiffness of one wire alone with DOFs ``[w0, t0, w1, t1, ...]`` (no supports)."""
    n = node_x.size
    dof_w = 2 * np.arange(n)
    rows, cols, k_vals, _ = wire_triplets(node_x, wire, dof_w, dof_w + 1)
    return scipy.sparse.csr_matrix((k_vals, (rows, cols)), shape=(2 * n, 2 * n))


def wire_band_matrices(
    node_x: NDArray[np.float64], wire: Wire, pinned_ends: bool = True
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Banded (K, M) of one wire alone, DOFs ``[w0, t0, w1, t1, ...]``.

    With ``pinned_ends`` the end displacements are removed (a simply supported wire); used by the
    verification cases (taut string, tensioned beam).
    """
    n = node_x.size
    full = np.arange(2 * n)
    keep = np.ones(2 * n, dtype=bool)
    if pinned_ends:
        keep[[0, 2 * (n - 1)]] = False
    free = np.full(2 * n, -1)
    free[keep] = np.arange(keep.sum())
    rows, cols, k_vals, m_vals = wire_triplets(node_x, wire, full[0::2], full[1::2])
    mask = keep[rows] & keep[cols]
    r, c = free[rows[mask]], free[cols[mask]]
    size = int(keep.sum())
    return band_from_triplets(r, c, k_vals[mask], size), band_from_triplets(r, c, m_vals[mask], size)


def upper_dropper_dofs(catenary: Catenary, mesh: LineMesh) -> NDArray[np.int64]:
    """Full DOF number (c node + component) of each dropper position's upper end: the stitch
    wire's displacement where the dropper hangs from one, else the messenger's."""
    c = component_count(catenary)
    upper = c * mesh.dropper_nodes + MW_W
    if catenary.stitch_wire is not None:
        on_stitch = mesh.dropper_on_stitch >= 0
        upper[on_stitch] = c * mesh.dropper_nodes[on_stitch] + stitch_components(catenary)[0]
    return upper


def stitch_wire_dofs(catenary: Catenary, mesh: LineMesh
                     ) -> list[tuple[slice, NDArray[np.int64], NDArray[np.int64]]]:
    """For every stitch wire: its nodes (a slice) and the full DOF numbers (c node + component)
    of its displacement and slope there; its end nodes use the messenger's (clamped to it)."""
    if catenary.stitch_wire is None:
        return []
    c = component_count(catenary)
    w_comp, theta_comp = stitch_components(catenary)
    out = []
    for first, last in mesh.stitch_nodes:
        nodes = np.arange(first, last + 1)
        dof_w = c * nodes + w_comp
        dof_theta = c * nodes + theta_comp
        dof_w[[0, -1]] = c * nodes[[0, -1]] + MW_W
        dof_theta[[0, -1]] = c * nodes[[0, -1]] + MW_THETA
        out.append((slice(first, last + 1), dof_w, dof_theta))
    return out


def stitch_triplets(catenary: Catenary, mesh: LineMesh
                    ) -> list[tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64],
                                    NDArray[np.float64]]]:
    """Triplets of every stitch wire's beam elements in the full numbering
    (:func:`stitch_wire_dofs`)."""
    stitch = catenary.stitch_wire
    if stitch is None:
        return []
    wire = Wire(tension=stitch.tension, mass_per_length=stitch.mass_per_length,
                bending_stiffness=stitch.bending_stiffness)
    return [wire_triplets(mesh.node_x[nodes], wire, dof_w, dof_theta)
            for nodes, dof_w, dof_theta in stitch_wire_dofs(catenary, mesh)]


@dataclass(frozen=True)
class DropperTable:
    """Droppers of the assembled catenary (all arrays of shape (n_droppers,)).

    The dropper tension is ``preload + stiffness * (u_mw - u_cw)`` with u the displacement from the
    static configuration; when negative the dropper is slack (SIA eq 15).
    """

    node: NDArray[np.int64]
    wire: NDArray[np.int64]  # the contact wire the dropper holds (0, or 1 with twin wires)
    messenger_dof: NDArray[np.int64]  # upper end: the messenger's, or a stitch wire's, DOF
    contact_dof: NDArray[np.int64]
    stiffness: NDArray[np.float64]
    preload: NDArray[np.float64]
    unstretched_length: NDArray[np.float64]
    compression_ratio: float


@dataclass(frozen=True)
class CatenarySystem:
    """Assembled catenary about its static configuration.

    Attributes
    ----------
    dof_of
        Free-DOF number of (node, component), -1 where fixed or absent; shape (n_nodes, c) with
        c = 4, +2 with twin contact wires, +2 with stitch wires (:func:`component_count`), or
        8 for an overlap (:mod:`pantocat.system.overlap`).
    mass, stiffness
        M [kg] and K [N/m] in lower band storage over the free DOFs.
    damping_alpha, damping_beta
        Rayleigh coefficients, C = alpha M + beta K.
    contact_wire_static
        Static height [m] and slope [-] of every contact wire at every node, shape
        (n_contact_wires, n_nodes, 2); far above the line (``ABSENT_HEIGHT``) where a wire
        does not exist (beyond an overlap's anchor), so that no pantograph reaches it there.
    support_contact_dof
        Free DOF of the (first) contact wire's displacement at each support (-1 at the anchored
        ends).
    contact_wire_dof
        Free DOFs (w, theta) of each contact wire at every node, -1 where fixed; shape
        (n_contact_wires, n_nodes, 2).
    shared_contact
        True for twin contact wires (a point force on the line is shared by both), False for
        an overlap (it acts on the lowest wire there).
    """

    mesh: LineMesh
    dof_of: NDArray[np.int64]
    mass: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    damping_alpha: float
    damping_beta: float
    droppers: DropperTable
    contact_wire_static: NDArray[np.float64]
    support_contact_dof: NDArray[np.int64]
    reference_height: float
    contact_wire_dof: NDArray[np.int64]
    shared_contact: bool = True

    @property
    def n_dofs(self) -> int:
        return int(self.mass.shape[1])

    @property
    def bandwidth(self) -> int:
        return int(self.mass.shape[0] - 1)


def component_present(catenary: Catenary, mesh: LineMesh) -> NDArray[np.bool_]:
    """Which (node, component) exist: every wire along the whole line, a stitch wire only
    strictly between its ends (at its ends it is clamped to the messenger and uses the
    messenger's DOFs). Shape (n_nodes, :func:`component_count`)."""
    present = np.ones((mesh.n_nodes, component_count(catenary)), dtype=bool)
    if catenary.stitch_wire is not None:
        w_comp, theta_comp = stitch_components(catenary)
        present[:, [w_comp, theta_comp]] = False
        for first, last in mesh.stitch_nodes:
            present[first + 1:last, [w_comp, theta_comp]] = True
    return present


def catenary_dof_map(present: NDArray[np.bool_],
                     free_ends: tuple[bool, bool] = (False, False)) -> NDArray[np.int64]:
    """Free-DOF numbers of each (node, component) that exists (``present``), -1 elsewhere and
    where fixed: the end displacements of all wires are fixed (anchored), except at an end
    marked in ``free_ends`` (first, last node): a cut end of a moving window
    (:mod:`pantocat.dynamics.window`), where an absorbing dashpot replaces the rest of the line."""
    n_nodes, components = present.shape
    fixed = ~present
    ends = [node for node, free in zip((0, n_nodes - 1), free_ends, strict=True) if not free]
    if ends:
        fixed[ends, 0::2] = True  # the w components
    dof_of = np.full((n_nodes, components), -1, dtype=np.int64)
    dof_of[~fixed] = np.arange(int((~fixed).sum()))
    return dof_of


def full_catenary_triplets(
    catenary: Catenary, mesh: LineMesh, dropper_stiffness: NDArray[np.float64],
    dropper_length: NDArray[np.float64], taut: NDArray[np.bool_] | None = None,
    contact_wire_section: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """Triplets of K and M over all c * n_nodes DOFs (fixed ones included), numbered
    c node + component, c = :func:`component_count`.

    ``dropper_stiffness`` and ``dropper_length`` are per dropper position (the same for every
    contact wire); ``taut`` (default all) selects, per dropper of the assembled table (wire 0's
    first), those whose spring enters K (slack ones keep their mass).
    """
    n = mesh.n_nodes
    node = np.arange(n)
    c = component_count(catenary)
    wires = range(catenary.contact_wire_count)
    parts = [wire_triplets(mesh.node_x, catenary.messenger_wire, c * node + MW_W,
                           c * node + MW_THETA)]
    for wire in wires:
        w_comp, theta_comp = contact_wire_components(wire)
        parts.append(wire_triplets(mesh.node_x, catenary.contact_wire, c * node + w_comp,
                                   c * node + theta_comp, contact_wire_section))
    rows = [p[0] for p in parts]
    cols = [p[1] for p in parts]
    k_vals = [p[2] for p in parts]
    m_vals = [p[3] for p in parts]

    def add(r: NDArray[np.int64], c: NDArray[np.int64], k: NDArray[np.float64],
            m: NDArray[np.float64]) -> None:
        rows.append(r)
        cols.append(c)
        k_vals.append(k)
        m_vals.append(m)

    dropper = catenary.droppers
    n_d = mesh.dropper_nodes.size
    for r, cc, kv, mv in stitch_triplets(catenary, mesh):
        add(r, cc, kv, mv)
    mw = upper_dropper_dofs(catenary, mesh)
    supports = mesh.support_nodes
    ones = np.ones(supports.size)
    arm_stiffness, arm_mass = catenary.steady_arm_properties()
    for wire in wires:
        cw = c * mesh.dropper_nodes + contact_wire_components(wire)[0]
        k = dropper_stiffness if taut is None else np.where(
            taut[wire * n_d:(wire + 1) * n_d], dropper_stiffness, 0.0)
        zero = np.zeros_like(k)
        add(np.concatenate([mw, cw, mw, cw]), np.concatenate([mw, cw, cw, mw]),
            np.concatenate([k, k, -k, -k]), np.concatenate([zero, zero, zero, zero]))
        half_dropper = 0.5 * dropper.mass_per_length * dropper_length
        add(cw, cw, zero, half_dropper + dropper.clamp_mass_contact_wire)
        add(mw, mw, zero, half_dropper + dropper.clamp_mass_messenger_wire)
        support_w = c * supports + contact_wire_components(wire)[0]
        add(support_w, support_w, arm_stiffness, arm_mass)
    add(c * supports + MW_W, c * supports + MW_W, catenary.messenger_support.stiffness * ones,
        0 * ones)
    return (np.concatenate(rows), np.concatenate(cols), np.concatenate(k_vals),
            np.concatenate(m_vals))


def assemble_catenary(
    catenary: Catenary, mesh: LineMesh, configuration: StaticShape,
    contact_wire_section: NDArray[np.float64] | None = None,
    free_ends: tuple[bool, bool] = (False, False),
) -> CatenarySystem:
    """Assemble M and K about the static configuration found by form finding.

    ``free_ends``: keep the wires' end displacements free at the first / last node (a moving
    window's cut ends, :func:`catenary_dof_map`); default: both anchored.

    ``contact_wire_section``: the remaining cross-section fraction of every contact-wire element
    (wear; see :func:`wire_triplets`), applied to the matrices only: the static configuration
    (dropper lengths and forces) stays the one of the unworn wire.
    """
    if contact_wire_section is not None:
        section = np.asarray(contact_wire_section, dtype=float)
        if section.shape != (mesh.n_nodes - 1,) or not np.all((section > 0) & (section <= 1)):
            raise ValueError(f"contact_wire_section needs one value in (0, 1] per element "
                             f"({mesh.n_nodes - 1}), got shape {section.shape}")
    rows, cols, k_vals, m_vals = full_catenary_triplets(
        catenary, mesh, configuration.dropper_stiffness, configuration.dropper_length,
        contact_wire_section=contact_wire_section,
    )
    dof_of = catenary_dof_map(component_present(catenary, mesh), free_ends)
    free = dof_of.ravel()
    mask = (free[rows] >= 0) & (free[cols] >= 0)
    r, c = free[rows[mask]], free[cols[mask]]
    n_free = int(free.max()) + 1
    stiffness = band_from_triplets(r, c, k_vals[mask], n_free)
    mass = band_from_triplets(r, c, m_vals[mask], n_free)
    kd = max(stiffness.shape[0], mass.shape[0]) - 1
    stiffness, mass = pad_band(stiffness, kd), pad_band(mass, kd)
    n_wires = catenary.contact_wire_count
    contact_wire_dof = np.stack([dof_of[:, list(contact_wire_components(w))]
                                 for w in range(n_wires)])
    droppers = DropperTable(
        node=np.tile(mesh.dropper_nodes, n_wires),
        wire=np.repeat(np.arange(n_wires, dtype=np.int64), mesh.dropper_nodes.size),
        messenger_dof=np.tile(free[upper_dropper_dofs(catenary, mesh)], n_wires),
        contact_dof=contact_wire_dof[:, mesh.dropper_nodes, 0].ravel(),
        stiffness=np.tile(configuration.dropper_stiffness, n_wires),
        preload=np.tile(configuration.dropper_force, n_wires),
        unstretched_length=np.tile(configuration.dropper_length, n_wires),
        compression_ratio=catenary.droppers.compression_stiffness_ratio,
    )
    return CatenarySystem(
        mesh=mesh,
        dof_of=dof_of,
        mass=mass,
        stiffness=stiffness,
        damping_alpha=catenary.damping.alpha,
        damping_beta=catenary.damping.beta,
        droppers=droppers,
        contact_wire_static=np.repeat(configuration.contact_wire[None], n_wires, axis=0),
        support_contact_dof=contact_wire_dof[0, mesh.support_nodes, 0],
        reference_height=catenary.contact_wire_height,
        contact_wire_dof=contact_wire_dof,
    )
