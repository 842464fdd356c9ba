"""One-dimensional mesh shared by the contact and messenger wires.

Both wires use the same node positions, so that droppers (vertical) join nodes of equal position.
Every support and every dropper is a node; between them the wire is split into equal elements no
longer than the requested element length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np
from numpy.typing import NDArray

from pantocat.model.catenary import Catenary

CW_W, CW_THETA, MW_W, MW_THETA, CW2_W, CW2_THETA = 0, 1, 2, 3, 4, 5
"""Component numbers of the degrees of freedom of a node: contact wire, messenger wire and, with
twin contact wires, the second contact wire (six components per node instead of four)."""


def contact_wire_components(wire: int) -> tuple[int, int]:
    """Components (w, theta) of contact wire ``wire`` (0 or 1)."""
    return (CW_W, CW_THETA) if wire == 0 else (CW2_W, CW2_THETA)


def stitch_components(catenary: Catenary) -> tuple[int, int]:
    """Components (w, theta) of the stitch wires: after the contact and messenger wires'."""
    first = 4 if catenary.contact_wire_count == 1 else 6
    return first, first + 1


def component_count(catenary: Catenary) -> int:
    """Components per node: 4, +2 with twin contact wires, +2 with stitch wires (a component
    absent at a node, e.g. a stitch wire away from the supports, has no DOF there)."""
    return (4 + (2 if catenary.contact_wire_count == 2 else 0)
            + (2 if catenary.stitch_wire is not None else 0))


@dataclass(frozen=True)
class LineMesh:
    """Nodes of the line and where the supports and droppers sit.

    Attributes
    ----------
    node_x
        Node positions along the line [m], increasing, shape (n_nodes,).
    support_nodes
        Node index of every support, both line ends included, shape (n_spans + 1,).
    dropper_nodes
        Node index of every dropper, in line order, shape (n_droppers,).
    dropper_span
        Span index (0-based) of every dropper, shape (n_droppers,).
    stitch_nodes
        First and last node of every stitch wire (its ends on the messenger), shape
        (n_stitch, 2); empty without stitch wires.
    dropper_on_stitch
        Index of the stitch wire each dropper hangs from, -1 for the messenger wire.
    """

    node_x: NDArray[np.float64]
    support_nodes: NDArray[np.int64]
    dropper_nodes: NDArray[np.int64]
    dropper_span: NDArray[np.int64]
    stitch_nodes: NDArray[np.int64]
    dropper_on_stitch: NDArray[np.int64]

    @property
    def n_nodes(self) -> int:
        return int(self.node_x.size)

    @property
    def support_x(self) -> NDArray[np.float64]:
        return self.node_x[self.support_nodes]

    @property
    def dropper_x(self) -> NDArray[np.float64]:
        return self.node_x[self.dropper_nodes]

    def element_at(self, x: float) -> int:
        """Index of the element containing position x [m] (the last one for x at the end)."""
        index = int(np.searchsorted(self.node_x, x, side="right")) - 1
        return min(max(index, 0), self.n_nodes - 2)


def build_mesh(catenary: Catenary, element_length: float) -> LineMesh:
    """Mesh the line with elements no longer than ``element_length`` [m]."""
    key_x: list[float] = [0.0]
    kinds: list[tuple[str, int]] = [("support", -1)]
    offset = 0.0
    for span_index, span in enumerate(catenary.expanded_spans):
        for position in span.dropper_positions:
            key_x.append(offset + position)
            kinds.append(("dropper", span_index))
        offset += span.length
        key_x.append(offset)
        kinds.append(("support", span_index))

    stitch = catenary.stitch_wire
    stitch_ends: list[tuple[float, float]] = []
    if stitch is not None:
        inner_supports = catenary.support_positions[1:-1]
        stitch_ends = [(x - stitch.length / 2, x + stitch.length / 2) for x in inner_supports]
        for ends in stitch_ends:
            for x in ends:
                if not any(abs(x - k) < 1e-9 for k in key_x):
                    key_x.append(x)
                    kinds.append(("stitch", -1))
        order = np.argsort(key_x, kind="stable")
        key_x = [key_x[i] for i in order]
        kinds = [kinds[i] for i in order]

    nodes = [0.0]
    support_nodes = [0]
    dropper_nodes: list[int] = []
    dropper_span: list[int] = []
    for (a, b), (kind, span_index) in zip(pairwise(key_x), kinds[1:], strict=True):
        n_elements = max(1, math.ceil((b - a) / element_length - 1e-9))
        nodes.extend(np.linspace(a, b, n_elements + 1)[1:].tolist())
        if kind == "support":
            support_nodes.append(len(nodes) - 1)
        elif kind == "dropper":
            dropper_nodes.append(len(nodes) - 1)
            dropper_span.append(span_index)
    node_x = np.asarray(nodes)
    stitch_nodes = np.array([[int(np.argmin(np.abs(node_x - a))), int(np.argmin(np.abs(node_x - b)))]
                             for a, b in stitch_ends], dtype=np.int64).reshape(-1, 2)
    dropper_x = node_x[np.asarray(dropper_nodes, dtype=np.int64)]
    on_stitch = np.full(len(dropper_nodes), -1, dtype=np.int64)
    for i, (a, b) in enumerate(stitch_ends):
        on_stitch[(dropper_x > a + 1e-9) & (dropper_x < b - 1e-9)] = i
    return LineMesh(
        node_x=node_x,
        support_nodes=np.asarray(support_nodes, dtype=np.int64),
        dropper_nodes=np.asarray(dropper_nodes, dtype=np.int64),
        dropper_span=np.asarray(dropper_span, dtype=np.int64),
        stitch_nodes=stitch_nodes,
        dropper_on_stitch=on_stitch,
    )
