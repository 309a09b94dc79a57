"""Generated reference motions of the scripted human (DESIGN.md decision 3): sit-to-stand in Huo's four
stages, as joint-angle trajectories for the sagittal triple pendulum (:class:`TriplePendulum`, Huo §II-B-2), whose
key postures (:class:`STSMotion`) the static metric of `srl_gym.statics.sts` also uses.

The keyframes are ``configs/envs/sit_to_stand.yaml`` (upright sitting, trunk lean with seat support, rise,
full stance - Huo §IV-C-4; see that file for why they differ from the static metric's). In time they
are joined by a monotone cubic (PCHIP) in the phase s, with s(t) a quintic smoothstep over ``duration``,
so that velocities and accelerations are continuous (the human's feed-forward differentiates them twice).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from srl_gym.config import load_yaml, resolve_config_path
from srl_gym.human import Human

#: Standard gravity [m/s^2] of the analytic (non-MuJoCo) models; the MuJoCo scenes use the same value
#: (``mjModel.opt.gravity``) and the envs read it from their model.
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


# ------------------------------------------------------------------------------------------ treadmill gait
@dataclass(frozen=True)
class GaitLeg:
    """Sagittal leg geometry of the gait model: thigh, shank, and a foot sole from heel to toe [m]."""

    thigh: float
    shank: float
    ankle_height: float
    heel: float  # sole behind the ankle
    foot: float  # sole length, heel to toe

    @classmethod
    def of(cls, human) -> GaitLeg:
        s = human.segments
        return cls(s["thigh_r"].length, s["shank_r"].length, human.dims["ankle_height"], human.dims["foot_heel"],
                   s["foot_r"].length)

    def points(self, hip: np.ndarray, knee: np.ndarray, ankle: np.ndarray) -> dict[str, np.ndarray]:
        """Planar FK in the pelvis frame (x forward, z up; origin at the hip joint) with the model's signs: hip
        + = flexion (thigh forward), knee + = flexion, ankle + = dorsiflexion. Returns (..., 2) points of the
        knee, ankle, heel and toe (sole corners) and the foot pitch (toe up +)."""
        h, k, a = (np.asarray(v, float) for v in (hip, knee, ankle))
        knee_p = self.thigh * np.stack([np.sin(h), -np.cos(h)], -1)
        ankle_p = knee_p + self.shank * np.stack([np.sin(h - k), -np.cos(h - k)], -1)
        pitch = h - k + a
        c, s = np.cos(pitch)[..., None], np.sin(pitch)[..., None]

        def sole(x):
            z = -self.ankle_height
            return ankle_p + np.concatenate([x * c - z * s, x * s + z * c], -1)

        return {"knee": knee_p, "ankle": ankle_p, "heel": sole(-self.heel), "toe": sole(self.foot - self.heel),
                "pitch": pitch}

    def ankle(self, hip: float, knee: float) -> np.ndarray:
        """The ankle (x, z) of the planar FK (``points``), alone."""
        hk = hip - knee
        return np.array([self.thigh * np.sin(hip) + self.shank * np.sin(hk),
                         -self.thigh * np.cos(hip) - self.shank * np.cos(hk)])

    def lowest(self, q: np.ndarray) -> np.ndarray:
        """Height of the lowest sole corner below the hip [m, negative] for joint angles q (..., 3)."""
        p = self.points(q[..., 0], q[..., 1], q[..., 2])
        return np.minimum(p["heel"][..., 1], p["toe"][..., 1])


class FourierSeries:
    """Periodic curve a0 + sum_k a_k cos(2 pi k p) + b_k sin(2 pi k p) over the gait phase p in [0, 1)."""

    def __init__(self, coef: np.ndarray):
        self.coef = np.asarray(coef, float)
        self.k = 2 * np.pi * np.arange(1, (len(self.coef) - 1) // 2 + 1)

    @classmethod
    def fit(cls, phase: np.ndarray, values: np.ndarray, harmonics: int) -> FourierSeries:
        """Least-squares fit to samples of one cycle."""
        cols = [np.ones_like(phase)]
        for w in 2 * np.pi * np.arange(1, harmonics + 1):
            cols += [np.cos(w * phase), np.sin(w * phase)]
        coef, *_ = np.linalg.lstsq(np.stack(cols, 1), values, rcond=None)
        return cls(coef)

    def value_and_derivatives(self, p: float) -> tuple[float, float, float]:
        """(value, d/dp, d2/dp2) at one phase p, from one evaluation of the harmonics."""
        P = p * self.k
        c, s = np.cos(P), np.sin(P)
        a, b = self.coef[1::2], self.coef[2::2]
        ka, kb = self.k * a, self.k * b
        return (float(self.coef[0] + c @ a + s @ b), float(-s @ ka + c @ kb),
                float(-c @ (self.k * ka) - s @ (self.k * kb)))

    def __call__(self, p, derivative: int = 0) -> np.ndarray:
        """Value (or d/dp, d2/dp2) at phase p."""
        P = np.multiply.outer(np.asarray(p, float), self.k)
        a, b = self.coef[1::2], self.coef[2::2]
        if derivative == 0:
            return self.coef[0] + np.cos(P) @ a + np.sin(P) @ b
        if derivative == 1:
            return (-np.sin(P) * self.k) @ a + (np.cos(P) * self.k) @ b
        if derivative == 2:
            return (-np.cos(P) * self.k**2) @ a + (-np.sin(P) * self.k**2) @ b
        raise ValueError(f"derivative must be 0, 1 or 2, got {derivative}")


def stacked_values(coef: np.ndarray, k: np.ndarray, p: float) -> np.ndarray:
    """Values at one phase ``p`` of several `FourierSeries` with the same harmonics ``k``, their coefficients stacked
    as columns of ``coef`` (2K+1, m): one cosine / sine evaluation for all of them."""
    P = p * k
    return coef[0] + np.cos(P) @ coef[1::2] + np.sin(P) @ coef[2::2]


def _periodic_pchip(phase: np.ndarray, values: np.ndarray):
    from scipy.interpolate import PchipInterpolator

    x = np.concatenate([phase - 1, phase, phase + 1, [2.0]])
    return PchipInterpolator(x, np.concatenate([values, values, values, values[:1]]))


@dataclass(frozen=True)
class GaitReference:
    """One leg's periodic joint references (hip, knee, ankle) and the pelvis height over the gait phase.

    The other leg is the same curve half a cycle later. ``q(p)``/``qd(p)``/``qdd(p)`` are in rad, rad/s and
    rad/s^2 (time derivatives, for the stride time); ``pelvis_z(p)`` is the height of the hip joints above the
    belt when the lower foot of the two touches it.
    """

    joints: tuple[FourierSeries, FourierSeries, FourierSeries]
    pelvis: FourierSeries
    stride_time: float
    speed: float  # belt speed [m/s]
    toe_off: float  # phase of toe-off in the source table (start of the swing lift)
    contact_on: float  # phase at which the reference sole reaches the belt (heel strike of the kinematics)
    contact_off: float  # phase at which it leaves it (stance = [contact_on, contact_off))
    hip_scale: float  # hip excursion scale that matches the stance foot to the belt speed
    swing_lift_deg: float  # added knee flexion (and half of it at the hip) in mid swing for toe clearance
    leg: GaitLeg
    source: str

    def q(self, p) -> np.ndarray:
        return np.stack([f(p) for f in self.joints], -1)

    def state(self, p) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) of the three joints at the phases ``p`` (n,), each (n, 3): one product per derivative
        with the stacked coefficients (the env's per-step path)."""
        if not hasattr(self, "_stack"):
            object.__setattr__(self, "_stack", np.stack([f.coef for f in self.joints], 1))  # (2K+1, 3)
        C, k = self._stack, self.joints[0].k
        P = np.multiply.outer(np.asarray(p, float), k)
        c, s = np.cos(P), np.sin(P)
        a, b = C[1::2], C[2::2]
        q = C[0] + c @ a + s @ b
        qd = ((-s * k) @ a + (c * k) @ b) / self.stride_time
        qdd = ((-c * k**2) @ a + (-s * k**2) @ b) / self.stride_time**2
        return q, qd, qdd

    def qd(self, p) -> np.ndarray:
        return np.stack([f(p, 1) for f in self.joints], -1) / self.stride_time

    def qdd(self, p) -> np.ndarray:
        return np.stack([f(p, 2) for f in self.joints], -1) / self.stride_time**2

    def pelvis_z(self, p, derivative: int = 0) -> np.ndarray:
        return self.pelvis(p, derivative) / self.stride_time**derivative

    def pelvis_state(self, p: float) -> tuple[float, float, float]:
        """Pelvis height [m], vertical velocity [m/s] and acceleration [m/s^2] at one phase."""
        z, zd, zdd = self.pelvis.value_and_derivatives(p)
        T = self.stride_time
        return z, zd / T, zdd / T**2

    def in_stance(self, p) -> np.ndarray:
        """The reference sole is on the belt (between the kinematic heel strike and toe-off)."""
        p = np.mod(p, 1.0)
        return (p >= self.contact_on) & (p < self.contact_off)

    def sole(self, p) -> np.ndarray:
        """Point under the ankle on the sole (pelvis frame, (x, z)) of the leg at phase p."""
        q = self.q(p)
        pts = self.leg.points(q[..., 0], q[..., 1], q[..., 2])
        c, s = np.cos(pts["pitch"])[..., None], np.sin(pts["pitch"])[..., None]
        return pts["ankle"] + np.concatenate([self.leg.ankle_height * s, -self.leg.ankle_height * c], -1)


CONTACT_TOL = 0.003  # a reference sole within this height of the belt is on it [m]
PELVIS_HARMONICS = 2  # pelvis height: stride harmonics 1-2 (the legs alternate: the step frequency), a smooth bob


def gait_reference(leg: GaitLeg, config: str = "gait", speed_kmh: float | None = None,
                   stride_time: float | None = None, min_clearance: float = 0.01, n: int = 400) -> GaitReference:
    """Treadmill gait reference of ``configs/envs/<config>.yaml``, adapted to ``leg`` and the belt speed.

    1. periodic PCHIP through the phase-boundary angles, sampled at ``n`` phases;
    2. the hip excursion about its cycle mean scaled so the ankle moves backwards by speed x stance time over
       the stance phase (the stance foot stays on the belt);
    3. a sin^2 swing lift (knee flexion A, hip flexion A/2 over toe-off..100 %), A the smallest (0.5 deg steps)
       giving ``min_clearance`` of the swing sole over mid swing (the phase-boundary values, being sparse,
       drag the toe at slow speed);
    4. a Fourier series of ``harmonics`` terms fitted to each joint and to the pelvis height (the hip joints'
       height when the lower of the two feet is on the belt);
    5. the stance phase of the kinematics: where the sole is within ``CONTACT_TOL`` of the belt.
    """
    from scipy.optimize import brentq

    g = load_yaml(resolve_config_path(config, "envs"))
    speed = float(g["speed_kmh"] if speed_kmh is None else speed_kmh) / 3.6
    T = float(g["stride_time_s"] if stride_time is None else stride_time)
    if not 0.0 < speed <= 2.0:
        raise ValueError(f"gait speed must be in (0, 7.2] km/h, got {speed * 3.6!r}")
    if not 0.5 <= T <= 3.0:
        raise ValueError(f"stride_time must be in [0.5, 3] s, got {T!r}")
    ph = np.asarray(g["phase_pct"], float) / 100.0
    toe_off = float(g["toe_off_pct"]) / 100.0
    K = int(g["harmonics"])
    p = np.arange(n) / n
    base = np.stack([_periodic_pchip(ph, np.deg2rad(np.asarray(g[k], float)))(p)
                     for k in ("hip_deg", "knee_deg", "ankle_deg")], -1)
    mean_hip = base[:, 0].mean()
    i_off = int(round(toe_off * n))

    def shaped(scale, lift_deg):
        q = base.copy()
        q[:, 0] = mean_hip + scale * (base[:, 0] - mean_hip)
        bump = np.where(p >= toe_off, np.sin(np.pi * (p - toe_off) / (1 - toe_off)) ** 2, 0.0) * np.deg2rad(lift_deg)
        q[:, 1] += bump
        q[:, 0] += 0.5 * bump
        return q

    def slip(scale):
        ankle = leg.points(*shaped(scale, 0.0)[[0, i_off]].T)["ankle"]
        return (ankle[1, 0] - ankle[0, 0]) + speed * toe_off * T

    if slip(0.05) * slip(3.0) > 0:
        raise ValueError(f"no hip excursion matches a belt speed of {speed * 3.6:.2f} km/h with stride time {T} s")
    scale = brentq(slip, 0.05, 3.0, xtol=1e-10)

    def heights(q):
        low = leg.lowest(q)
        other = np.roll(low, n // 2)
        return FourierSeries.fit(p, np.maximum(-low, -other), PELVIS_HARMONICS)(p), low

    mid = (p > toe_off + 0.06) & (p < 0.9)
    lift = 0.0
    while True:
        q = shaped(scale, lift)
        pelvis, low = heights(q)
        if (low + pelvis)[mid].min() >= min_clearance or lift >= 40.0:
            break
        lift += 0.5
    if (low + pelvis)[mid].min() < min_clearance:
        raise ValueError(f"no swing lift up to 40 deg gives {min_clearance} m toe clearance")
    joints = tuple(FourierSeries.fit(p, q[:, j], K) for j in range(3))
    on_belt = (low + pelvis) < CONTACT_TOL
    first = int(np.argmax(on_belt & (p < toe_off)))
    last = int(np.nonzero(on_belt & (p < toe_off + 0.1))[0].max())
    return GaitReference(joints, FourierSeries.fit(p, pelvis, PELVIS_HARMONICS), T, speed, toe_off, float(p[first]),
                         float(p[last] + 1.0 / n), float(scale), lift, leg, str(g.get("source", "")))
