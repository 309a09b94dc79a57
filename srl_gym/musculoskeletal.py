"""Musculoskeletal EMG proxy: static optimisation over MyoSuite's MyoLeg (Rajagopal et al. 2016) and MyoArm
(Holzbaur et al. 2005 / Saul et al. 2015) muscle geometry, from the ``myo-sim`` package.

For the srl_gym human's joint torques ``tau`` at joint angles ``q`` (and, optionally, velocities ``qd``) of one
limb, :meth:`MusculoskeletalEMG.activations` returns named muscle-group activations (0..1) and the reserve torque
per joint. Per call:

1. the srl_gym joint angles are mapped onto the MyoSuite coordinates (``configs/human/myo_muscles.yaml``; the
   shoulder's three hinges become the MyoArm Y-X-Y humerus orientation), clamped to the model's ranges; the
   coordinates driven by equality polynomials (knee translations and patella, shoulder girdle) are set from them;
2. MuJoCo gives every muscle's length and tendon Jacobian; the moment arm about an srl_gym joint is
   r = -dL/dq along the coupled motion (chain rule through the polynomials, and through the humerus angular
   velocity for the shoulder);
3. each muscle's maximal active force at its current fibre length is F0 FL(l) FV(v) (MuJoCo's muscle curves with
   the model's own parameters; FV = 1 without ``qd``) and its passive force F0 FP(l);
4. static optimisation, min sum_i a_i^2 subject to R^T (F_max a + F_passive) + reserve = tau, 0 <= a <= 1, with
   the reserve the smallest (in MVC-normalised Euclidean norm) that makes the torque producible: zero when the
   muscles can produce tau, exactly tau minus the nearest producible torque otherwise.

The QP is solved on its dual (a = clip(M^T lam, 0, 1)) by a semismooth Newton iteration with a tiny ridge (which
is the reserve penalty) and an exact line search (the dual is piecewise quadratic), warm-started from the previous
call for a single sample; the active set it finds is then solved exactly (the free muscles' normal equations, the
part of the torque they cannot span being the reserve). No generic solver runs per call. Scaling: moment arms scale
with the limb length (human / model), forces with body mass (and the sex ratio and the side's strength factor of
the human's MVC table). Assumptions, values and sources: ``docs/paper_mapping.md``, section "Musculoskeletal EMG
proxy".
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal, NamedTuple

import mujoco
import numpy as np

from srl_gym.box_qp import (
    length_gradient,
    muscle_force_multiples,
    rotate_shoulder_block,
    set_myo_posture,
    shoulder_coordinates,
    solve_static_optimisation,
)
from srl_gym.config import from_mapping, load_yaml, resolve_config_path
from srl_gym.errors import ConfigError
from srl_gym.human import SIDE_SUFFIX, Human, JointTable
from srl_gym.models.myo import load_myo_model

Limb = Literal["legs", "right_leg", "left_leg", "right_arm", "left_arm"]
LIMBS: tuple[str, ...] = ("legs", "right_leg", "left_leg", "right_arm", "left_arm")
_MYO_SIDE = {"right": "_r", "left": "_l"}
ELEVATION_FLOOR = 1e-3  # rad: humerus elevations below this are lifted to it (Y-X-Y gimbal lock at the hanging arm)


# ------------------------------------------------------------------------------------------ config
@dataclass(frozen=True)
class MyoLimbTable:
    model: str
    sides: tuple[str, ...]
    coordinates: MappingProxyType[str, tuple[str, float]]
    locked_deg: MappingProxyType[str, float]
    length_segments: tuple[str, ...]
    model_segments: tuple[tuple[str, str], ...]
    groups: MappingProxyType[str, tuple[str, ...]]
    shoulder: tuple[str, str, str] | None = None

    def __post_init__(self) -> None:
        for base, (_, sign) in self.coordinates.items():
            if sign not in (-1.0, 1.0):
                raise ConfigError(f"coordinate {base}: sign must be +1 or -1, got {sign!r}")
        for s in self.sides:
            if s not in _MYO_SIDE:
                raise ConfigError(f"sides: {s!r} is not 'right' or 'left'")
        if len(self.length_segments) != len(self.model_segments):
            raise ConfigError("length_segments and model_segments must have the same length")


@dataclass(frozen=True)
class MyoTable:
    reference_mass: float
    legs: MyoLimbTable
    arm: MyoLimbTable

    def __post_init__(self) -> None:
        if not 20.0 <= self.reference_mass <= 200.0:
            raise ConfigError(f"reference_mass = {self.reference_mass} kg is outside [20, 200] kg")


def load_myo_table(name: str | os.PathLike = "myo_muscles") -> MyoTable:
    path = resolve_config_path(name, "human")
    return from_mapping(MyoTable, load_yaml(path), where=str(path))


class MuscleGeometry(NamedTuple):
    """Per-sample muscle geometry, scaled to the human: arrays (..., n_muscles[, n_joints])."""

    moment_arms: np.ndarray  # (..., n_muscles, n_joints) [m]: torque about joint j per newton of tension
    max_force: np.ndarray  # (..., n_muscles) [N]: maximal active force at the current length (and velocity)
    passive_force: np.ndarray  # (..., n_muscles) [N]: passive fibre force at the current length
    fibre_length: np.ndarray  # (..., n_muscles): normalised fibre length l / l_opt


class MuscleSolution(NamedTuple):
    muscles: np.ndarray  # (..., n_muscles) activations of the MyoSuite muscles (``myo_muscles``)
    groups: np.ndarray  # (..., n_groups) activations of the named groups (``muscle_names``)
    reserve: np.ndarray  # (..., n_joints) [N m] reserve torque (0 where the muscles produce tau)
    passive_torque: np.ndarray  # (..., n_joints) [N m] torque of the passive fibre forces


# ------------------------------------------------------------------------------------------ helpers
# ------------------------------------------------------------------------------------------ model
class MusculoskeletalEMG:
    """Muscle activations of one limb of a :class:`Human` by static optimisation over MyoSuite geometry.

    ``limb``: ``"legs"`` (both legs, one model), ``"right_leg"``, ``"left_leg"``, ``"right_arm"``, ``"left_arm"``.
    ``joint_names``: the srl_gym joints covered (torques and angles are passed in this order);
    ``muscle_names``: the named groups returned by :meth:`activations` (``configs/human/myo_muscles.yaml``);
    ``myo_muscles``: the MyoSuite muscles of the optimisation. ``passive=False`` leaves out the passive fibre
    forces (then R^T F_max a + reserve = tau).
    """

    def __init__(self, human: Human, limb: Limb = "legs", *, passive: bool = True,
                 table: str | os.PathLike = "myo_muscles"):
        if limb not in LIMBS:
            raise ValueError(f"limb = {limb!r}; allowed: {', '.join(LIMBS)}")
        self.human = human
        self.limb = limb
        self.passive = bool(passive)
        tab = load_myo_table(table)
        spec = tab.arm if limb.endswith("arm") else tab.legs
        self._spec = spec
        srl_sides = ("right", "left") if limb == "legs" else (limb.split("_")[0],)
        is_arm = spec.shoulder is not None
        # (srl_gym side, MyoSuite coordinate suffix, MyoSuite muscle suffix)
        if is_arm:  # the right-arm model (coordinates *_r, muscles unsuffixed) serves either arm
            myo_sides = [(s, "_r", "") for s in srl_sides]
        else:
            myo_sides = [(s, _MYO_SIDE[s], _MYO_SIDE[s]) for s in srl_sides]

        # ---- independent MyoSuite coordinates and the srl_gym joints they stand for
        ind, joints, signs = [], [], []
        for side, ms, _ in myo_sides:
            ss = SIDE_SUFFIX[side]
            if is_arm:
                ind += [c + ms for c in spec.shoulder]
                joints += ["shoulder_flex" + ss, "shoulder_abd" + ss, "shoulder_rot" + ss]
                signs += [np.nan] * 3
            for base, (myo, sign) in spec.coordinates.items():
                ind.append(myo + ms)
                joints.append(base + ss)
                signs.append(sign)
        for jn in joints:
            if jn not in human.joints:
                raise ConfigError(f"{table}: srl_gym human has no joint {jn!r}")
        self.joint_names = tuple(joints)
        self._signs_filled = np.where(np.isnan(signs), 1.0, signs)  # the shoulder block is mapped separately
        model = load_myo_model(spec.model, tuple(ind))
        self.model, self.data = model, mujoco.MjData(model)
        m = model

        def jid(name: str) -> int:
            j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            if j < 0:
                raise ConfigError(f"{table}: myo-sim model {spec.model!r} has no joint {name!r}")
            return j

        ind_j = np.array([jid(c) for c in ind])
        self._ind_qadr = m.jnt_qposadr[ind_j].astype(np.int64)
        self._ind_range = m.jnt_range[ind_j].copy()
        self._ind_lo, self._ind_hi = self._ind_range[:, 0].copy(), self._ind_range[:, 1].copy()
        ind_dof = m.jnt_dofadr[ind_j]

        # ---- locked coordinates and the reference posture
        base_q = m.qpos0.copy()
        for _side, ms, _ in myo_sides:
            for name, deg in spec.locked_deg.items():
                base_q[m.jnt_qposadr[jid(name + ms)]] = np.deg2rad(deg)
        self._qpos = base_q

        # ---- equality-coupled coordinates: q_dep = q_dep0 + poly(q_ind - q_ind0)
        pos = {int(j): k for k, j in enumerate(ind_j)}
        dep_j, dep_k, coef = [], [], []
        for e in range(m.neq):
            if m.eq_type[e] != mujoco.mjtEq.mjEQ_JOINT or not m.eq_active0[e]:
                continue
            j1, j2 = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
            if j2 not in pos:
                if j2 >= 0 and (m.jnt_dofadr[j1] in ind_dof or base_q[m.jnt_qposadr[j2]] != m.qpos0[m.jnt_qposadr[j2]]):
                    raise ConfigError(f"{table}: equality {e} of {spec.model!r} couples a mapped or locked coordinate "
                                      "to one the mapping does not drive")
                continue
            dep_j.append(j1)
            dep_k.append(pos[j2])
            coef.append(m.eq_data[e, :5].copy())
        dep_j = np.array(dep_j, dtype=int)
        self._dep_qadr = (m.jnt_qposadr[dep_j] if len(dep_j) else np.zeros(0)).astype(np.int64)
        self._dep_k = np.array(dep_k, dtype=int)
        self._dep_coef = np.array(coef).reshape(-1, 5)
        self._dep_q0 = m.qpos0[self._dep_qadr]
        self._ind_q0 = m.qpos0[self._ind_qadr]
        # the geometry's hot path: the polynomial's columns, q_dep0 + c0, and 2 c2, 3 c3 of its derivative
        cf = self._dep_coef
        self._dep_x0 = self._ind_q0[self._dep_k]
        self._dep_base = self._dep_q0 + cf[:, 0]
        self._dep_c = tuple(cf[:, i].copy() for i in range(1, 5))
        self._dep_2c2, self._dep_3c3 = 2 * cf[:, 2], 3 * cf[:, 3]
        dep_dof = m.jnt_dofadr[dep_j] if len(dep_j) else np.zeros(0, int)
        used = np.concatenate([ind_dof, dep_dof])
        col = {int(d): i for i, d in enumerate(used)}
        self._C = np.zeros((len(used), len(ind)))
        self._C[np.arange(len(ind)), np.arange(len(ind))] = 1.0
        self._ccol = np.concatenate([np.arange(len(ind)), self._dep_k]).astype(np.int64)  # C's nonzero per row
        self._dep_rows = len(ind) + np.arange(len(dep_dof))
        self._dep_flat = self._dep_rows * len(ind) + self._dep_k  # flat positions of dq_dep/dq_ind in C

        # ---- muscles: tendon rows of the sparse tendon Jacobian that touch the used dofs
        if not np.all(m.actuator_trntype == mujoco.mjtTrn.mjTRN_TENDON):
            raise ConfigError(f"myo-sim model {spec.model!r}: every actuator must be a tendon muscle")
        self.myo_muscles = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, u) for u in range(m.nu))
        self._tendon = m.actuator_trnid[:, 0].astype(np.int64)
        if not np.all(m.actuator_gear[:, 0] == 1.0):
            raise ConfigError(f"myo-sim model {spec.model!r}: muscle gears other than 1 are not supported")
        if np.any(m.actuator_actearly) or np.any(m.actuator_forcelimited):
            raise ConfigError(f"myo-sim model {spec.model!r}: force-limited or act-early muscles are not supported")
        if not (np.all(m.actuator_gaintype == mujoco.mjtGain.mjGAIN_MUSCLE)
                and np.all(m.actuator_biastype == mujoco.mjtBias.mjBIAS_MUSCLE)
                and np.all(m.actuator_biasprm[:, 2] > 0)):
            raise ConfigError(f"myo-sim model {spec.model!r}: every actuator must be a MuJoCo muscle (muscle gain "
                              "and bias, explicit forces)")
        t2u = {int(t): u for u, t in enumerate(self._tendon)}
        rows = np.repeat(np.arange(m.ntendon), m.ten_J_rownnz)
        sel = [k for k in range(m.nJten) if int(m.ten_J_colind[k]) in col and int(rows[k]) in t2u]
        self._jsel = np.array(sel, dtype=int)
        self._jrow = np.array([t2u[int(rows[k])] for k in sel], dtype=int)
        self._jcol = np.array([col[int(m.ten_J_colind[k])] for k in sel], dtype=int)
        prm = m.actuator_gainprm[:, :9].copy()
        if np.any(prm[:, 2] <= 0):
            raise ConfigError(f"myo-sim model {spec.model!r}: every muscle needs an explicit force (gainprm[2] > 0)")
        self._prm = prm
        lr = m.actuator_lengthrange
        self._L0 = (lr[:, 1] - lr[:, 0]) / np.maximum(prm[:, 1] - prm[:, 0], 1e-15)  # optimal fibre length
        self._lr0 = lr[:, 0].copy()
        self._bprm = m.actuator_biasprm[:, :9].copy()  # the passive curve's parameters (MuJoCo's muscle bias)
        self._L0b = (lr[:, 1] - lr[:, 0]) / np.maximum(self._bprm[:, 1] - self._bprm[:, 0], 1e-15)
        self.f0 = prm[:, 2].copy()  # [N] the model's maximal isometric forces
        self._zero_qd = np.zeros(len(ind))

        # ---- scaling to the human
        d = self.data
        d.qpos[:] = self._qpos
        mujoco.mj_kinematics(m, d)
        model_len = sum(float(np.linalg.norm(d.xanchor[jid(a + myo_sides[0][1])] - d.xanchor[jid(b + myo_sides[0][1])]))
                        for a, b in spec.model_segments)
        ss0 = SIDE_SUFFIX[srl_sides[0]]
        human_len = sum(human.segments[s + ss0].length for s in spec.length_segments)
        self.length_scale = human_len / model_len
        jtab = from_mapping(JointTable, load_yaml(resolve_config_path(human.config.joints, "human")),
                            where=human.config.joints)
        sex = 1.0 if human.config.sex == "male" else jtab.female_strength_ratio
        self.force_scale = human.mass / tab.reference_mass * sex  # before the side's strength factor
        strength = np.empty(m.nu)
        for u, name in enumerate(self.myo_muscles):
            if is_arm:
                strength[u] = human.config.strength(srl_sides[0])
            else:
                strength[u] = human.config.strength("right" if name.endswith("_r") else "left")
        self._f_active = self.f0 * self.force_scale * strength  # [N] F0 of the human, with its strength
        self._f_passive = self.f0 * self.force_scale  # [N] passive tissue keeps its stiffness

        # ---- named groups: F0-weighted means of their muscles
        names, W = [], []
        mi = {n: i for i, n in enumerate(self.myo_muscles)}
        for side, _, ms in myo_sides:
            for g, members in spec.groups.items():
                w = np.zeros(m.nu)
                for mu in members:
                    if mu + ms not in mi:
                        raise ConfigError(f"{table}: group {g}: myo-sim model {spec.model!r} has no muscle "
                                          f"{mu + ms!r} crossing the mapped joints")
                    w[mi[mu + ms]] = self.f0[mi[mu + ms]]
                names.append(g + SIDE_SUFFIX[side])
                W.append(w / w.sum())
        self.muscle_names = tuple(names)
        self.group_matrix = np.array(W)  # (n_groups, n_muscles)

        # ---- shoulder: srl_gym hinge axes and the map into the MyoArm thorax
        self._arm = is_arm
        if is_arm:
            self._sh_cols = np.arange(3)
            cs = myo_sides[0][1]
            self._humerus = int(m.jnt_bodyid[jid(spec.shoulder[2] + cs)])
            self._sh_axes = np.array([human.joints[n + "_r"].axis  # the right side's hinge axes serve either arm
                                      for n in ("shoulder_flex", "shoulder_abd", "shoulder_rot")], dtype=float)
            u1 = d.xaxis[jid(spec.shoulder[0] + cs)].copy()  # plane-of-elevation axis = thorax vertical
            u2 = d.xaxis[jid(spec.shoulder[1] + cs)].copy()  # elevation axis at plane 0 (points backwards)
            u1 /= np.linalg.norm(u1)
            u2 = u2 - (u2 @ u1) * u1
            u2 /= np.linalg.norm(u2)
            self._B = np.column_stack([u2, u1, np.cross(u2, u1)])  # Y-X-Y basis of the MyoArm shoulder
            P = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])  # srl (fwd, left, up) -> basis
            self._perm = np.array([int(np.flatnonzero(row)[0]) for row in P], dtype=np.int64)
            self._perm_sign = np.array([float(row[k]) for row, k in zip(P, self._perm)])
            self._Q = self._B @ P  # srl torso frame -> MuJoCo world of the MyoArm model
            self._jacr = np.zeros((3, m.nv))
            self._jac_used = np.asarray(used, dtype=np.int64)
            self._plane0 = 0.0
            self._plane0 = float(self._shoulder(np.array([0.5, 0.0, 0.0]))[0][0])  # plane of pure flexion

        self._sigma = np.array([float(max(human.joints[j].mvc)) for j in self.joint_names])
        self._inv_sigma = 1.0 / self._sigma
        self._ka = self._f_active * self.length_scale  # [N m / m]: moment arm (unscaled) -> torque per activation
        self._kp = self._f_passive * self.length_scale
        self._lam = np.zeros(len(self.joint_names))
        self._cache: dict = {}  # last posture's geometry, shared with twins (same q, qd -> same matrices)

    def twin(self) -> MusculoskeletalEMG:
        """A proxy of the same limb and human with its own warm start that shares this one's model, MjData and
        geometry cache: the assisted and the unassisted torques of one env step are at the same posture, so the
        second solve reuses the first one's muscle geometry."""
        other = copy.copy(self)
        other._lam = np.zeros_like(self._lam)
        return other

    # ------------------------------------------------------------------------------ geometry
    def _shoulder(self, qs: np.ndarray, k: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """srl_gym (flex, abd, rot) -> MyoArm (plane of elevation, elevation, axial rotation) by the Y-X-Y
        decomposition of the humerus orientation (the axial rotation moved by 2 pi into coordinate k + 2's range),
        and the hinges' current axes in the MyoArm world (columns); `srl_gym.box_qp.shoulder_coordinates`."""
        lo, hi = self._ind_range[k + 2]
        return shoulder_coordinates(qs, self._sh_axes, self._perm, self._perm_sign, self._plane0, ELEVATION_FLOOR,
                                    self._Q, lo, hi)

    def _myo_coordinates(self, q: np.ndarray) -> tuple[np.ndarray, list]:
        """The MyoSuite independent coordinates of srl_gym angles q (before clamping to their ranges) and, per arm,
        (column, hinge axes) of the shoulder block."""
        qi = self._signs_filled * q
        blocks = []
        if self._arm:
            for k in range(0, len(q), 5):
                qi[k : k + 3], E = self._shoulder(q[k : k + 3], k)
                blocks.append((k, E))
        return qi, blocks  # clamped to the ranges by `set_myo_posture`

    def _geometry_one(self, q: np.ndarray, qd: np.ndarray | None):
        """Unscaled moment arms (n_muscles, n_joints) [m] and FL*FV, FP (multiples of F0) of one posture; leaves
        the posture's muscle lengths in ``self.data``."""
        m, d = self.model, self.data
        qi, blocks = self._myo_coordinates(q)
        C = self._C
        # qpos of the posture (q_dep = q_dep0 + poly(x), its derivative into C; `srl_gym.box_qp`, compiled)
        set_myo_posture(qi, self._ind_lo, self._ind_hi, self._qpos, self._ind_qadr, self._dep_qadr, self._dep_k,
                        self._dep_x0, self._dep_base, *self._dep_c, self._dep_2c2, self._dep_3c3, self._dep_flat,
                        d.qpos, C)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_tendon(m, d)
        # dL/dq_srl for the one-to-one coordinates (the sparse tendon Jacobian through the chain rule C)
        G = length_gradient(d.ten_J, self._jsel, self._jrow, self._jcol, C, self._ccol, self._signs_filled, m.nu)
        if blocks:  # the shoulder's columns: MyoArm's coordinates -> srl_gym's hinges (humerus angular velocity)
            mujoco.mj_jacBody(m, d, None, self._jacr, self._humerus)
            for k, E in blocks:
                if not rotate_shoulder_block(G, self._jacr, self._jac_used, C, E, k):
                    raise np.linalg.LinAlgError(f"{self.limb}: singular humerus Jacobian at q = {q.tolist()}")
        # MuJoCo's muscle curves at these lengths and velocities (`srl_gym.box_qp.muscle_force_multiples`)
        f = muscle_force_multiples(G, self._zero_qd if qd is None else qd, d.ten_length, self._tendon, self._prm,
                                   self._bprm, self._lr0, self._L0, self._L0b)
        return -G, f[0], f[1]

    def _fibre_length(self) -> np.ndarray:
        """Normalised fibre lengths l / l_opt of the posture last set by :meth:`_geometry_one` (rigid tendon)."""
        return self._prm[:, 0] + (self.data.ten_length[self._tendon] - self._lr0) / self._L0

    def _check(self, name: str, x, shape=None) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        J = len(self.joint_names)
        if x.ndim == 0 or x.shape[-1] != J:
            raise ValueError(f"{name} must have shape (..., {J}) for the joints {', '.join(self.joint_names)}; "
                             f"got shape {x.shape}")
        if shape is not None and x.shape != shape:
            raise ValueError(f"{name} must have the shape of tau {shape}, got {x.shape}")
        if not math.isfinite(x.sum()) and not np.isfinite(x).all():  # the sum is the cheap test (NaN/inf carry)
            bad = np.argwhere(~np.isfinite(x.reshape(-1, J)))[0]
            raise ValueError(f"{name} contains NaN or inf (joint {self.joint_names[bad[1]]}, sample {bad[0]}); "
                             "allowed: finite values")
        return x

    def geometry(self, q, qd=None) -> MuscleGeometry:
        """Moment arms [m], maximal active and passive forces [N] and normalised fibre lengths at angles q
        (..., n_joints) [rad] (and velocities qd [rad/s]), scaled to the human."""
        q = self._check("q", q)
        qd = None if qd is None else self._check("qd", qd, q.shape)
        Q = q.reshape(-1, q.shape[-1])
        Qd = None if qd is None else qd.reshape(Q.shape)
        n, N, J = len(Q), len(self.myo_muscles), Q.shape[1]
        R, F, P, L = np.empty((n, N, J)), np.empty((n, N)), np.empty((n, N)), np.empty((n, N))
        for i in range(n):
            r, flv, fp = self._geometry_one(Q[i], None if Qd is None else Qd[i])
            R[i], F[i], P[i], L[i] = r * self.length_scale, flv * self._f_active, fp * self._f_passive, \
                self._fibre_length()
        lead = q.shape[:-1]
        return MuscleGeometry(R.reshape(lead + (N, J)), F.reshape(lead + (N,)), P.reshape(lead + (N,)),
                              L.reshape(lead + (N,)))

    def moment_arms(self, q) -> np.ndarray:
        """(..., n_muscles, n_joints) moment arms [m] at angles q, scaled to the human."""
        return self.geometry(q).moment_arms

    # ------------------------------------------------------------------------------ solve
    def _solve_one(self, r: np.ndarray, flv: np.ndarray, fp: np.ndarray, tau: np.ndarray, lam: np.ndarray):
        """One sample's static optimisation from the unscaled geometry (`srl_gym.box_qp`, compiled): the normalised
        problem M = R^T diag(F_max) / sigma, b = (tau - tau_passive) / sigma and its box QP from the warm start
        ``lam``. Returns (muscles, groups, reserve [N m], passive torque [N m], next warm start)."""
        return solve_static_optimisation(r, flv, fp, tau, self._sigma, self._inv_sigma, self._ka, self._kp,
                                         self.passive, self.group_matrix, lam)

    def solve(self, tau, q, qd=None) -> MuscleSolution:
        """Static optimisation for torques tau (..., n_joints) [N m] at angles q [rad] (velocities qd [rad/s],
        optional: with them the force-velocity curve applies). One sample warm-starts from the previous call."""
        tau = self._check("tau", tau)
        q = self._check("q", q, tau.shape)
        qd = None if qd is None else self._check("qd", qd, tau.shape)
        J = len(self.joint_names)
        if tau.ndim == 1:
            return MuscleSolution(*self._sample(tau, q, qd))
        T, Q = tau.reshape(-1, J), q.reshape(-1, J)
        Qd = None if qd is None else qd.reshape(-1, J)
        n, N = len(T), len(self.myo_muscles)
        A, S, tps = np.empty((n, N)), np.empty((n, J)), np.empty((n, J))
        Gr = np.empty((n, len(self.muscle_names)))
        lam = np.zeros(J)  # a batch warm-starts along its rows from zero: independent of earlier calls
        for i in range(n):
            r, flv, fp = self._geometry_one(Q[i], None if Qd is None else Qd[i])
            A[i], Gr[i], S[i], tps[i], lam = self._solve_one(r, flv, fp, T[i], lam)
        lead = tau.shape[:-1]
        return MuscleSolution(A.reshape(lead + (N,)), Gr.reshape(lead + (-1,)), S.reshape(lead + (J,)),
                              tps.reshape(lead + (J,)))

    def _sample(self, tau: np.ndarray, q: np.ndarray, qd: np.ndarray | None):
        """One sample, warm-started: (muscles, groups, reserve, passive torque). The posture's geometry is cached
        (shared with twins: the unassisted solve of the same step reuses it)."""
        key = q.tobytes() if qd is None else q.tobytes() + qd.tobytes()
        cache = self._cache
        if cache.get("key") != key:
            cache["key"], cache["geom"] = None, self._geometry_one(q, qd)
            cache["key"] = key
        r, flv, fp = cache["geom"]
        a, groups, reserve, tp, self._lam = self._solve_one(r, flv, fp, tau, self._lam)
        return a, groups, reserve, tp

    def activations(self, tau, q, qd=None) -> tuple[np.ndarray, np.ndarray]:
        """(group activations (..., n_groups) in [0, 1], reserve torques (..., n_joints) [N m])."""
        sol = self.solve(tau, q, qd)
        return sol.groups, sol.reserve

    def step_activations(self, tau: np.ndarray, q: np.ndarray, qd: np.ndarray | None = None):
        """:meth:`activations` of one finite sample of 1-D float arrays (the env step's path: only their lengths and
        finiteness are checked; the compiled kernels read exactly one value per joint)."""
        J = len(self.joint_names)
        if len(tau) != J or len(q) != J or (qd is not None and len(qd) != J):
            raise ValueError(f"{self.limb}: tau, q and qd must have {J} values (the joints "
                             f"{', '.join(self.joint_names)}), got {len(tau)}, {len(q)}, "
                             f"{None if qd is None else len(qd)}")
        if not math.isfinite(float(tau.sum() + q.sum()) + (0.0 if qd is None else float(qd.sum()))):
            raise ValueError(f"{self.limb}: joint torques, angles or velocities contain NaN or inf")
        _, groups, reserve, _ = self._sample(tau, q, qd)
        return groups, reserve

    def reset(self) -> None:
        """Forget the warm start (start of an episode)."""
        self._lam[:] = 0.0

    def index(self, name: str) -> int:
        return self.muscle_names.index(name)

    def as_dict(self, a: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.muscle_names, a)}


class MusculoskeletalProxy:
    """The musculoskeletal EMG model behind the contract of :func:`srl_gym.emg.make_emg_proxy`: one
    :class:`MusculoskeletalEMG` per limb the ``joints`` touch (both legs share one), torques/angles in the caller's
    joint order. Covered joints the caller does not pass are held at 0 rad with zero torque; ``reserve`` is
    returned for the passed joints."""

    model = "musculoskeletal"

    def __init__(self, human: Human, joints: tuple[str, ...] | None = None, *, passive: bool = True,
                 table: str | os.PathLike = "myo_muscles", _parts: dict | None = None):
        self.human = human
        if joints is None:
            joints = tuple(j for j in human.joints if _limb_of(j) is not None)
        limbs = []
        for j in joints:
            lb = _limb_of(j)
            if lb is None:
                raise ValueError(f"joint {j!r} has no counterpart in the musculoskeletal model (MyoLeg / MyoArm "
                                 f"cover hip, knee, ankle, shoulder, elbow, wrist); use model='torque_share' or "
                                 f"leave it out")
            if lb not in limbs:
                limbs.append(lb)
        self.joint_names = tuple(joints)
        self.parts = _parts if _parts is not None else {
            lb: MusculoskeletalEMG(human, lb, passive=passive, table=table) for lb in limbs}
        self._maps = []
        for lb in limbs:
            part = self.parts[lb]
            own = [i for i, j in enumerate(self.joint_names) if j in part.joint_names]
            theirs = np.array([part.joint_names.index(self.joint_names[i]) for i in own])
            n = len(part.joint_names)
            direct = len(own) == n and np.array_equal(theirs, np.arange(n))  # the part's joints, in its order
            self._maps.append((part, np.array(own), theirs, direct))
        # one part whose joints are exactly the caller's, in order: torques, angles and reserves pass through
        self._identity = len(self._maps) == 1 and self._maps[0][3] and len(self.joint_names) == len(
            self._maps[0][0].joint_names)
        self.muscle_names = tuple(n for lb in limbs for n in self.parts[lb].muscle_names)
        # one part covering every caller joint (e.g. both legs' hip, knee and ankle of a sagittal human): a sample
        # is gathered into the part's joint order in two array calls, the part's joints the caller lacks at 0
        self._one_part = None
        if len(self._maps) == 1 and not self._identity:
            part, own, theirs, _ = self._maps[0]
            n = len(part.joint_names)
            src, keep = np.zeros(n, dtype=np.int64), np.zeros(n)
            src[theirs], keep[theirs] = own, 1.0
            self._one_part = (part, src, keep, theirs[np.argsort(own)])

    def activations(self, tau, q=None, qd=None) -> tuple[np.ndarray, np.ndarray]:
        J = len(self.joint_names)
        tau = np.asarray(tau, dtype=float)
        if tau.ndim == 0 or tau.shape[-1] != J:
            raise ValueError(f"tau must have shape (..., {J}) for the joints {', '.join(self.joint_names)}; "
                             f"got shape {tau.shape}")
        if q is None:
            raise ValueError("the musculoskeletal EMG model needs the joint angles q [rad] of the joints "
                             f"{', '.join(self.joint_names)}")
        q = np.asarray(q, dtype=float)
        if q.shape != tau.shape:
            raise ValueError(f"q must have the shape of tau {tau.shape}, got {q.shape}")
        if qd is not None:
            qd = np.asarray(qd, dtype=float)
            if qd.shape != tau.shape:
                raise ValueError(f"qd must have the shape of tau {tau.shape}, got {qd.shape}")
        if self._identity:
            return self._maps[0][0].activations(tau, q, qd)
        if self._one_part is not None and tau.ndim == 1:
            part, src, keep, back = self._one_part
            a, r = part.activations(tau.take(src) * keep, q.take(src) * keep,
                                    None if qd is None else qd.take(src) * keep)
            return a, r.take(back)
        groups, reserve = [], np.zeros(tau.shape)
        lead = tau.shape[:-1]
        for part, own, theirs, direct in self._maps:
            n = len(part.joint_names)
            if direct:
                t, qq, qv = tau[..., own], q[..., own], None if qd is None else qd[..., own]
            else:
                t, qq = np.zeros(lead + (n,)), np.zeros(lead + (n,))
                t[..., theirs], qq[..., theirs] = tau[..., own], q[..., own]
                qv = None
                if qd is not None:
                    qv = np.zeros(lead + (n,))
                    qv[..., theirs] = qd[..., own]
            a, r = part.activations(t, qq, qv)
            groups.append(a)
            reserve[..., own] = r[..., theirs]
        return (groups[0] if len(groups) == 1 else np.concatenate(groups, axis=-1)), reserve

    def step_activations(self, tau: np.ndarray, q: np.ndarray, qd: np.ndarray | None = None):
        """:meth:`activations` of one finite sample of 1-D float arrays in the caller's joint order (the env step's
        path: only lengths and finiteness are checked)."""
        J = len(self.joint_names)
        if len(tau) != J or len(q) != J or (qd is not None and len(qd) != J):
            raise ValueError(f"tau, q and qd must have {J} values (the joints {', '.join(self.joint_names)}), got "
                             f"{len(tau)}, {len(q)}, {None if qd is None else len(qd)}")
        if self._identity:
            return self._maps[0][0].step_activations(tau, q, qd)
        if self._one_part is not None:
            part, src, keep, back = self._one_part
            a, r = part.step_activations(tau.take(src) * keep, q.take(src) * keep,
                                         None if qd is None else qd.take(src) * keep)
            return a, r.take(back)
        return self.activations(tau, q, qd)

    def reset(self) -> None:
        for part in self.parts.values():
            part.reset()

    def twin(self) -> MusculoskeletalProxy:
        """Same limbs, own warm starts, shared models and geometry caches (see :meth:`MusculoskeletalEMG.twin`)."""
        return MusculoskeletalProxy(self.human, self.joint_names,
                                    _parts={lb: p.twin() for lb, p in self.parts.items()})

    def index(self, name: str) -> int:
        return self.muscle_names.index(name)

    def as_dict(self, a: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.muscle_names, a)}


def _limb_of(joint: str) -> str | None:
    base, side = joint[:-2], joint[-2:]
    if base in ("hip_flex", "hip_abd", "knee_flex", "ankle_flex"):
        return "legs"
    if base in ("shoulder_flex", "shoulder_abd", "shoulder_rot", "elbow_flex", "wrist_flex"):
        return {"_r": "right_arm", "_l": "left_arm"}[side]
    return None
