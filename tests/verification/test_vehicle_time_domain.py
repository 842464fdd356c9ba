"""The vehicle's frequency-domain roof motion against a direct time integration (issue 7, seed
003). Slow: scipy's Radau integrates the 10-DOF vehicle over 5 s at tight tolerances (about a
minute); moved here from ``tests/unit/test_vehicle.py``."""

from __future__ import annotations

import numpy as np
import pytest

from pantocat import catalog
from pantocat.model.vehicle import Vehicle
from pantocat.vehicle.dynamics import roof_motion, vehicle_matrices
from pantocat.vehicle.study import profile_window

pytestmark = pytest.mark.slow

AVE = Vehicle.model_validate(catalog.get("ave-s103", "vehicle").data)


def test_a_sinusoidal_profile_drives_the_roof_like_the_time_integrated_vehicle() -> None:
    """roof_motion (frequency domain, profile tapered in) against a direct time integration of
    the same vehicle on rigid rails (scipy solve_ivp) over the same sinusoidal profile."""
    from scipy.integrate import solve_ivp

    vehicle = Vehicle.model_validate({**AVE.model_dump(), "contact_stiffness": 2e8,
                                      "contact_damping": 2e5})
    speed, dt, n = 50.0, 2e-3, 2500
    x = np.arange(-100.0, 400.0, 0.05)
    profile = 0.004 * np.sin(2 * np.pi * x / 40.0) * profile_window(x, 20.0, 150.0, 30.0)
    motion = roof_motion(vehicle, None, x, profile, speed, 0.0, n, dt)
    mass, damping, stiffness, wheels = vehicle_matrices(vehicle)
    offsets = np.array(vehicle.wheel_positions) - vehicle.pantograph_position
    b = np.zeros((10, 4))
    b[wheels, np.arange(4)] = 1.0
    k_all = stiffness + vehicle.contact_stiffness * b @ b.T
    c_all = damping + vehicle.contact_damping * b @ b.T
    slope = np.gradient(profile, x)
    inverse = np.linalg.inv(mass)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        z, v = y[:10], y[10:]
        positions = speed * t + offsets
        r = np.interp(positions, x, profile)
        rdot = speed * np.interp(positions, x, slope)
        force = b @ (vehicle.contact_stiffness * r + vehicle.contact_damping * rdot)
        return np.concatenate([v, inverse @ (force - c_all @ v - k_all @ z)])

    t = np.arange(n) * dt
    # the system is linear: its constant Jacobian spares Radau the finite differences
    jacobian = np.block([[np.zeros((10, 10)), np.eye(10)],
                         [-inverse @ k_all, -inverse @ c_all]])
    # rtol 1e-6: far tighter than the comparison's 2e-3 of the peak (1e-8 took 4x as long)
    sol = solve_ivp(rhs, (0, t[-1]), np.zeros(20), t_eval=t, method="Radau", rtol=1e-6,
                    atol=1e-9, jac=jacobian)
    roof = sol.y[0] + vehicle.pantograph_position * sol.y[1]
    assert np.abs(roof).max() > 1e-3  # the roof does move
    np.testing.assert_allclose(motion.displacement, roof, rtol=0, atol=2e-3 * np.abs(roof).max())
    np.testing.assert_allclose(motion.profile, np.interp(speed * t, x, profile), atol=1e-12)
