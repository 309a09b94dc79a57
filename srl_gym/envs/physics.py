"""Scene physics with named accessors (dm_control's ``Physics`` role, DESIGN.md decision 10).

A :class:`Physics` owns one compiled model and its data. Envs, `agents/` and `srl_gym.multiagent` read the state
through these accessors (``physics.srl.q``, ``physics.human.torque``, ``physics.end_effector()``,
``physics.unassisted_torque()``, ...), never through private attributes of an env. Each task module subclasses it
for its scene.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np


def contiguous(adr: np.ndarray) -> slice | np.ndarray:
    """``adr`` as a slice if it is a run of consecutive addresses (indexing then reads a view), else ``adr``."""
    if len(adr) and (np.diff(adr) == 1).all():
        return slice(int(adr[0]), int(adr[-1]) + 1)
    return adr


class JointGroup:
    """Named 1-DoF joints of one model and their torque motors: addresses, limits and the current state.

    ``torque_limits`` (n, 2) are the motors' (lower, upper) torques [N m] as built (the ctrl range of the torque
    motors); ``range`` (n, 2) the joint ranges [rad]. Reading ``q``/``qd``/``torque``/``bias`` returns copies.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, joints: Sequence[str],
                 motors: Sequence[str] | None = None):
        self.names = tuple(joints)
        ids = [model.joint(n).id for n in self.names]
        self.qadr = np.array([model.jnt_qposadr[i] for i in ids], dtype=int)
        self.vadr = np.array([model.jnt_dofadr[i] for i in ids], dtype=int)
        motors = [n + "_motor" for n in self.names] if motors is None else list(motors)
        self.act = np.array([model.actuator(n).id for n in motors], dtype=int)
        self.torque_limits = model.actuator_ctrlrange[self.act].copy()
        self.range = model.jnt_range[ids].copy()
        self._data = data
        # the same addresses as slices where they are contiguous (a slice reads a view; the hot paths copy it)
        self.qsl, self.vsl, self.asl = (contiguous(a) for a in (self.qadr, self.vadr, self.act))

    def __len__(self) -> int:
        return len(self.names)

    def first_addresses(self) -> tuple[int, int]:
        """(qpos, qvel) address of the first joint, for compiled code that reads the group as one run of consecutive
        addresses; ValueError where the joints are not consecutive in the model."""
        if not (isinstance(self.qsl, slice) and isinstance(self.vsl, slice)):
            raise ValueError(f"joints {list(self.names)} are not consecutive in the model (qpos {self.qadr.tolist()}, "
                             f"qvel {self.vadr.tolist()}); the compiled step reads them as one run")
        return self.qsl.start, self.vsl.start

    @property
    def q(self) -> np.ndarray:
        """Joint angles [rad]."""
        return self._data.qpos[self.qsl].copy()

    @property
    def qd(self) -> np.ndarray:
        """Joint velocities [rad/s]."""
        return self._data.qvel[self.vsl].copy()

    @property
    def torque(self) -> np.ndarray:
        """Torques the motors produced in the last step [N m] (``actuator_force``)."""
        return self._data.actuator_force[self.asl].copy()

    @property
    def bias(self) -> np.ndarray:
        """MuJoCo's bias forces at these joints (gravity, Coriolis, centrifugal) [N m]."""
        return self._data.qfrc_bias[self.vadr]

    @property
    def peak(self) -> np.ndarray:
        """Largest torque magnitude per joint [N m]."""
        return np.maximum(-self.torque_limits[:, 0], self.torque_limits[:, 1])

    def set_torque(self, tau: np.ndarray) -> None:
        """Command motor torques (clipped to the motors' limits by MuJoCo)."""
        self._data.ctrl[self.act] = tau


class Physics:
    """A compiled scene: ``model``, ``data``, the SRL's and the human's joint groups and the accessors every task
    shares. Subclasses fill ``srl`` (None without a device) and ``human`` and add their scene's queries."""

    srl: JointGroup | None = None
    human: JointGroup

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.data = mujoco.MjData(model)
        #: MuJoCo's warning counters (``data.warning.number``, a live view of ``data``; read once, it is checked after
        #: every step)
        self.warning_counts = self.data.warning.number
        self.gravity = float(np.linalg.norm(model.opt.gravity))
        self.mass = float(model.body_mass.sum())
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def weight(self) -> float:
        """Weight of everything in the model [N] (mass x |g|)."""
        return self.mass * self.gravity

    def com(self) -> np.ndarray:
        """Whole-model centre of mass [m] (world)."""
        return self.data.subtree_com[0].copy()

    def forward(self) -> None:
        mujoco.mj_forward(self.model, self.data)

    def step(self, nstep: int = 1) -> None:
        """``nstep`` physics steps (``mujoco.mj_step``)."""
        mujoco.mj_step(self.model, self.data, nstep=nstep)

    def unassisted_torque(self) -> np.ndarray:
        """The joint torques the same human would need for the same motion without the device (inverse dynamics of
        the human-only model, DESIGN.md decision 12), on the joints of the env's EMG pair [N m]."""
        raise NotImplementedError


def inverse_dynamics(model: mujoco.MjModel, data: mujoco.MjData, qadr: np.ndarray, vadr: np.ndarray,
                     q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Generalised forces (nv,) the model needs for acceleration ``qdd`` at (``q``, ``qd``) of the given joints
    (``mj_inverse``; passive forces subtracted: they are not the muscles')."""
    data.qpos[qadr], data.qvel[vadr], data.qacc[vadr] = q, qd, qdd
    mujoco.mj_inverse(model, data)
    return data.qfrc_inverse - data.qfrc_passive


def adhesion_wrench(model: mujoco.MjModel, data: mujoco.MjData, body: int, force: float,
                    ref: np.ndarray) -> np.ndarray:
    """(torque about ``ref``, force) [N m, N] that an adhesion actuator producing ``force`` [N] applies to its target
    ``body``: MuJoCo spreads it equally over the body's contacts, each along the contact normal toward the other
    body (and the opposite on that body, at the same point)."""
    gb = model.geom_bodyid
    out = np.zeros(6)
    hits = []
    for i in range(data.ncon):
        c = data.contact[i]
        b1, b2 = gb[c.geom1], gb[c.geom2]
        if b1 == body or b2 == body:
            hits.append((c.pos, c.frame[:3] if b1 == body else -c.frame[:3]))
    if not hits:
        return out
    share = force / len(hits)
    for pos, n in hits:
        f = share * n
        out[3:] += f
        out[:3] += np.cross(pos - ref, f)
    return out


class StanceLegs:
    """Leg torques of a human whose pelvis is welded to the world, as if its feet carried the weld's load.

    The standing tasks (GraspReach, Handover) fix the pelvis (the subjects keep the lower body still), so the SRL's
    weight and reactions end in the weld, not in the legs. Here everything the ground holds up - the weld's wrench
    (``cfrc_int`` of the pelvis after ``mj_rnePostConstraint``) plus the floor's contact wrenches on the feet
    (``cfrc_ext``) - is carried by the two stance feet instead: ground wrenches F_r + F_l = W, each leg's torques
    tau_i = tau_hang_i - J_i^T F_i (floating-base inverse dynamics: the pelvis-rooted torques of the free-hanging leg,
    M qdd + bias - passive at its joints, plus the ground reaction through the foot's Jacobian J_i, rotation rows
    then translation rows, at the reference point of ``cfrc_int``). The split minimises the strength-normalised leg
    effort sum_i ||(tau_i / MVC_i)||^2 + eps ||F_i||^2 (eps: 1e-3 of the mean curvature, so the wrench directions a
    leg carries at no torque are shared equally). Quasi-static: the legs' own motion enters through ``tau_hang``
    only (the standing tasks keep the legs still).
    """

    def __init__(self, model: mujoco.MjModel, pelvis: str, legs: Sequence[Sequence[str]], feet: Sequence[str],
                 strength: Sequence[np.ndarray]):
        self.pelvis = model.body(pelvis).id
        self.feet = [model.body(f).id for f in feet]
        self.vadr = [np.array([model.joint(j).dofadr[0] for j in leg]) for leg in legs]
        self.scale = [1.0 / np.asarray(s, float) for s in strength]  # 1 / MVC per joint
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        if len(self.feet) != 2:
            raise ValueError(f"StanceLegs needs two legs, got {len(self.feet)}")
        self._F = np.zeros(6)
        self._diag = (np.arange(6), np.arange(6))
        # both feet's Jacobians in one buffer, rows (rotation, translation) per foot; ``_take`` reads
        # A_i^T = J_i[:, v_i]^T, (2, n, 6), straight out of it
        nv = model.nv
        self._J12 = np.zeros((12, nv))
        rows = np.arange(6)
        self._take = np.stack([(6 * k + rows)[None, :] * nv + self.vadr[k][:, None] for k in range(2)])
        self._scale2 = np.stack(self.scale)[:, :, None]
        # adhesion actuators (body transmission) acting on a body of the human's tree (the SRL's gripper, the hand)
        root = model.body_rootid[self.pelvis]
        self._adhesion = [(i, int(model.actuator_trnid[i, 0])) for i in range(model.nu)
                          if model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_BODY
                          and model.body_rootid[model.actuator_trnid[i, 0]] == root]

    def ground_wrench(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """The wrench (torque, force) the ground must apply to the human's tree: the weld's (``cfrc_int`` of the
        pelvis) plus the floor's contact wrenches on the feet (``cfrc_ext``), less the pull of the tree's adhesion
        actuators on what they hold (MuJoCo applies it in joint space, so ``cfrc_int`` counts only the contact push
        of a held object, not the adhesion that holds it); needs ``mj_rnePostConstraint``; about ``subtree_com`` of
        the pelvis."""
        W = data.cfrc_int[self.pelvis] + data.cfrc_ext[self.feet[0]] + data.cfrc_ext[self.feet[1]]
        for act, body in self._adhesion:
            force = float(data.actuator_force[act])
            if force != 0.0:
                W = W - adhesion_wrench(model, data, body, force, data.subtree_com[self.pelvis])
        return W

    def hanging_torques(self, model: mujoco.MjModel, data: mujoco.MjData, qfrc_hang: np.ndarray) -> list[np.ndarray]:
        """Each leg's entries of the free-hanging generalised forces ``qfrc_hang`` (nv,) (M qdd + bias - passive)."""
        return [qfrc_hang[v] for v in self.vadr]

    def torques(self, model: mujoco.MjModel, data: mujoco.MjData, tau_hang: Sequence[np.ndarray]) -> list[np.ndarray]:
        """Stance torques of both legs given their free-hanging, pelvis-rooted torques ``tau_hang`` (right, left).

        With F_l = W - F_r the split is one 6 x 6 positive definite solve:
        (A_r^T A_r + A_l^T A_l + 2 eps I) F_r = A_r^T b_r - A_l^T (b_l - A_l W) + eps W,
        A_i = S_i J_i^T, b_i = S_i tau_hang_i (S: 1 / MVC)."""
        mujoco.mj_rnePostConstraint(model, data)
        W = self.ground_wrench(model, data)
        ref = data.subtree_com[self.pelvis]
        J12 = self._J12
        for k, foot in enumerate(self.feet):
            mujoco.mj_jac(model, data, J12[6 * k + 3:6 * k + 6], J12[6 * k:6 * k + 3], ref, foot)
        A = J12.ravel()[self._take] * self._scale2  # (2, n, 6): normalised joint torque per unit ground wrench
        ar, al = A
        sr, sl = self.scale
        br, bl = sr * tau_hang[0], sl * tau_hang[1]
        A2 = A.reshape(-1, 6)
        H = A2.T.dot(A2)
        eps = 1e-3 * float(np.trace(H)) / 12.0
        H[self._diag] += 2.0 * eps
        rhs = ar.T.dot(br) - al.T.dot(bl - al.dot(W)) + eps * W
        mujoco.mju_cholFactor(H, 0.0)
        F = self._F
        mujoco.mju_cholSolve(F, H, rhs)
        return [(br - ar.dot(F)) / sr, (bl - al.dot(W - F)) / sl]
