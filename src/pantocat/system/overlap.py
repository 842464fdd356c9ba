"""An overlap between two tension sections: two catenaries side by side over a few spans.

The two sections are separate structures (only the pantograph touches both), so each is
meshed, form-found and assembled as a simple catenary of its own (:func:`section_catenaries`),
with contact-wire targets that leave the running height towards its anchor (see
:class:`pantocat.model.catenary.Overlap`). The two systems are then merged into one without
coupling terms: the DOFs are numbered node by node, the first section's components (0-3:
contact wire, messenger) before the second's (4-7), which keeps the band narrow; the second
contact wire is contact wire 1 of the merged system.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pantocat.fem.assembly import ABSENT_HEIGHT, CatenarySystem, DropperTable, assemble_catenary
from pantocat.fem.banded import band_from_triplets, pad_band
from pantocat.fem.mesh import CW_THETA, CW_W, LineMesh, build_mesh
from pantocat.model.catenary import Catenary, MeasuredGeometry, Span
from pantocat.statics.form_finding import (
    StaticConfiguration,
    contact_wire_targets,
    form_find,
)

SECTION_COMPONENTS = 4
"""Components per node of each section (contact wire w, theta; messenger w, theta)."""


def _height_offsets(catenary: Catenary) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Contact-wire height offset [m] of each section at every support of the line."""
    overlap = catenary.overlap
    assert overlap is not None
    x = np.asarray(catenary.support_positions)
    j, m = overlap.first_support, overlap.spans
    first = overlap.rise * np.clip((x - x[j + 1]) / (x[j + m] - x[j + 1]), 0.0, 1.0)
    second = overlap.rise * np.clip((x[j + m - 1] - x) / (x[j + m - 1] - x[j]), 0.0, 1.0)
    return first, second


def section_catenaries(catenary: Catenary) -> tuple[tuple[Catenary, Catenary], tuple[int, int]]:
    """The two tension sections as simple catenaries, and the index of each one's first support.

    Each section's contact-wire targets (the design heights with the pre-sag, plus its rise
    towards the anchor, interpolated linearly between supports) are given to form finding as a
    measured geometry at its supports and droppers.
    """
    overlap = catenary.overlap
    assert overlap is not None
    spans = catenary.expanded_spans
    j, m = overlap.first_support, overlap.spans
    ranges = ((0, j + m), (j, len(spans)))
    support_x = np.asarray(catenary.support_positions)
    offsets = _height_offsets(catenary)
    plain = catenary.model_copy(update={"overlap": None})
    design_mesh = build_mesh(plain, 1.0)
    design = contact_wire_targets(plain, design_mesh)
    sections = []
    for (lo, hi), offset in zip(ranges, offsets, strict=True):
        x0 = support_x[lo]
        points = np.concatenate([support_x[lo:hi + 1], design_mesh.dropper_x[
            (design_mesh.dropper_span >= lo) & (design_mesh.dropper_span < hi)]])
        height = np.concatenate([np.full(hi - lo + 1, catenary.contact_wire_height),
                                 design[(design_mesh.dropper_span >= lo)
                                        & (design_mesh.dropper_span < hi)]])
        height = height + np.interp(points, support_x, offset)
        order = np.argsort(points)
        geometry = MeasuredGeometry(position=tuple(points[order] - x0),
                                    height=tuple(height[order]),
                                    source="overlap: design heights with the rise to the anchor")
        section_spans = tuple(Span(length=s.length, dropper_positions=s.dropper_positions)
                              for s in spans[lo:hi])
        sections.append(plain.model_copy(update={"spans": section_spans,
                                                 "measured_geometry": geometry}))
    return (sections[0], sections[1]), ranges[0][0:1] + ranges[1][0:1]


def _band_triplets(lower: NDArray[np.float64]
                   ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """Nonzero (row, col, value) of a symmetric band matrix in lower storage, lower part."""
    k, j = np.nonzero(lower)
    return j + k, j, lower[k, j]


@dataclass(frozen=True)
class SectionPart:
    """One tension section's part of a merged overlap system: its own mesh, static
    configuration and system, and the merged mesh's node where its first node lies."""

    mesh: LineMesh
    configuration: StaticConfiguration
    system: CatenarySystem
    node0: int


def build_overlap_system(catenary: Catenary, element_length: float
                         ) -> tuple[CatenarySystem, StaticConfiguration]:
    """Mesh, form-find and assemble both sections and merge them (see the module docstring).

    The returned configuration holds both sections' droppers (the first section's first) and,
    as the contact-wire shape, the lower of the two wires at every node.
    """
    (first, second), (_, second_support) = section_catenaries(catenary)
    mesh = build_mesh(catenary.model_copy(update={"overlap": None}), element_length)
    offsets = (0, int(mesh.support_nodes[second_support]))
    parts: list[SectionPart | None] = []
    for section, node0 in zip((first, second), offsets, strict=True):
        section_mesh = build_mesh(section, element_length)
        global_x = mesh.node_x[node0:node0 + section_mesh.n_nodes]
        if global_x.size != section_mesh.n_nodes or not np.allclose(
                section_mesh.node_x + mesh.node_x[node0], global_x, rtol=0, atol=1e-9):
            raise AssertionError("the sections' meshes do not match the line's")
        configuration = form_find(section, section_mesh)
        parts.append(SectionPart(section_mesh, configuration,
                                 assemble_catenary(section, section_mesh, configuration), node0))
    return merge_sections(catenary, mesh, parts, 0)


def merge_sections(catenary: Catenary, mesh: LineMesh, parts: list[SectionPart | None],
                   first_support: int, *, fill_absent_support: bool = False
                   ) -> tuple[CatenarySystem, StaticConfiguration]:
    """Merge the tension sections' systems into one on ``mesh`` (see the module docstring).

    Section ``s`` takes the columns ``4 s .. 4 s + 3`` of ``dof_of``, the contact wire ``s``
    and the droppers' ``wire = s``; a section that is None (a moving window that does not
    reach it, :func:`pantocat.dynamics.window.overlap_window_system`) has no DOF there and its
    wire's height is :data:`~pantocat.fem.assembly.ABSENT_HEIGHT`.

    Parameters
    ----------
    catenary
        The line (its overlap, damping and contact-wire height).
    mesh
        The merged mesh (the line's, or a window's).
    parts
        The two sections' parts, the first section's first.
    first_support
        The line's index of the mesh's first support (0 for the whole line).
    fill_absent_support
        Where the running wire has no DOF at a support, record the other's uplift there (a
        window that holds only the other section).

    Returns
    -------
    tuple of CatenarySystem and StaticConfiguration
        The merged system (two contact wires) and its static configuration
        (:func:`merged_configuration`).
    """
    n = mesh.n_nodes
    comps = 2 * SECTION_COMPONENTS
    live = [(s, part) for s, part in enumerate(parts) if part is not None]
    local = np.full((n, comps), -1, dtype=np.int64)  # each section's own free DOF
    for s, part in live:
        cols = slice(s * SECTION_COMPONENTS, (s + 1) * SECTION_COMPONENTS)
        local[part.node0:part.node0 + part.mesh.n_nodes, cols] = part.system.dof_of
    dof_of = np.full((n, comps), -1, dtype=np.int64)
    present = local >= 0
    dof_of[present] = np.arange(int(present.sum()))
    to_global = []
    for s, part in live:
        cols = slice(s * SECTION_COMPONENTS, (s + 1) * SECTION_COMPONENTS)
        nodes = slice(part.node0, part.node0 + part.mesh.n_nodes)
        mapping = np.full(part.system.n_dofs, -1, dtype=np.int64)
        block = local[nodes, cols]
        mapping[block[block >= 0]] = dof_of[nodes, cols][block >= 0]
        to_global.append(mapping)
    size = int(present.sum())
    bands = []
    for name in ("mass", "stiffness"):
        rows, cols_, values = [], [], []
        for (_, part), mapping in zip(live, to_global, strict=True):
            r, c, v = _band_triplets(getattr(part.system, name))
            rows.append(mapping[r])
            cols_.append(mapping[c])
            values.append(v)
        # the mappings keep each section's node-major order, so row >= col stays the lower part
        bands.append(band_from_triplets(np.concatenate(rows), np.concatenate(cols_),
                                        np.concatenate(values), size))
    kd = max(b.shape[0] for b in bands) - 1
    mass, stiffness = (pad_band(b, kd) for b in bands)

    def mapped(dofs: NDArray[np.int64], mapping: NDArray[np.int64]) -> NDArray[np.int64]:
        return np.where(dofs >= 0, mapping[np.maximum(dofs, 0)], -1)

    tables = [(s, part.system.droppers, part.node0, m)
              for (s, part), m in zip(live, to_global, strict=True)]
    droppers = DropperTable(
        node=np.concatenate([t.node + node0 for _, t, node0, _ in tables]),
        wire=np.concatenate([np.full(t.node.size, s, dtype=np.int64) for s, t, _, _ in tables]),
        messenger_dof=np.concatenate([mapped(t.messenger_dof, m) for _, t, _, m in tables]),
        contact_dof=np.concatenate([mapped(t.contact_dof, m) for _, t, _, m in tables]),
        stiffness=np.concatenate([t.stiffness for _, t, _, _ in tables]),
        preload=np.concatenate([t.preload for _, t, _, _ in tables]),
        unstretched_length=np.concatenate([t.unstretched_length for _, t, _, _ in tables]),
        compression_ratio=tables[0][1].compression_ratio,
    )
    contact_wire_dof = np.stack([dof_of[:, [s * SECTION_COMPONENTS + CW_W,
                                            s * SECTION_COMPONENTS + CW_THETA]]
                                 for s in range(2)])
    static = np.zeros((2, n, 2))
    static[:, :, 0] = ABSENT_HEIGHT
    for s, part in live:
        static[s, part.node0:part.node0 + part.mesh.n_nodes] = part.configuration.contact_wire
    # the uplift at each support is the running wire's: the first section's up to the overlap's
    # middle, the second's after it
    overlap = catenary.overlap
    assert overlap is not None
    support_index = first_support + np.arange(mesh.support_nodes.size)
    running = np.where(support_index <= overlap.first_support + overlap.spans // 2, 0, 1)
    support_contact_dof = contact_wire_dof[running, mesh.support_nodes, 0]
    if fill_absent_support:
        other = contact_wire_dof[1 - running, mesh.support_nodes, 0]
        support_contact_dof = np.where(support_contact_dof >= 0, support_contact_dof, other)
    system = CatenarySystem(
        mesh=mesh, dof_of=dof_of, mass=mass, stiffness=stiffness,
        damping_alpha=catenary.damping.alpha, damping_beta=catenary.damping.beta,
        droppers=droppers, contact_wire_static=static, support_contact_dof=support_contact_dof,
        reference_height=catenary.contact_wire_height, contact_wire_dof=contact_wire_dof,
        shared_contact=False)
    return system, merged_configuration(static, [part.configuration for _, part in live])


def merged_configuration(static: NDArray[np.float64],
                         configurations: list[StaticConfiguration]) -> StaticConfiguration:
    """The static configuration of an overlap system from its sections' own: the lower of the
    two contact wires at each node (``static``, shape (2, n, 2), :data:`ABSENT_HEIGHT` where a
    section has no node) and the sections' dropper, steady-arm and support values in section
    order (the order of the merged dropper table). The messenger heights are not merged (NaN)."""
    lower = np.where(static[0, :, :1] <= static[1, :, :1], static[0], static[1])
    return StaticConfiguration(
        contact_wire=lower,
        messenger_wire=np.full((static.shape[1], 2), np.nan),
        dropper_force=np.concatenate([c.dropper_force for c in configurations]),
        dropper_length=np.concatenate([c.dropper_length for c in configurations]),
        dropper_stiffness=np.concatenate([c.dropper_stiffness for c in configurations]),
        steady_arm_force=np.concatenate([c.steady_arm_force for c in configurations]),
        messenger_support_force=np.concatenate([c.messenger_support_force
                                                for c in configurations]),
        contact_wire_target=np.concatenate([c.contact_wire_target for c in configurations]),
    )

