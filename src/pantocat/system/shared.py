"""The part of a run that depends only on the catenary, the mesh and the integrator.

Runs whose cases agree on :func:`shared_key` (speed, pantograph, contact stiffness, run length
and statistics may differ) reuse one :class:`SharedSystem`: the assembled matrices, the factorized
effective matrix of the time step and the static solver. The time loop's operators built from the
factor (scaled factor, dropper influence columns) are :mod:`pantocat.dynamics`' own, built once
per shared system (:func:`pantocat.dynamics.simulate.time_loop_operators`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pantocat.fem.assembly import CatenarySystem
from pantocat.fem.banded import cholesky
from pantocat.model.case import Case, check_case
from pantocat.statics.equilibrium import StaticSolver
from pantocat.statics.form_finding import StaticConfiguration
from pantocat.system.build import build_system
from pantocat.system.integrators import IntegratorCoefficients


@dataclass(frozen=True, eq=False)
class SharedSystem:
    """The part of a prepared run that depends only on the catenary, the mesh and the integrator:
    assembled matrices, the factorized effective matrix and the static solver.

    Runs whose cases agree on :func:`shared_key` (speed, pantograph, contact stiffness, run
    length and statistics may differ) reuse one of these (see
    :func:`pantocat.dynamics.simulate.prepare`). Compared by identity.
    """

    key: str
    """:func:`shared_key` of the case it was built for."""
    system: CatenarySystem
    configuration: StaticConfiguration
    coefficients: IntegratorCoefficients
    effective_matrix: NDArray[np.float64]
    """S = p M + q K of the time step in lower band storage, shape (kd + 1, n) [N/m]."""
    factor: NDArray[np.float64]
    """Cholesky factor of :attr:`effective_matrix`, lower band storage, shape (kd + 1, n)."""
    static_solver: StaticSolver
    contact_wire_section: NDArray[np.float64] | None = None
    """The worn contact wire's remaining section per element the matrices were built with
    (None: the new wire)."""


SHARED_FIELDS = ("catenary", "run.element_length", "run.time_step", "run.integrator",
                 "run.newmark_beta", "run.newmark_gamma", "run.hht_alpha")
"""The case fields on which :func:`shared_key` depends (the integrator's through its effective
coefficients, so a parameter of the integrator not in use changes nothing)."""


def shared_key(case: Case) -> str:
    """The fields that fix the catenary matrices and the time-step operator, as canonical JSON.

    Two cases with equal keys can share one :class:`SharedSystem` (built for the new wire or,
    with :attr:`SharedSystem.contact_wire_section`, for a worn one).

    Parameters
    ----------
    case
        The case.

    Returns
    -------
    str
        Canonical JSON of the catenary, the element length [m] and the integrator's effective
        coefficients (time step [s], alpha, beta, gamma).
    """
    co = IntegratorCoefficients.from_run(case.run)
    return json.dumps({
        "catenary": case.catenary.model_dump(mode="json"),
        "element_length": case.run.element_length,
        # the integrator through its effective coefficients: parameters of the integrator not
        # in use do not matter
        "integrator": {"dt": co.dt, "alpha": co.alpha, "beta": co.beta, "gamma": co.gamma},
    }, sort_keys=True)


def prepare_shared(case: Case, contact_wire_section: NDArray[np.float64] | None = None
                   ) -> SharedSystem:
    """Build the matrices of ``case`` that runs with the same :func:`shared_key` reuse: the
    expensive part of :func:`pantocat.dynamics.simulate.prepare` (mesh, form finding, assembly,
    factorization, the static solver's dropper columns).

    Parameters
    ----------
    case
        The case; the relations between its fields are checked first
        (:func:`pantocat.model.case.check_case`). Whether the solver can run it is
        :func:`pantocat.dynamics.feasibility.check_feasible` (which ``prepare`` calls).
    contact_wire_section
        A worn contact wire's remaining section per element [-]
        (:func:`pantocat.fem.assembly.assemble_catenary`); None: the new wire.

    Returns
    -------
    SharedSystem
        The shared part of the run.
    """
    check_case(case)
    run = case.run
    system, configuration = build_system(case, contact_wire_section)
    coefficients = IntegratorCoefficients.from_run(run)
    p, q = coefficients.effective_scalars(system.damping_alpha, system.damping_beta)
    s_lower = p * system.mass + q * system.stiffness
    factor = cholesky(s_lower)
    solver = StaticSolver(system)
    return SharedSystem(shared_key(case), system, configuration, coefficients, s_lower, factor,
                        solver, contact_wire_section)
