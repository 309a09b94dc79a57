"""Static force analysis: the human as a triple inverted pendulum along sit-to-stand (Huo §II-B-2) and
the upward support F_H the lower-limb SRL can give at the waist within its motor torques (Huo eq. 16,
with tau = J^T F of Parietti eq. 1).

Sagittal plane, world coordinates (x forward, z up), ankle joint above the origin; "the feet" are at
x = 0. Segment angles are measured from the vertical, forward positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srl_gym.design import validate_design_array
from srl_gym.human import Human
from srl_gym.kinematics import joint_positions, srl_chain, srl_lower_ik
from srl_gym.robot import SRLStructure

G = 9.81


@dataclass(frozen=True)
class STSMotion:
    """Sit-to-stand key postures (Huo §IV-C-4: upright sitting, trunk lean with seat support, rise,
    full stance) as functions of the phase s in [0, 1], piecewise linear between keyframes [rad]."""

    stages: tuple[float, ...]
    shank: tuple[float, ...]  # shank (ankle->knee) from vertical, forward +
    knee: tuple[float, ...]  # knee flexion
    trunk_lean: tuple[float, ...]  # HAT (hip->shoulder) from vertical, forward +
    seat_off: float  # phase at which the thighs leave the seat

    def __post_init__(self) -> None:
        n = len(self.stages)
        if not (len(self.shank) == len(self.knee) == len(self.trunk_lean) == n) or n < 2:
            raise ValueError("STS keyframes must all have the same length >= 2")
        if any(b <= a for a, b in zip(self.stages, self.stages[1:])) or self.stages[0] != 0 or self.stages[-1] != 1:
            raise ValueError(f"STS stages must increase from 0 to 1, got {list(self.stages)}")
        if not 0.0 <= self.seat_off < 1.0:
            raise ValueError(f"seat_off must be in [0, 1), got {self.seat_off}")

    def angles(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.asarray(s, float)
        return (np.interp(s, self.stages, self.shank), np.interp(s, self.stages, self.knee),
                np.interp(s, self.stages, self.trunk_lean))


@dataclass(frozen=True)
class TriplePendulum:
    """Shin (shank + foot), thigh and HAT of both legs, from the human body model (Huo §II-B-2)."""

    shank_length: float
    thigh_length: float
    ankle_height: float
    m_shin: float
    m_thigh: float
    m_hat: float
    shin_com: float  # from the ankle along the shank [m]
    thigh_com: float  # from the knee along the thigh [m]
    hat_com: float  # from the hip along the trunk [m]
    hip_to_pivot: np.ndarray  # (x, z) of the SRL q1 pivot in the pelvis frame [m]

    @classmethod
    def from_human(cls, human: Human, pivot_xz: np.ndarray) -> TriplePendulum:
        seg = human.segments
        ls, lt = seg["shank_r"].length, seg["thigh_r"].length
        m_shank, m_foot, m_thigh = seg["shank_r"].mass, seg["foot_r"].mass, seg["thigh_r"].mass
        # shin = shank + foot (the foot lumped at the ankle: it rests on the floor)
        shin_com = (m_shank * (ls + seg["shank_r"].com[2])) / (m_shank + m_foot)
        thigh_com = lt + seg["thigh_r"].com[2]  # com z is negative (below the hip)
        legs = {"thigh_r", "thigh_l", "shank_r", "shank_l", "foot_r", "foot_l"}
        hat = [(n, s) for n, s in seg.items() if n not in legs]
        m_hat = sum(s.mass for _, s in hat)
        z_hat = sum(s.mass * (human.segment_origin(n) + s.com)[2] for n, s in hat) / m_hat
        return cls(ls, lt, human.dims["ankle_height"], 2 * (m_shank + m_foot), 2 * m_thigh, m_hat,
                   shin_com, lt - thigh_com, z_hat, np.asarray(pivot_xz, float))

    def joints(self, shank: np.ndarray, knee: np.ndarray, lean: np.ndarray) -> dict[str, np.ndarray]:
        """Joint and CoM positions (..., 2) in the sagittal plane for the given segment angles."""
        u = lambda a: np.stack([np.sin(a), np.cos(a)], axis=-1)  # noqa: E731
        ankle = np.broadcast_to(np.array([0.0, self.ankle_height]), np.shape(shank) + (2,))
        knee_p = ankle + self.shank_length * u(shank)
        thigh_dir = shank - knee  # knee -> hip
        hip = knee_p + self.thigh_length * u(thigh_dir)
        return {
            "ankle": ankle, "knee": knee_p, "hip": hip,
            "shin_com": ankle + self.shin_com * u(shank),
            "thigh_com": knee_p + self.thigh_com * u(thigh_dir),
            "hat_com": hip + self.hat_com * u(lean),
        }

    def gravity_torques(self, shank: np.ndarray, knee: np.ndarray, lean: np.ndarray) -> dict[str, np.ndarray]:
        """Static joint torques [N m] the human must produce to hold the posture without support.

        Sign: positive = the weight above the joint lies in front of it (tends to rotate it forward).
        """
        p = self.joints(shank, knee, lean)
        w_hat, w_thigh, w_shin = self.m_hat * G, self.m_thigh * G, self.m_shin * G
        hip = w_hat * (p["hat_com"][..., 0] - p["hip"][..., 0])
        knee_t = hip + w_hat * (p["hip"][..., 0] - p["knee"][..., 0]) \
            + w_thigh * (p["thigh_com"][..., 0] - p["knee"][..., 0])
        ankle = (w_hat * (p["hat_com"][..., 0] - p["ankle"][..., 0])
                 + w_thigh * (p["thigh_com"][..., 0] - p["ankle"][..., 0])
                 + w_shin * (p["shin_com"][..., 0] - p["ankle"][..., 0]))
        return {"ankle": ankle, "knee": knee_t, "hip": hip}

    def body_weight(self) -> float:
        return (self.m_hat + self.m_thigh + self.m_shin) * G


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
