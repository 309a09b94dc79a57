"""Huo's sit-to-stand braced force: the upward support F_H the lower-limb SRL can give the human within its motor
torques (Huo eq. 16, with tau = g(q) + J^T f of Parietti eq. 1 plus the SRL's own gravity torques), for the human as
the triple inverted pendulum of `srl_gym.human_motion` along sit-to-stand (Huo §II-B-2, §IV-C-4 / Fig. 21).

Sagittal plane, world coordinates (x forward, z up), ankle joint above the origin; "the feet" are at x = 0. Segment
angles are measured from the vertical, forward positive. Everything the paper leaves open is a field of
:class:`STSForceModel` (``configs/design/huo2025*.yaml``: ``sts``); docs/paper_mapping.md gives the readings.

The push-direction rule (:func:`support_direction`) is shared with the scripted STS controller
(``agents.scripted.STSSupportAgent``), so the statics and the controller assume the same force.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from srl_gym.design import validate_design_array
from srl_gym.human import Human
from srl_gym.human_motion import G, STSMotion, TriplePendulum
from srl_gym.kinematics import joint_positions, srl_chain, srl_lower_ik
from srl_gym.robot import SRLStructure

PushRule = Literal["vertical", "max_vertical"]
PUSH_RULES: tuple[str, ...] = ("vertical", "max_vertical")


# ------------------------------------------------------------------------------------- the shared rule
def support_direction(J: np.ndarray, limits: np.ndarray, rule: PushRule = "vertical", bias: np.ndarray | None = None,
                      cone_deg: float = 60.0, n_dirs: int = 25) -> tuple[np.ndarray, np.ndarray]:
    """Direction u of the force the SRL foot presses into the floor and the largest force F along it within the
    joint torques: tau = bias + F J^T u, |tau_j| <= limits_j (Parietti eq. 1; ``bias`` = the SRL's own gravity
    torques dV/dq, 0 if None).

    ``J`` (..., 2, n): the foot's (x, z) Jacobian w.r.t. the free joints; ``limits`` (n,) [N m].
    ``rule="vertical"``: u = (0, -1), a purely vertical push. ``"max_vertical"`` (the default reading's): among
    ``n_dirs`` directions within ``cone_deg`` of straight down, the one whose torque-limited force has the largest
    vertical component F |u_z| (the foot is fixed to a base plate, Huo §IV-E, so it can also push horizontally;
    the support counted is the vertical component). Returns u (..., 2) and F (...) >= 0 (0 where even F = 0
    violates a limit).
    """
    U = _push_directions(rule, float(cone_deg), int(n_dirs))
    J = np.asarray(J, float)
    lim = np.asarray(limits, float)
    if J.ndim == 2:  # one posture (the scripted controller's per-step call): the same arithmetic, fewer array ops
        g = np.zeros(J.shape[-1]) if bias is None else np.asarray(bias, float)
        if (np.abs(g) > lim).any():
            return U[0].copy(), 0.0 * U[0, 0]
        a = np.einsum("in,ki->kn", J, U)  # J^T u per direction: (K, n), summed as the batched path does
        absa = np.abs(a)
        room = lim - np.sign(a) * g
        tiny = absa <= 1e-12
        f = np.divide(room, absa, out=np.full(a.shape, np.inf), where=~tiny)  # a zero lever: this joint sets no limit
        F = np.maximum(f.min(axis=-1), 0.0)
        best = int(np.argmax(F * -U[:, 1]))
        return U[best].copy(), F[best]
    g = np.zeros(J.shape[:-2] + (J.shape[-1],)) if bias is None else np.asarray(bias, float)
    a = np.einsum("...in,ki->...kn", J, U)  # J^T u per direction: (..., K, n)
    with np.errstate(divide="ignore", invalid="ignore"):
        room = lim - np.sign(a) * g[..., None, :]  # torque left for the push at each joint
        f = np.where(np.abs(a) > 1e-12, room / np.abs(a), np.where(np.abs(g[..., None, :]) <= lim, np.inf, 0.0))
    F = np.maximum(np.min(f, axis=-1), 0.0)
    F = np.where(np.all(np.abs(g) <= lim, axis=-1)[..., None], F, 0.0)
    best = np.argmax(F * -U[:, 1], axis=-1)
    F_best = np.take_along_axis(F, best[..., None], axis=-1)[..., 0]
    return U[best], F_best


@functools.lru_cache(maxsize=64)
def _push_directions(rule: str, cone_deg: float, n_dirs: int) -> np.ndarray:
    """The candidate push directions u (K, 2) of ``rule`` (read-only; see `support_direction`)."""
    if rule not in PUSH_RULES:
        raise ValueError(f"push rule must be one of {PUSH_RULES}, got {rule!r}")
    if rule == "vertical":
        U = np.array([[0.0, -1.0]])
    else:
        if not 0.0 < cone_deg < 90.0 or n_dirs < 2:
            raise ValueError(f"cone_deg must be in (0, 90) and n_dirs >= 2, got {cone_deg}, {n_dirs}")
        phi = np.deg2rad(np.linspace(-cone_deg, cone_deg, int(n_dirs)))
        U = np.stack([np.sin(phi), -np.cos(phi)], axis=1)
    U.setflags(write=False)
    return U


def most_demanding_phase(pendulum: TriplePendulum, motion: STSMotion, n: int = 101) -> float:
    """Phase s >= seat-off at which the static knee torque is largest (the knee extensors, whose
    vastus lateralis Huo measures, carry STS); before seat-off the chair bears the body."""
    s = np.linspace(motion.seat_off, 1.0, n)
    tq = pendulum.gravity_torques(*motion.angles(s))["knee"]
    return float(s[int(np.argmax(np.abs(tq)))])


def max_vertical_support(
    joint_xz: np.ndarray, contact_xz: np.ndarray, torque_limits: np.ndarray, cap: float = np.inf
) -> np.ndarray:
    """Largest vertical force F_z a grounded planar limb can pass to its base within its joint torques, without
    its own weight: F_z = min_i tau_i / |x_contact - x_i| (tau = J^T F, Parietti eq. 1), at most ``cap``.

    ``joint_xz`` (..., J, 2), ``contact_xz`` (..., 2), ``torque_limits`` (J,). A joint straight above the contact
    needs no torque (the near-singular bracing posture bears any load).
    """
    dx = np.abs(np.asarray(contact_xz)[..., None, 0] - np.asarray(joint_xz)[..., 0])
    with np.errstate(divide="ignore"):
        f = np.where(dx > 0, np.asarray(torque_limits) / dx, np.inf)
    return np.minimum(f.min(axis=-1), cap)


# ------------------------------------------------------------------------------------------ the model
@dataclass(frozen=True)
class STSForceModel:
    """The readings of Huo's F_H (eq. 16, §II-B-2): which postures, which force, which torques, which c. The
    defaults are the default reading's (``configs/design/huo2025.yaml``), which the scripted STS controller uses too.

    - ``postures``: ``"seat_off"`` = the single most demanding posture after seat-off (largest static knee
      torque); ``"motion"`` = ``n_postures`` postures from seat-off to standing, the foot staying where it was
      placed (Huo §IV-D: the end point is fixed to a base plate for the whole STS).
    - ``aggregate`` (``postures="motion"``): ``"profile"`` = the largest peak P of the Fig. 21 support profile
      P w(s) the SRL can give at every posture, w = 1 at seat-off falling linearly with the hip's rise to 0 when
      standing, i.e. F_H = min_s F(s) / w(s); ``"min"`` = min_s F(s); ``"mean"`` = mean_s F(s).
    - ``rule``: push direction (:func:`support_direction`).
    - ``torque``: ``"rated"`` or ``"peak"`` motor torque (Huo Table II).
    - ``own_weight``: the SRL's gravity torques enter the torque budget and F_H is the net upward force on the
      human, the ground force minus the SRL's weight (the human carries the device).
    - ``contact_origin``: what c is measured from: ``"ankle"`` (the sole point under the ankle), ``"toes"``, or
      ``"pivot"`` (the SRL pivot's horizontal position in the seated start).
    - ``cap``: F_H at most this many body weights (a straight, singular leg bears any load).
    """

    postures: Literal["seat_off", "motion"] = "motion"
    n_postures: int = 9
    aggregate: Literal["profile", "min", "mean"] = "profile"
    rule: PushRule = "max_vertical"
    torque: Literal["rated", "peak"] = "peak"
    own_weight: bool = True
    contact_origin: Literal["ankle", "toes", "pivot"] = "ankle"
    cap_bw: float = 1.0
    cone_deg: float = 60.0

    def __post_init__(self) -> None:
        choices = {"postures": ("seat_off", "motion"), "aggregate": ("profile", "min", "mean"), "rule": PUSH_RULES,
                   "torque": ("rated", "peak"), "contact_origin": ("ankle", "toes", "pivot")}
        for k, allowed in choices.items():
            if getattr(self, k) not in allowed:
                raise ValueError(f"sts.{k} = {getattr(self, k)!r} is not one of {list(allowed)}")
        if not 2 <= self.n_postures <= 200:
            raise ValueError(f"sts.n_postures = {self.n_postures} must be in [2, 200]")
        if not self.cap_bw > 0:
            raise ValueError(f"sts.cap_bw = {self.cap_bw} must be > 0")


@dataclass(frozen=True)
class BracedForce:
    """F_H per design and what it was computed from (the binding posture's values)."""

    force: np.ndarray  # (D,) [N]; 0 where the contact cannot be reached (or the SRL cannot hold itself)
    q: np.ndarray  # (D, 2) q2, q3 at the binding posture [rad] (NaN if unreachable)
    joints_xz: np.ndarray  # (D, 3, 2) q2, q3 and contact at the binding posture, world sagittal plane
    phase: float | np.ndarray  # phase(s) evaluated
    hip_xz: np.ndarray
    lean: float | np.ndarray
    per_posture: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (D, P) capacity F(s) [N]
    direction: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (D, 2) push direction at the binding posture


def sts_phases(pend: TriplePendulum, motion: STSMotion, model: STSForceModel) -> tuple[np.ndarray, np.ndarray]:
    """Phases evaluated and the Fig. 21 demand w(s) at each (1 at seat-off, 0 standing, linear in hip height)."""
    if model.postures == "seat_off":
        s = np.array([most_demanding_phase(pend, motion)])
        return s, np.ones(1)
    s = np.linspace(motion.seat_off, 1.0, model.n_postures)
    z = pend.joints(*motion.angles(s))["hip"][:, 1]
    w = 1.0 - (z - z[0]) / (z[-1] - z[0])
    return s, np.clip(w, 0.0, 1.0)


def _lower_masses(structure: SRLStructure, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point masses distal to q2 in lower mode, as (mass (D, K), fraction along the q3->tool segment or the
    q2->q3 link (D, K), segment id (K,): 0 = q2->q3, 1 = q3->tool). Tubes at mid-link, modules on their axes."""
    rho = structure.link_tube.linear_density
    ee = structure.end_effectors[structure.mode("lower").end_effector]
    l2, l3, l4 = X[:, 1], X[:, 2], X[:, 3]
    s = l3 + l4
    m3, m4 = structure.joint_motor(2).mass, structure.joint_motor(3).mass
    D = len(X)
    mass = np.stack([rho * l2, np.full(D, m3), rho * l3, np.full(D, m4), rho * l4, np.full(D, ee.mass)], axis=1)
    frac = np.stack([np.full(D, 0.5), np.zeros(D), 0.5 * l3 / s, l3 / s, (l3 + 0.5 * l4) / s, np.ones(D)], axis=1)
    seg = np.array([0, 1, 1, 1, 1, 1])
    return mass, frac, seg


def sts_braced_force(
    X: np.ndarray,
    structure: SRLStructure,
    human: Human,
    motion: STSMotion,
    phase: float | None = None,
    torque: str | None = None,
    cap: float | None = None,
    model: STSForceModel | None = None,
    lower_ranges: np.ndarray | None = None,
) -> BracedForce:
    """F_H of Huo eq. (16) for designs ``X`` (D, 5) under the readings of ``model`` (default
    :class:`STSForceModel`; ``phase``, ``torque`` and ``cap`` [N] override its fields).

    The lower-limb SRL hangs from the waist pivot, which moves and tilts with the pelvis/HAT (lumped, as in
    Parietti), and its foot is pinned to the floor at the design's c (from ``model.contact_origin``). Only the free
    joints q2, q3 carry torque (q1, q4 are locked); their ranges are the structure's or ``lower_ranges`` (2, 2)
    [rad]. Each inverse-kinematics branch is kept for the whole motion (the knee cannot flip while braced) and the
    better branch is taken. Unreachable contacts give F_H = 0.
    """
    m = model or STSForceModel()
    X = validate_design_array(X)
    D = len(X)
    mount = structure.mount_position(human)
    pend = TriplePendulum.from_human(human, mount[[0, 2]])
    if phase is not None:
        s_all, w_all = np.array([float(phase)]), np.ones(1)
    else:
        s_all, w_all = sts_phases(pend, motion, m)
    use = w_all > 1e-9
    s_use, w_use = s_all[use], w_all[use]
    shank, knee, lean = (np.asarray(a, float) for a in motion.angles(s_use))
    hip = pend.joints(shank, knee, lean)["hip"]  # (P, 2)
    torque = torque or m.torque
    motor = "rated_torque" if torque == "rated" else "peak_torque"
    free = structure.free_joints("lower")
    limits = np.array([getattr(structure.joint_motor(i), motor) for i in free])
    ee = structure.end_effectors[structure.mode("lower").end_effector]
    bw = human.mass * G
    cap_n = m.cap_bw * bw if cap is None else float(cap)
    # contact x: c from the chosen origin
    if m.contact_origin == "ankle":
        x0 = 0.0
    elif m.contact_origin == "toes":
        x0 = float(human.landmarks["toe_" + ("r" if human.config.impaired_side == "right" else "l")][0]
                   - human.landmarks["foot_" + ("r" if human.config.impaired_side == "right" else "l")][0])
    else:
        sh0, kn0, ln0 = (np.asarray(a[0], float) for a in (motion.shank, motion.knee, motion.trunk_lean))
        h0 = pend.joints(sh0, kn0, ln0)["hip"]
        x0 = float(h0[0] + np.cos(ln0) * mount[0] + np.sin(ln0) * mount[2])
    contact = np.stack([X[:, 4] + x0, np.full(D, ee.contact_offset)], axis=-1)  # (D, 2) foot centre
    structure = with_lower_ranges(structure, lower_ranges)
    chain = srl_chain(X, structure, human, "lower")
    mass, frac, seg = _lower_masses(structure, X)
    w_srl = _srl_weight(structure, X) if m.own_weight else np.zeros(D)
    P = len(s_use)
    best_f = np.full(D, -np.inf)
    out_q = np.full((D, 2), np.nan)
    out_j = np.full((D, 3, 2), np.nan)
    out_u = np.full((D, 2), np.nan)
    per_posture = np.zeros((D, P))
    for branch in (-1, 1):
        Fp = np.zeros((D, P))
        qp = np.full((D, P, 2), np.nan)
        jp_all = np.full((D, P, 3, 2), np.nan)
        up = np.full((D, P, 2), np.nan)
        reach = np.ones(D, dtype=bool)
        for k in range(P):
            c_, s_ = np.cos(lean[k]), np.sin(lean[k])
            R = np.array([[c_, s_], [-s_, c_]])  # pelvis (x, z) -> world (x, z): the pelvis leans with the HAT
            target_p = (contact - hip[k]) @ R  # world -> pelvis: R^T (p - hip), row-vector form
            target = np.stack([target_p[:, 0], np.full(D, mount[1]), target_p[:, 1]], axis=-1)
            q = srl_lower_ik(X, structure, human, target, branch=branch)
            ok = np.all(np.isfinite(q), axis=1)
            reach &= ok
            if not ok.any():
                continue
            jp = joint_positions(chain, np.where(ok[:, None], q, 0.0)[:, None, :])[:, 0]  # (D, 3, 3) pelvis
            jw = jp[..., [0, 2]] @ R.T + hip[k]  # world sagittal: q2, q3, tool
            Jf, g = _jacobian_and_gravity(jw, mass, frac, seg, m.own_weight)
            u, F = support_direction(Jf, limits, m.rule, g, m.cone_deg)
            F = F * -u[:, 1] - w_srl  # vertical support on the human
            Fp[:, k] = np.where(ok, np.minimum(F, cap_n), 0.0)
            qp[:, k], jp_all[:, k], up[:, k] = q, jw, u
        if m.postures == "motion" and phase is None:
            if m.aggregate == "profile":
                ratio = Fp / w_use
                kb = np.argmin(ratio, axis=1)
                f = ratio[np.arange(D), kb]
            elif m.aggregate == "min":
                kb = np.argmin(Fp, axis=1)
                f = Fp[np.arange(D), kb]
            else:
                kb = np.argmin(Fp, axis=1)
                f = Fp.mean(axis=1)
        else:
            kb = np.zeros(D, dtype=int)
            f = Fp[:, 0]
        f = np.where(reach, np.minimum(f, cap_n), 0.0)
        better = f > best_f
        best_f = np.where(better, f, best_f)
        rows = np.arange(D)
        out_q[better] = qp[rows, kb][better]
        out_j[better] = jp_all[rows, kb][better]
        out_u[better] = up[rows, kb][better]
        per_posture[better] = Fp[better]
    ph = s_use if len(s_use) > 1 else float(s_use[0])
    ln = lean if len(lean) > 1 else float(lean[0])
    hp = hip if len(hip) > 1 else hip[0]
    return BracedForce(np.maximum(best_f, 0.0), out_q, out_j, ph, hp, ln, per_posture, out_u)


def with_lower_ranges(structure: SRLStructure, ranges: np.ndarray | None) -> SRLStructure:
    """``structure`` with the lower-mode free joints' ranges replaced by ``ranges`` (2, 2) [rad] (None: unchanged)."""
    if ranges is None:
        return structure
    from dataclasses import replace

    r = np.rad2deg(np.asarray(ranges, float))
    free = structure.free_joints("lower")
    if r.shape != (len(free), 2) or np.any(r[:, 0] >= r[:, 1]):
        raise ValueError(f"lower-mode joint ranges must be {len(free)} increasing (lo, hi) pairs, got {r.tolist()} deg")
    joints = list(structure.joints)
    for k, i in enumerate(free):
        joints[i] = replace(joints[i], range_deg=(float(r[k, 0]), float(r[k, 1])))
    return replace(structure, joints=tuple(joints))


def _jacobian_and_gravity(jw: np.ndarray, mass: np.ndarray, frac: np.ndarray, seg: np.ndarray, own_weight: bool):
    """Foot Jacobian (D, 2, 2) of the planar leg (q2, q3 about the sagittal normal) and the gravity torques dV/dq
    (D, 2) of the SRL's distal masses, in one sign convention (rotation about +y: d(x, z)/dq_j = (z - z_j,
    -(x - x_j)))."""
    q2, q3, tool = jw[:, 0], jw[:, 1], jw[:, 2]
    J = np.empty(jw.shape[:1] + (2, 2))
    for j, pj in enumerate((q2, q3)):
        J[:, 0, j] = tool[:, 1] - pj[:, 1]
        J[:, 1, j] = -(tool[:, 0] - pj[:, 0])
    if not own_weight:
        return J, None
    # mass positions: segment 0 from q2 to q3, segment 1 from q3 to the tool
    a = np.where(seg[None, :, None] == 0, q2[:, None], q3[:, None])
    b = np.where(seg[None, :, None] == 0, q3[:, None], tool[:, None])
    pos = a + frac[..., None] * (b - a)  # (D, K, 2)
    g = np.empty((len(jw), 2))
    g[:, 0] = -G * np.sum(mass * (pos[..., 0] - q2[:, None, 0]), axis=1)
    distal = seg == 1
    g[:, 1] = -G * np.sum((mass * (pos[..., 0] - q3[:, None, 0]))[:, distal], axis=1)
    return J, g


def _srl_weight(structure: SRLStructure, X: np.ndarray) -> np.ndarray:
    """Weight [N] of the whole SRL in lower-limb mode (harness, modules, tubes, foot), per design."""
    ee = structure.end_effectors[structure.mode("lower").end_effector]
    modules = sum(structure.joint_motor(i).mass for i in range(4))
    return G * (structure.base.mass + modules + ee.mass + structure.link_tube.linear_density * X[:, :4].sum(axis=1))
