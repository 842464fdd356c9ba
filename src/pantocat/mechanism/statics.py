"""Statics of the single-arm linkage (SIA §2.3.1.1.2, eq 1, Figs 4-8).

* The spring mechanism's torque on the lower arm, T(θ) = n K_s δ_s(θ) d_s(θ) (SIA eq 1): each
  of the n tension springs pulls a band on the lower arm's cam, of radius d_s(θ) (the arm), and
  δ_s = preload − ∫ d_s dθ from the folded angle (:mod:`pantocat.model.linkage`).
* The static contact force the mechanism holds at each angle, by virtual work: with the
  contact force F_c pushing the head down, T δθ − Σ m_i g δz_i − F_c δh = 0 for every virtual
  δθ, so F_c = (T − Σ m_i g dz_i/dθ) / (dh/dθ), every part's weight included (the head's and
  the guide rod's at their centres of gravity).
* Independently, the joint-force equilibrium of the structure cut at its pins (SIA Fig 7): the
  lower arm, the upper arm and the coupling rod, three equations each, for the two components
  of the pin forces at A, B, C, D and the torque at A: 9 equations and 9 unknowns (SIA: "the 9
  equations and 9 variables system"). For a given contact force it gives the torque the
  mechanism must apply; at the virtual-work force it must equal T(θ) (SIA Fig 8). The head
  and half the guide rod load the upper arm at E, the other half of the guide rod at B (its
  centre of gravity is at the mean height of B and E: the same potential as in the virtual
  work).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from pantocat.errors import CaseError
from pantocat.fem.assembly import GRAVITY
from pantocat.mechanism.kinematics import (
    FloatArray,
    LinkagePose,
    _cross,
    angle_range,
    part_properties,
    pose,
)
from pantocat.model.linkage import SingleArmLinkage

if TYPE_CHECKING:
    import scipy.interpolate


@dataclass(frozen=True)
class SpringState:
    """The spring mechanism at lower-arm angles θ (SIA Fig 5, 6)."""

    angle: FloatArray  # [rad]
    deformation: FloatArray  # δ_s [m] (extension)
    arm: FloatArray  # d_s [m], signed
    torque: FloatArray  # T [N·m] of all the mechanisms


def _cam(linkage: SingleArmLinkage) -> scipy.interpolate.CubicSpline:
    # imported here, not at the top: loading a case imports this module (pantocat.io.case_file),
    # and scipy.interpolate (with the scipy.optimize, spatial and special it pulls in) cost a
    # run that has no linkage about 0.3 s (benchmarks/startup.py); only a linkage's cam needs it
    import scipy.interpolate

    return scipy.interpolate.CubicSpline(np.radians(linkage.cam_angles), np.asarray(linkage.cam_radii),
                       bc_type="natural")


def spring(linkage: SingleArmLinkage, angle: ArrayLike) -> SpringState:
    """Deformation δ_s, arm d_s and torque T = n K_s δ_s d_s (SIA eq 1) at ``angle`` [rad].

    Raises
    ------
    CaseError
        An angle where the spring would be slack (δ_s <= 0) or the cam's radius not positive.
    """
    theta = np.atleast_1d(np.asarray(angle, dtype=np.float64))
    cam = _cam(linkage)
    wound = cam.antiderivative()
    arm = np.asarray(cam(theta), dtype=np.float64)
    deformation = linkage.spring_preload - (wound(theta) - wound(math.radians(linkage.angle_min)))
    if np.any(deformation <= 0) or np.any(arm <= 0):
        raise CaseError("linkage.spring_preload", linkage.spring_preload,
                        "a preload and cam that keep the springs stretched (delta_s > 0) and "
                        "the arm positive over the angles used")
    torque = linkage.spring_count * linkage.spring_stiffness * deformation * arm
    return SpringState(theta, np.asarray(deformation, dtype=np.float64), arm,
                       np.asarray(torque, dtype=np.float64))


def spring_torque(linkage: SingleArmLinkage, angle: ArrayLike) -> FloatArray:
    """The mechanism's torque on the lower arm [N·m] (SIA eq 1, Fig 6)."""
    return spring(linkage, angle).torque


def gravity_torque(linkage: SingleArmLinkage, angle: ArrayLike) -> FloatArray:
    """Σ m_i g dz_i/dθ [N·m]: the torque on the lower arm that holds the parts' weight."""
    p = pose(linkage, angle)
    props = part_properties(linkage)
    total = np.zeros_like(p.angle)
    for part, (_, velocity, _) in p.centres(linkage).items():
        total = total + props[part][0] * GRAVITY * velocity[..., 1]
    return total


def static_contact_force(linkage: SingleArmLinkage, angle: ArrayLike) -> FloatArray:
    """The static contact force [N] the mechanism holds at ``angle`` [rad], by virtual work:
    F_c = (T − Σ m_i g dz_i/dθ) / (dh/dθ)."""
    p = pose(linkage, angle)
    return np.asarray((spring_torque(linkage, p.angle) - gravity_torque(linkage, p.angle))
                      / p.dE[..., 1], dtype=np.float64)


def _equilibrium_system(linkage: SingleArmLinkage, p: LinkagePose, k: int, force: float
                        ) -> tuple[FloatArray, FloatArray]:
    """The 9 x 9 joint equilibrium (module docstring) at pose index ``k``.

    Unknowns: A (x, z) ground on lower arm, B (x, z) upper arm on lower arm, C (x, z) rod on
    upper arm, D (x, z) ground on rod, T the torque of the base on the lower arm.
    """
    g = GRAVITY
    A, B, C, D, E = (p.A[k], p.B[k], p.C[k], p.D[k], p.E[k])
    centres = p.centres(linkage)
    G1, G2, G3 = (centres[name][0][k] for name in ("lower_arm", "upper_arm", "coupling_rod"))
    W1 = np.array([0.0, -linkage.lower_arm_mass * g])
    W2 = np.array([0.0, -linkage.upper_arm_mass * g])
    W3 = np.array([0.0, -linkage.coupling_rod_mass * g])
    half_guide = 0.5 * linkage.guide_rod_mass * g
    FE = np.array([0.0, -force - linkage.head_mass * g - half_guide])
    FB = np.array([0.0, -half_guide])  # on the upper arm at B (no moment about B)

    def moment(r: FloatArray) -> list[float]:
        """Row coefficients (fx, fz) of the moment about the origin of a force at r."""
        return [-float(r[1]), float(r[0])]

    M = np.zeros((9, 9))
    b = np.zeros(9)
    # lower arm: A + B + W1 = 0; (B-A) x B + (G1-A) x W1 + T = 0
    M[0, 0] = M[0, 2] = 1.0
    M[1, 1] = M[1, 3] = 1.0
    b[0:2] = -W1
    M[2, 2:4] = moment(B - A)
    M[2, 8] = 1.0
    b[2] = -float(_cross(G1 - A, W1))
    # upper arm: -B + C + W2 + FE + FB = 0; about B: (C-B) x C + (G2-B) x W2 + (E-B) x FE = 0
    M[3, 2], M[3, 4] = -1.0, 1.0
    M[4, 3], M[4, 5] = -1.0, 1.0
    b[3:5] = -(W2 + FE + FB)
    M[5, 4:6] = moment(C - B)
    b[5] = -float(_cross(G2 - B, W2) + _cross(E - B, FE))
    # coupling rod: -C + D + W3 = 0; about D: (C-D) x (-C) + (G3-D) x W3 = 0
    M[6, 4], M[6, 6] = -1.0, 1.0
    M[7, 5], M[7, 7] = -1.0, 1.0
    b[6:8] = -W3
    M[8, 4:6] = [-v for v in moment(C - D)]
    b[8] = -float(_cross(G3 - D, W3))
    return M, b


def joint_forces(linkage: SingleArmLinkage, angle: float, contact_force: float
                 ) -> dict[str, FloatArray | float]:
    """Pin forces [N] and the torque [N·m] the mechanism must apply at ``angle`` [rad] under a
    vertical ``contact_force`` [N] on the head (SIA Fig 7): keys ``A``, ``B``, ``C``, ``D``
    (each (x, z), the force on the lower arm at A and B, on the upper arm at C, on the rod at D)
    and ``torque``."""
    p = pose(linkage, [angle])
    M, b = _equilibrium_system(linkage, p, 0, contact_force)
    x = np.asarray(np.linalg.solve(M, b), dtype=np.float64)
    return {"A": x[0:2], "B": x[2:4], "C": x[4:6], "D": x[6:8], "torque": float(x[8])}


def required_torque(linkage: SingleArmLinkage, angle: ArrayLike, contact_force: ArrayLike
                    ) -> FloatArray:
    """The torque on the lower arm [N·m] that holds ``contact_force`` [N] at ``angle`` [rad],
    from the joint equilibrium of the cut structure (SIA Fig 7, the red curve of Fig 8)."""
    p = pose(linkage, angle)
    forces = np.broadcast_to(np.asarray(contact_force, dtype=np.float64), p.angle.shape)
    out = np.empty(p.angle.shape)
    for k in range(p.angle.size):
        M, b = _equilibrium_system(linkage, p, k, float(forces[k]))
        out[k] = np.linalg.solve(M, b)[8]
    return out


def force_curve(linkage: SingleArmLinkage, points: int = 61
                ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Angle [rad], head height [m] and static contact force [N] over the working range."""
    lo, hi = angle_range(linkage)
    theta = np.linspace(lo, hi, points)
    p = pose(linkage, theta)
    return theta, p.head_height(linkage), static_contact_force(linkage, theta)


__all__ = ["GRAVITY", "SpringState", "force_curve", "gravity_torque", "joint_forces",
           "required_torque", "spring", "spring_torque", "static_contact_force"]
