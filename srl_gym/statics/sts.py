"""Huo's sit-to-stand braced force: the upward support F_H the lower-limb SRL can give at the waist within its
motor torques (Huo eq. 16, with tau = J^T F of Parietti eq. 1), for the human as the triple inverted pendulum of
`srl_gym.human_motion` along sit-to-stand (Huo §II-B-2).

Sagittal plane, world coordinates (x forward, z up), ankle joint above the origin; "the feet" are at
x = 0. Segment angles are measured from the vertical, forward positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srl_gym.design import validate_design_array
from srl_gym.human import Human
from srl_gym.human_motion import STSMotion, TriplePendulum
from srl_gym.kinematics import joint_positions, srl_chain, srl_lower_ik
from srl_gym.robot import SRLStructure


def most_demanding_phase(pendulum: TriplePendulum, motion: STSMotion, n: int = 101) -> float:
    """Phase s >= seat-off at which the static knee torque is largest (the knee extensors, whose
    vastus lateralis Huo measures, carry STS); before seat-off the chair bears the body."""
    s = np.linspace(motion.seat_off, 1.0, n)
    tq = pendulum.gravity_torques(*motion.angles(s))["knee"]
    return float(s[int(np.argmax(np.abs(tq)))])


def max_vertical_support(
    joint_xz: np.ndarray, contact_xz: np.ndarray, torque_limits: np.ndarray, cap: float = np.inf
) -> np.ndarray:
    """Largest vertical force F_z a grounded planar limb can pass to its base within its joint torques.

    The limb's end is pinned at ``contact_xz`` (..., 2); joints at ``joint_xz`` (..., J, 2) with limits
    ``torque_limits`` (J,). A vertical force F at the contact needs tau_i = F (x_contact - x_i) at joint
    i (tau = J^T F, Parietti eq. 1), so F_z = min_i tau_i / |x_contact - x_i|, at most ``cap``. A joint
    straight above the contact needs no torque (the near-singular bracing posture bears any load).
    """
    dx = np.abs(np.asarray(contact_xz)[..., None, 0] - np.asarray(joint_xz)[..., 0])
    with np.errstate(divide="ignore"):
        f = np.where(dx > 0, np.asarray(torque_limits) / dx, np.inf)
    return np.minimum(f.min(axis=-1), cap)


@dataclass(frozen=True)
class BracedForce:
    """F_H per design and the SRL posture it was computed in."""

    force: np.ndarray  # (D,) [N]; 0 where the contact cannot be reached
    q: np.ndarray  # (D, 2) q2, q3 of the chosen branch [rad] (NaN if unreachable)
    joints_xz: np.ndarray  # (D, 3, 2) q2, q3 and contact in the world sagittal plane
    phase: float
    hip_xz: np.ndarray
    lean: float


def sts_braced_force(
    X: np.ndarray,
    structure: SRLStructure,
    human: Human,
    motion: STSMotion,
    phase: float | None = None,
    torque: str = "rated",
    cap: float = np.inf,
) -> BracedForce:
    """F_H of Huo eq. (16) for designs ``X`` (D, 5) at STS ``phase`` (default: the most demanding one).

    The lower-limb SRL hangs from the waist pivot (which moves and tilts with the pelvis/HAT, lumped as
    in Parietti) and its foot is pinned to the floor at x = c (each design's c) in front of the feet.
    Each inverse-kinematics branch is tried and the better is kept; unreachable contacts give F_H = 0.
    Only the free joints q2, q3 carry torque (q1, q4 are mechanically locked).
    """
    X = validate_design_array(X)
    mount = structure.mount_position(human)
    pend = TriplePendulum.from_human(human, mount[[0, 2]])
    if phase is None:
        phase = most_demanding_phase(pend, motion)
    shank, knee, lean = (float(a) for a in motion.angles(phase))
    hip = pend.joints(np.array(shank), np.array(knee), np.array(lean))["hip"]
    c, s = np.cos(lean), np.sin(lean)
    R = np.array([[c, s], [-s, c]])  # pelvis (x, z) -> world (x, z): the pelvis leans with the HAT
    ee = structure.end_effectors[structure.mode("lower").end_effector]
    contact = np.stack([X[:, 4], np.full(len(X), ee.contact_offset)], axis=-1)  # foot centre (D, 2)
    target_p = (contact - hip) @ R  # world -> pelvis: R^T (p - hip), row-vector form
    target = np.stack([target_p[:, 0], np.full(len(X), mount[1]), target_p[:, 1]], axis=-1)
    free = structure.free_joints("lower")
    motor = "rated_torque" if torque == "rated" else "peak_torque"
    limits = np.array([getattr(structure.joint_motor(i), motor) for i in free])
    chain = srl_chain(X, structure, human, "lower")
    best_f = np.zeros(len(X))
    best_q = np.full((len(X), 2), np.nan)
    best_j = np.full((len(X), 3, 2), np.nan)
    for branch in (-1, 1):
        q = srl_lower_ik(X, structure, human, target, branch=branch)
        ok = np.all(np.isfinite(q), axis=1)
        if not ok.any():
            continue
        jp = joint_positions(chain, np.where(ok[:, None], q, 0.0)[:, None, :])[:, 0]  # (D, 3, 3) pelvis
        jw = jp[..., [0, 2]] @ R.T + hip  # world sagittal
        f = np.where(ok, max_vertical_support(jw[:, :2], contact, limits, cap), 0.0)
        better = f > best_f
        best_f = np.where(better, f, best_f)
        best_q[better] = q[better]
        best_j[better] = jw[better]
    return BracedForce(best_f, best_q, best_j, phase, hip, lean)
