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


# ============================================================================ Parietti 2014 bracing
def planar_jacobian(lengths, a1, a2) -> np.ndarray:
    """3x3 Jacobian of a planar 2-link chain plus a third revolute joint at its end (Parietti App. A):
    rows (x, y, orientation), columns (joint 1, joint 2, joint 3); a1 absolute, a2 relative [rad]."""
    l1, l2 = lengths
    s1, c1, s12, c12 = np.sin(a1), np.cos(a1), np.sin(a1 + a2), np.cos(a1 + a2)
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12, 0.0],
                     [l1 * c1 + l2 * c12, l2 * c12, 0.0],
                     [1.0, 1.0, 1.0]])


def planar_end(lengths, a1, a2) -> np.ndarray:
    """End point of the planar 2-link chain from its base at the origin."""
    l1, l2 = lengths
    return np.array([l1 * np.cos(a1) + l2 * np.cos(a1 + a2), l1 * np.sin(a1) + l2 * np.sin(a1 + a2)])


def load_bearing_efficiency(J_R: np.ndarray, J_E: np.ndarray, W_R=None, W_E=None) -> float:
    """eta_min = lambda_min(B^-1 A), A = J_R W_R J_R^T, B = J_E W_E J_E^T (Parietti eqs. 6-8)."""
    W_R = np.eye(J_R.shape[1]) if W_R is None else W_R
    W_E = np.eye(J_E.shape[1]) if W_E is None else W_E
    A = J_R @ W_R @ J_R.T
    B = J_E @ W_E @ J_E.T
    return float(np.min(np.real(np.linalg.eigvals(np.linalg.solve(B, A)))))


def external_load(mass: float, d_w: float, beta: float, g: float = G) -> np.ndarray:
    """Hip force/moment the legs (and the robot) must produce to hold the torso: (0, m g, m g d_w cos beta)
    (Parietti §III-A; the sign is that of the support, opposite to the gravity load)."""
    return np.array([0.0, mass * g, mass * g * d_w * np.cos(beta)])


def optimal_srl_torques(J_H: np.ndarray, J_R: np.ndarray, F_ext: np.ndarray, tau_max: np.ndarray):
    """SRL torques minimising ||tau_H||^2 = ||J_H^T (F_ext - J_R^-T tau_R)||^2 with |tau_R| <= tau_max
    (Parietti eqs. 12-14), by bounded linear least squares (at least as good as the Lagrange cases of
    App. D). Returns (tau_R, tau_H). Unconstrained optimum: tau_R = J_R^T F_ext (App. B)."""
    from scipy.optimize import lsq_linear

    A = J_H.T @ np.linalg.inv(J_R.T)
    b = J_H.T @ F_ext
    free = J_R.T @ F_ext
    if np.all(np.abs(free) <= tau_max + 1e-12):
        tau_r = free
    else:
        tau_r = lsq_linear(A, b, bounds=(-tau_max, tau_max), method="bvls", tol=1e-12).x
    return tau_r, b - A @ tau_r


def srl_ik_to_point(lengths, base: np.ndarray, target: np.ndarray) -> list[tuple[float, float]]:
    """Both (a1, a2) of a planar 2-link chain with its base at ``base`` reaching ``target`` ([] if out of reach)."""
    l1, l2 = lengths
    d = np.asarray(target, float) - np.asarray(base, float)
    r2 = float(d @ d)
    c2 = (r2 - l1**2 - l2**2) / (2 * l1 * l2)
    if abs(c2) > 1.0:
        return []
    out = []
    for sgn in (1.0, -1.0):
        a2 = sgn * np.arccos(c2)
        a1 = np.arctan2(d[1], d[0]) - np.arctan2(l2 * np.sin(a2), l1 + l2 * np.cos(a2))
        out.append((float(a1), float(a2)))
    return out


@dataclass(frozen=True)
class ParietiModel:
    """The bracing model of Parietti & Asada (2014) (``configs/robots/srl_parietti2014.yaml``)."""

    srl_links: tuple[float, float]
    srl_tau_max: tuple[float, float, float]
    human_links: tuple[float, float]
    d_w: float
    mass_total: float
    mass_human: float
    posture_deg: dict
    g: float = G

    @classmethod
    def load(cls, name: str = "srl_parietti2014") -> ParietiModel:
        from srl_gym.config import load_yaml, resolve_config_path

        d = load_yaml(resolve_config_path(name, "robots"))
        return cls(tuple(d["srl_links"]), tuple(d["srl_tau_max"]), tuple(d["human_links"]), float(d["d_w"]),
                   float(d["mass_total"]), float(d["mass_human"]), dict(d["posture_deg"]), float(d.get("g", G)))

    def posture(self, alpha_1H=None, alpha_2H=None, beta_torso=None) -> tuple[float, float, float]:
        p = self.posture_deg
        return (np.deg2rad(p["alpha_1H"] if alpha_1H is None else alpha_1H),
                np.deg2rad(p["alpha_2H"] if alpha_2H is None else alpha_2H),
                np.deg2rad(p["beta_torso"] if beta_torso is None else beta_torso))

    def hip(self, posture) -> np.ndarray:
        a1, a2, _ = posture
        return planar_end(self.human_links, a1, a2)

    def J_H(self, posture) -> np.ndarray:
        a1, a2, _ = posture
        return planar_jacobian(self.human_links, a1, a2)

    def human_only(self, posture) -> np.ndarray:
        """tau_H = J_H^T F_ext for the human's own weight (Table I, first column)."""
        return self.J_H(posture).T @ external_load(self.mass_human, self.d_w, posture[2], self.g)

    def exoskeleton(self, posture) -> tuple[np.ndarray, np.ndarray]:
        """An exoskeleton on the leg (J_E = J_H) with the SRL's weight and torque limits (ankle 30, knee 40,
        hip 70 N m): it takes over as much of each joint torque as its limit allows. Returns (tau_H, tau_E)."""
        total = self.J_H(posture).T @ external_load(self.mass_total, self.d_w, posture[2], self.g)
        tau_e = np.clip(total, -np.asarray(self.srl_tau_max), np.asarray(self.srl_tau_max))
        return total - tau_e, tau_e

    def brace_at(self, posture, contact: np.ndarray) -> list[dict]:
        """Optimal bracing at one contact point, for each IK branch of the SRL (grounded at the contact,
        its shoulder at the hip): tau_R, tau_H, ||tau_H||^2, ||tau_R||^2, eta."""
        hip = self.hip(posture)
        F = external_load(self.mass_total, self.d_w, posture[2], self.g)
        J_H = self.J_H(posture)
        out = []
        for a1, a2 in srl_ik_to_point(self.srl_links, contact, hip):
            J_R = planar_jacobian(self.srl_links, a1, a2)
            if abs(np.linalg.det(J_R)) < 1e-9:
                continue
            tau_r, tau_h = optimal_srl_torques(J_H, J_R, F, np.asarray(self.srl_tau_max))
            out.append({"contact": np.asarray(contact, float), "angles": (a1, a2), "tau_r": tau_r, "tau_h": tau_h,
                        "tau_h_sq": float(tau_h @ tau_h), "tau_r_sq": float(tau_r @ tau_r),
                        "eta": load_bearing_efficiency(J_R, J_H)})
        return out

    def best_contact(self, posture, candidates: np.ndarray) -> dict | None:
        """Parietti §IV-C: the reachable contact minimising ||tau_H||^2; ties -> least ||tau_R||^2."""
        best = None
        for p in np.atleast_2d(candidates):
            for sol in self.brace_at(posture, p):
                key = (round(sol["tau_h_sq"], 6), sol["tau_r_sq"])
                if best is None or key < (round(best["tau_h_sq"], 6), best["tau_r_sq"]):
                    best = sol
        return best


def floor_contacts(model: ParietiModel, posture, n: int = 401, x_range=(-1.5, 1.5)) -> np.ndarray:
    """Candidate contacts on the floor (y = 0) within the SRL's reach of the hip."""
    xs = np.linspace(*x_range, n)
    pts = np.stack([xs, np.zeros(n)], axis=1)
    reach = sum(model.srl_links)
    return pts[np.linalg.norm(pts - model.hip(posture), axis=1) <= reach]


def parietti_table1(model: ParietiModel | None = None) -> dict:
    """Table I of Parietti & Asada (2014) recomputed: human only, with an exoskeleton, with the SRL braced
    on the best floor contact."""
    from srl_gym.config import load_yaml, resolve_config_path

    m = model or ParietiModel.load()
    paper = load_yaml(resolve_config_path("srl_parietti2014", "robots"))["paper_table1"]
    post = m.posture()
    h = m.human_only(post)
    e, tau_e = m.exoskeleton(post)
    best = m.best_contact(post, floor_contacts(m, post))

    def entry(tau, key, **extra):
        return {"tau_h": [float(v) for v in tau], "tau_h_sq_norm": float(tau @ tau),
                "paper_tau_h": paper[key]["tau_h"], "paper_tau_h_sq_norm": paper[key]["tau_h_sq_norm"], **extra}

    return {
        "human_only": entry(h, "human_only"),
        "exoskeleton": entry(e, "exoskeleton", tau_e=[float(v) for v in tau_e]),
        "srl": entry(best["tau_h"], "srl", contact=[float(v) for v in best["contact"]],
                     tau_r=[float(v) for v in best["tau_r"]],
                     srl_angles_deg=[float(np.rad2deg(a)) for a in best["angles"]], eta=best["eta"]),
        "hip": [float(v) for v in m.hip(post)],
    }


def main(argv: list[str] | None = None) -> int:
    """``python -m srl_gym.statics parietti2014 [--json]``."""
    import argparse
    import json

    ap = argparse.ArgumentParser(prog="python -m srl_gym.statics", description="static force analyses")
    ap.add_argument("analysis", choices=["parietti2014"], help="parietti2014: Table I of Parietti & Asada")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    t = parietti_table1()
    if args.json:
        print(json.dumps(t))
        return 0
    cols = ("human_only", "exoskeleton", "srl")
    print("Parietti & Asada (2014) Table I, recomputed (paper in brackets)")
    print(f"{'joint torque':16s}{'only human':>22s}{'human + exoskeleton':>26s}{'human + SRL':>22s}")
    for i, name in enumerate(("tau_1H [Nm]", "tau_2H [Nm]", "tau_3H [Nm]")):
        cells = [f"{t[k]['tau_h'][i]:8.1f} [{t[k]['paper_tau_h'][i]:5.0f}]" for k in cols]
        print(f"{name:16s}{cells[0]:>22s}{cells[1]:>26s}{cells[2]:>22s}")
    cells = [f"{t[k]['tau_h_sq_norm']:8.0f} [{t[k]['paper_tau_h_sq_norm']:5.0f}]" for k in cols]
    print(f"{'||tau_H||^2':16s}{cells[0]:>22s}{cells[1]:>26s}{cells[2]:>22s}")
    s = t["srl"]
    print(f"SRL braced on the floor at x = {s['contact'][0]:.3f} m (hip at x = {t['hip'][0]:.3f}, "
          f"y = {t['hip'][1]:.3f}); tau_R = {np.round(s['tau_r'], 1).tolist()} N m; eta_min = {s['eta']:.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
