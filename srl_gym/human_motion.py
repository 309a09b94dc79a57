"""Generated reference motions of the scripted human (DESIGN.md decision 3): sit-to-stand in Huo's four
stages, as joint-angle trajectories for the sagittal triple pendulum of `srl_gym.statics`.

The keyframes are ``configs/envs/sit_to_stand.yaml`` (upright sitting, trunk lean with seat support, rise,
full stance - Huo §IV-C-4; see that file for why they differ from the static metric's). In time they
are joined by a monotone cubic (PCHIP) in the phase s, with s(t) a quintic smoothstep over ``duration``,
so that velocities and accelerations are continuous (the human's feed-forward differentiates them twice).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from srl_gym.config import load_yaml, resolve_config_path
from srl_gym.statics import STSMotion, TriplePendulum


def seated_on(motion: STSMotion, pend: TriplePendulum, seat_height: float, thigh_radius: float) -> STSMotion:
    """``motion`` with the knee keyframes up to seat-off recomputed so the thighs rest on the seat."""
    knee = [sitting_knee_angle(pend, seat_height, thigh_radius, sh) if st <= motion.seat_off + 1e-12 else k
            for st, sh, k in zip(motion.stages, motion.shank, motion.knee)]
    return replace(motion, knee=tuple(knee))


def sts_motion(config: str = "sit_to_stand") -> STSMotion:
    """STS keyframes of ``configs/envs/<config>.yaml`` (degrees there, radians here)."""
    sts = load_yaml(resolve_config_path(config, "envs"))
    return STSMotion(tuple(sts["stages"]), tuple(np.deg2rad(sts["shank_deg"])), tuple(np.deg2rad(sts["knee_deg"])),
                     tuple(np.deg2rad(sts["trunk_lean_deg"])), float(sts["seat_off"]))


def sitting_knee_angle(pend: TriplePendulum, seat_height: float, thigh_radius: float, shank: float) -> float:
    """Knee flexion [rad] that puts the thigh's underside on a seat of ``seat_height`` for a given shank angle."""
    c = (seat_height + thigh_radius - pend.ankle_height - pend.shank_length * np.cos(shank)) / pend.thigh_length
    if not -0.7 <= c <= 0.7:
        base = pend.ankle_height + pend.shank_length * np.cos(shank) - thigh_radius
        lo, hi = base - 0.7 * pend.thigh_length, base + 0.7 * pend.thigh_length
        raise ValueError(f"chair_height {seat_height:.3f} m is outside [{lo:.3f}, {hi:.3f}] m for this human "
                         "(thighs within 45 deg of horizontal when seated)")
    return float(shank + np.arccos(c))  # thigh direction (knee -> hip) = shank - knee, pointing backwards


@dataclass(frozen=True)
class STSReference:
    """Joint references (ankle = shank angle, knee flexion, hip flexion) sampled every ``dt``."""

    t: np.ndarray
    q: np.ndarray  # (n, 3) [rad]
    qd: np.ndarray
    qdd: np.ndarray
    seat_off_time: float
    end_time: float  # the motion is complete (full stance) from here on


def sts_reference(motion: STSMotion, dt: float, duration: float = 2.5, sit_time: float = 0.2,
                  hold_time: float = 0.8) -> STSReference:
    """Reference joint trajectory of one sit-to-stand: ``sit_time`` upright sitting, ``duration`` through the four
    stages, ``hold_time`` standing."""
    from scipy.interpolate import PchipInterpolator

    if duration <= 0 or dt <= 0 or sit_time < 0 or hold_time < 0:
        raise ValueError(f"STS timing must be positive, got duration={duration}, dt={dt}, sit_time={sit_time}, "
                         f"hold_time={hold_time}")
    st = np.asarray(motion.stages, float)
    shank, knee, lean = (np.asarray(a, float).copy() for a in (motion.shank, motion.knee, motion.trunk_lean))
    hip = lean - shank + knee  # hip flexion = trunk lean minus thigh direction (shank - knee)
    curves = [PchipInterpolator(st, k) for k in (shank, knee, hip)]
    n = int(np.ceil((sit_time + duration + hold_time) / dt)) + 1
    t = np.arange(n) * dt
    x = np.clip((t - sit_time) / duration, 0.0, 1.0)
    s = x**3 * (10 - 15 * x + 6 * x**2)  # quintic smoothstep: zero velocity and acceleration at both ends
    q = np.stack([c(s) for c in curves], axis=1)
    qd = np.gradient(q, dt, axis=0)
    qdd = np.gradient(qd, dt, axis=0)
    # phase s at which the thighs leave the seat -> its time
    xs = np.linspace(0, 1, 100001)
    ss = xs**3 * (10 - 15 * xs + 6 * xs**2)
    t_off = sit_time + duration * float(xs[np.searchsorted(ss, motion.seat_off)])
    return STSReference(t, q, qd, qdd, t_off, sit_time + duration)


def split_sides(tau: np.ndarray, limits_right: np.ndarray, limits_left: np.ndarray,
                max_share: float = 0.7) -> tuple[np.ndarray, np.ndarray]:
    """Share a lumped (both-legs) joint torque between the legs: equally while both can, each leg clipped to
    its own strength (limits (J, 2) = lower, upper), and the stronger leg taking at most ``max_share`` of the
    total (a person with a weak leg shifts load to the other one, but only so far: lateral balance limits
    the asymmetry). Returns (right, left)."""
    tau = np.asarray(tau, float)
    sgn = np.where(tau >= 0, 1.0, -1.0)
    mag = np.abs(tau)
    cap_r = np.where(sgn > 0, limits_right[:, 1], -limits_right[:, 0])
    cap_l = np.where(sgn > 0, limits_left[:, 1], -limits_left[:, 0])
    ratio = max_share / (1.0 - max_share)
    r = np.minimum(0.5 * mag, cap_r)
    lft = np.minimum(0.5 * mag, cap_l)
    # a saturated leg: the other takes the rest, up to its own cap ...
    r_sat, l_sat = r < 0.5 * mag, lft < 0.5 * mag
    lft = np.where(r_sat & ~l_sat, np.minimum(mag - r, cap_l), lft)
    r = np.where(l_sat & ~r_sat, np.minimum(mag - lft, cap_r), r)
    # ... and the share limit: neither leg more than max_share of the total
    lft, r = np.minimum(lft, ratio * r), np.minimum(r, ratio * lft)
    return sgn * r, sgn * lft
