"""The static solver's dropper columns, solved on demand (pantocat.statics.equilibrium)."""

from __future__ import annotations

import numpy as np
import pytest

from pantocat.fem.assembly import CatenarySystem
from pantocat.model.case import Case
from pantocat.statics.equilibrium import StaticSolver
from pantocat.system.build import build_system


def _dense(lower: np.ndarray) -> np.ndarray:
    kd1, n = lower.shape
    full = np.zeros((n, n))
    for k in range(kd1):
        idx = np.arange(n - k)
        full[idx + k, idx] = lower[k, : n - k]
        full[idx, idx + k] = lower[k, : n - k]
    return full


@pytest.fixture(scope="module")
def system(three_span_case: Case) -> CatenarySystem:
    return build_system(three_span_case)[0]


def test_dropper_columns_match_a_dense_solve_and_are_cached(system: CatenarySystem) -> None:
    solver = StaticSolver(system)
    drop = system.droppers
    picked = np.array([3, 0, drop.node.size - 1])
    columns = solver.dropper_columns(picked)
    k = _dense(system.stiffness)
    for col, d in enumerate(picked):
        source = np.zeros(system.n_dofs)
        source[drop.messenger_dof[d]] += 1.0
        source[drop.contact_dof[d]] -= 1.0
        expected = np.linalg.solve(k, source)
        # a banded Cholesky against a dense LU of the same matrix (condition ~1e8): round-off
        np.testing.assert_allclose(columns[:, col], expected, rtol=0,
                                   atol=1e-9 * np.abs(expected).max())
    # kept: asking again returns the very same numbers, and a solver for the same stiffness
    # (with_system) sees them without solving again
    again = solver.dropper_columns(picked[::-1])
    assert np.array_equal(again, columns[:, ::-1])
    other = solver.with_system(system)
    assert other._columns is solver._columns
    assert solver.dropper_columns(np.zeros(0, dtype=np.int64)).shape == (system.n_dofs, 0)


def test_a_strong_push_slackens_droppers_and_their_correction_cancels_the_tension(
        system: CatenarySystem) -> None:
    solver = StaticSolver(system)
    drop = system.droppers
    x = float(system.mesh.node_x[drop.node[4]])  # under a dropper of the middle span
    state = solver.solve(x, 2000.0)  # far above the droppers' preload near x
    assert state.slack.any()
    assert set(solver._columns) == set(np.flatnonzero(state.slack).tolist())
    u = state.displacement
    stretch = u[drop.messenger_dof] - u[drop.contact_dof]
    tension = drop.preload + drop.stiffness * stretch
    # a slack dropper carries compression_ratio times its (negative) bar force: the solver's
    # correcting force makes up the difference (SIA eq 15-16), to the solve's round-off
    slack = state.slack
    ratio = drop.compression_ratio
    np.testing.assert_allclose(state.slack_force[slack], (1.0 - ratio) * tension[slack],
                               rtol=1e-9, atol=1e-9)
    assert np.all(tension[slack] < 0.0) and np.all(tension[~slack] >= 0.0)
