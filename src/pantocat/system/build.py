"""Mesh, form-find and assemble the catenary of a case (a simple line or an overlap)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pantocat.fem.assembly import CatenarySystem, assemble_catenary
from pantocat.fem.mesh import build_mesh
from pantocat.model.case import Case
from pantocat.statics.form_finding import StaticConfiguration, form_find
from pantocat.system.overlap import build_overlap_system


def build_system(case: Case, contact_wire_section: NDArray[np.float64] | None = None,
                 free_ends: tuple[bool, bool] = (False, False)
                 ) -> tuple[CatenarySystem, StaticConfiguration]:
    """Mesh, form-find and assemble the catenary of ``case``.

    Parameters
    ----------
    case
        The case (its catenary and ``run.element_length`` [m] are used).
    contact_wire_section
        A worn contact wire's remaining section per element [-] (see
        :func:`pantocat.fem.assembly.assemble_catenary`); None: the new wire. Not available with
        an overlap.
    free_ends
        Leave the wires' end displacements free at the first / last support (a moving window's
        cut ends, :mod:`pantocat.dynamics.window`); not available with an overlap.

    Returns
    -------
    tuple of CatenarySystem and StaticConfiguration
        The assembled system and its form-found static configuration.
    """
    if case.catenary.overlap is not None:
        if contact_wire_section is not None:
            raise ValueError("a worn contact-wire section is not available with an overlap")
        if any(free_ends):
            raise ValueError("free ends are not available with an overlap")
        return build_overlap_system(case.catenary, case.run.element_length)
    mesh = build_mesh(case.catenary, case.run.element_length)
    configuration = form_find(case.catenary, mesh)
    return (assemble_catenary(case.catenary, mesh, configuration, contact_wire_section,
                               free_ends),
            configuration)
