"""``srl_gym/WELiBotAssist-v0``: WELiBot moves a seated person's forearm along the paper's straight-line motions."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from srl_gym.devices.welibot import WELiBot, WELiBotParams
from srl_gym.emg_window import EMGWindows, emg_rms
from srl_gym.envs.actuation import SRLActuation
from srl_gym.envs.base import EMGPair, SRLEnv, check_number, sum_terms
from srl_gym.envs.human_kernels import pd_feedforward
from srl_gym.envs.physics import JointGroup, Physics, inverse_dynamics
from srl_gym.fastmath import clip, norm
from srl_gym.human import SIDE_SUFFIX, Human, make_human
from srl_gym.models.welibot import (
    ACTIVE,
    ARM_JOINTS,
    RAIL_CENTRE,
    ArmPlacement,
    build_arm_model,
    build_welibot_scene,
    set_assembled,
)

#: Start and end points [m] in the rail frame O-XYZ: the assist experiment (§6.2) and the mean measured start
#: and end points of the four motions of Table III.
MOTIONS = {
    "assist": ((0.24, 0.32, 0.00), (0.10, 0.37, 0.30)),
    "circumferential": ((0.24, 0.20, 0.23), (0.18, 0.27, 0.22)),
    "rising": ((0.18, 0.28, 0.24), (0.18, 0.30, 0.42)),
    "reaching": ((0.24, 0.20, 0.23), (0.19, 0.28, 0.25)),
    "combined": ((0.21, 0.25, 0.23), (0.17, 0.29, 0.41)),
}
MUSCLES = ("biceps_brachii", "anterior_deltoid", "infraspinatus")  # the paper's EMG sites (§6)


def trapezoid_profile(distance: float, t, accel: float = 0.5, v_max: float = 0.3) -> tuple[np.ndarray, np.ndarray,
                                                                                              np.ndarray]:
    """Path length, speed and acceleration at times ``t`` of a trapezoidal (or, for short moves, triangular)
    velocity profile with acceleration ``accel`` [m/s^2] and top speed ``v_max`` [m/s] (paper §6.1)."""
    t = np.asarray(t, dtype=float)
    ta = v_max / accel
    if accel * ta**2 > distance:  # never reaches v_max
        ta = np.sqrt(distance / accel)
        v_top, tc = accel * ta, 0.0
    else:
        v_top, tc = v_max, (distance - accel * ta**2) / v_max
    T = 2 * ta + tc
    s = np.where(t < ta, 0.5 * accel * t**2,
                 np.where(t < ta + tc, 0.5 * accel * ta**2 + v_top * (t - ta),
                          np.where(t < T, distance - 0.5 * accel * (T - t) ** 2, distance)))
    v = np.where(t < ta, accel * t, np.where(t < ta + tc, v_top, np.where(t < T, accel * (T - t), 0.0)))
    a = np.where(t < ta, accel, np.where(t < ta + tc, 0.0, np.where(t < T, -accel, 0.0)))
    return s, np.maximum(v, 0.0), np.where(t < 0, 0.0, a)


def motion_duration(distance: float, accel: float = 0.5, v_max: float = 0.3) -> float:
    ta = v_max / accel
    if accel * ta**2 > distance:
        return 2 * np.sqrt(distance / accel)
    return 2 * ta + (distance - accel * ta**2) / v_max


def repeatability(displacements) -> float:
    """3-D repeatability radius R = sqrt(sigma_x^2 + sigma_y^2 + sigma_z^2) of end-point displacements, eq. (46)."""
    D = np.asarray(displacements, dtype=float)
    if D.ndim != 2 or D.shape[1] != 3 or len(D) < 2:
        raise ValueError(f"repeatability needs >= 2 displacements of shape (n, 3), got {D.shape}")
    return float(np.sqrt((D.std(axis=0, ddof=1) ** 2).sum()))


@dataclass
class _Reference:
    """Cached reference of one motion on the env's step grid."""

    p: np.ndarray  # cuff path (n, 3) in the rail frame
    v: np.ndarray  # cuff velocity (n, 3)
    q_arm: np.ndarray  # human arm joint reference (n, 4)
    qd_arm: np.ndarray
    tau_ff: np.ndarray  # inverse dynamics of the arm alone along q_arm (n, 4)
    duration: float


class CuffPoint:
    """WELiBot's end effector P for ``ee_delta``: the analytic position (eqs. 20-23) in the rail frame and its
    Jacobian w.r.t. the active joints (`WELiBot.jacobian`)."""

    dims = 3

    def __init__(self, bot: WELiBot, joints: JointGroup):
        self.bot, self.joints = bot, joints

    def position(self) -> np.ndarray:
        return self.bot.forward(self.joints.q)

    def jacobian(self) -> np.ndarray:
        return self.bot.jacobian(self.joints.q)[:3]


class WELiBotPhysics(Physics):
    """The WELiBot scene (`srl_gym.models.welibot`): the mechanism on its rail (active joints slider 1, A_1,
    slider 2), the seated human's arm in the cuff, and the arm alone (no cuff, no robot) for the unassisted
    reference."""

    def __init__(self, model: mujoco.MjModel, arm_model: mujoco.MjModel, arm_joints: tuple[str, ...]):
        super().__init__(model)
        m, d = self.model, self.data
        self.srl = JointGroup(m, d, ACTIVE)
        self.human = JointGroup(m, d, arm_joints)
        self.arm_model, self.arm_data = arm_model, mujoco.MjData(arm_model)
        self.ref_human = JointGroup(arm_model, self.arm_data, arm_joints)
        self.site_P = m.site("welibot/P").id
        self.site_cuff_ref = arm_model.site("human/cuff").id

    def cuff_position(self) -> np.ndarray:
        """P [m] in the rail frame."""
        return self.data.site_xpos[self.site_P] - RAIL_CENTRE

    def cuff_velocity(self) -> np.ndarray:
        v = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self.site_P, v, 0)
        return v[3:].copy()

    def unassisted_state(self) -> np.ndarray:
        """What the unassisted reference needs of this step (12,): the arm's joint angles, velocities and
        accelerations."""
        h = self.human
        return np.concatenate([h.q, h.qd, self.data.qacc[h.vadr]])

    def unassisted_torque(self, state: np.ndarray | None = None) -> np.ndarray:
        """Inverse dynamics of the arm alone along its actual motion (no cuff, no robot), within its strength [N m]:
        of this step, or of a step recorded by :meth:`unassisted_state`."""
        h, r = self.human, self.ref_human
        if state is None:
            q, qd, qdd = h.q, h.qd, self.data.qacc[h.vadr]
        else:
            s = np.asarray(state, float)
            q, qd, qdd = s[0:4], s[4:8], s[8:12]
        qf = inverse_dynamics(self.arm_model, self.arm_data, r.qadr, r.vadr, q, qd, qdd)
        return clip(qf[r.vadr], h.torque_limits[:, 0], h.torque_limits[:, 1])


class WELiBotAssistEnv(SRLEnv):
    """WELiBot (Jiang et al. 2025) assists a seated person's arm along straight cuff paths.

    The robot (`srl_gym.devices.welibot`, Table I geometry) is on a rail around the trunk; the person's forearm
    is in its cuff. A motion (``motion``: ``assist`` = the EMG experiment of §6.2 from (0.24, 0.32, 0) to (0.10,
    0.37, 0.30) m, or ``circumferential``, ``rising``, ``reaching``, ``combined`` with Table III's start and end
    points, or ``random`` = one of the five per episode) is a straight line with the paper's trapezoidal
    profile (a = 0.5 m/s^2, v_max = 0.3 m/s), then a hold at the end point.

    The human is torque-driven (motors limited by MVC x strength of the side, `srl_gym.human`): it tracks its
    reference arm motion (inverse kinematics of the cuff path) with a PD of bandwidth ``human_bandwidth_hz``
    plus ``human_effort`` x its own inverse-dynamics feed-forward. ``human_effort`` < 1 models a person who
    relies on the device (the paper's subjects were assisted by a position-controlled robot): without help the
    arm then sags off the path. The unassisted reference is the inverse dynamics of the arm alone along its
    actual motion (what the muscles would have to produce without WELiBot).

    ## Action (3, in [-1, 1])
    The active joints slider 1, A_1, slider 2 in the ``action_mode`` (`srl_gym.envs.actuation`): torques as
    fractions of their limits (``WELiBotParams.torque_limits``; ``"torque"``, default), set points (sliders within
    the rail arc, A_1 within +-180 deg; ``"joint_pd"``) or moves of the cuff goal P in the rail frame
    (``"ee_delta"``); ``torque_noise`` is added to the motor torques in every mode.

    ## Observation (float64, 30)
    active joint angles (3) and velocities (3); cuff position P (3) and velocity (3) [m, m/s, rail frame];
    reference position and velocity (6); end point (3); phase t / T_motion clipped to [0, 1.5] (1); human arm
    joint angles and velocities (8).

    ## Reward
    ``reward_tracking`` = -w_tracking x min(|P - P_ref| / ``tracking_scale``, 10); ``reward_emg`` = -w_emg x the sum of
    the EMG-proxy activations of biceps brachii, anterior deltoid and infraspinatus of the arm;
    ``reward_ctrl`` = -w_ctrl x |tau / tau_max|^2 (the motors' torques, in every mode).

    ## Starting state
    The motion's start point + N(0, ``start_noise``) per axis, the arm by IK there, at rest.

    ## Episode end
    Truncation at the registered limit (250 steps = 2.5 s at the default frame_skip); termination if the
    physics diverges. ``info`` (every step): the reward terms, ``tracking_error`` [m], ``emg`` /
    ``emg_unassisted`` (the three muscles), ``emg_rms`` / ``emg_rms_unassisted`` (eq. 45, trailing 300 ms
    window online), ``emg_mav`` / ``emg_mav_unassisted`` (mean of V_EMG over the motion so far; ``in_motion``
    says whether this step counts), ``displacement`` (P - P at the start, eq. 46's input), ``tracking_rms`` over the
    motion so far and ``is_success`` (tracking RMS < 5 mm and current error < 5 mm). The unassisted reference is
    the inverse dynamics of the arm alone along its actual motion, computed only when asked (``unassisted_emg``):
    by default ``info`` carries the record ``unassisted_state`` and ``episode_metrics`` computes its torques,
    activations and ``emg_mav_unassisted`` from it; ``"torque"`` adds ``tau_unassisted`` every step; ``"step"``
    adds ``emg_unassisted``, ``emg_rms_unassisted`` and ``emg_mav_unassisted`` every step too (one more EMG
    solve per step).
    With ``emg_model="musculoskeletal"`` (`srl_gym.musculoskeletal`: static optimisation over MyoSuite's muscle
    geometry at the human's current angles, velocities for the force-velocity curve) ``emg`` holds that model's
    muscles of the papers' names; ``emg_q`` / ``emg_qd`` (the angles it was evaluated at) and ``emg_reserve`` (per
    joint, the torque the muscles could not produce [N m]) are added.

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``motion`` | ``"assist"`` | one of the five motions or ``"random"`` (``reset(options={"motion": m})``) |
    | ``human``, ``side`` | healthy male, ``"right"`` | the person and the arm in the cuff |
    | ``emg_model`` | ``"torque_share"`` | EMG proxy: ``"torque_share"`` or ``"musculoskeletal"`` (see Info) |
    | ``unassisted_emg`` | ``"episode"`` | ``"episode"``, ``"torque"`` or ``"step"`` (see Info) |
    | ``robot`` | Table I | `WELiBotParams` or config name |
    | ``human_effort`` | 0.5 | share of its own inverse-dynamics feed-forward the person produces, [0, 1] |
    | ``human_bandwidth_hz`` | 2 | the person's PD bandwidth |
    | ``tracking_weight``, ``emg_weight``, ``ctrl_weight`` | 1, 1, 0.01 | reward weights |
    | ``tracking_scale`` | 0.01 | tracking error normaliser [m] |
    | ``hold_time`` | 0.5 | hold at the end point [s] |
    | ``start_noise``, ``torque_noise`` | 0.25 mm, 0.02 | start noise [m]; motor noise (x 0.1 x limit) |
    | ``frame_skip`` | 5 | physics steps (2 ms) per env step |
    | ``action_mode`` | ``"torque"`` | ``"torque"``, ``"joint_pd"``, ``"ee_delta"`` |
    | ``pd_kp``, ``pd_kd`` | 1500, 5 | PD gains of the position modes [N m/rad, N m s/rad] (Jiang Fig. 12's) |
    | ``ee_step`` | 0.02 | largest cuff-goal move per step and axis in ``ee_delta`` [m] |
    | ``render_mode``, ``width``, ``height``, ``camera_name`` | None, 480, 480, ``"side"`` | rendering |

    ## Version history
    - v0: initial version; the env-layer release kept the trajectories in torque mode. Reward audit (issue #15):
      ``ctrl_weight`` 0.05 -> 0.01, because at 0.05 the return ranked a policy that tracks 5 % better (3.06 vs 3.23 mm
      RMS on 10 validation episodes) with slightly less EMG below the PD agent, for 1.6 more motor-effort penalty.
      The speed release (issue 17) computes the unassisted reference only when asked, as the other envs do (it was
      computed every step whatever ``unassisted_emg`` said): by default ``info`` carries ``unassisted_state`` and
      ``episode_metrics`` gives ``emg_mav_unassisted`` (the same value); ``unassisted_emg="step"`` keeps the per-step
      ``emg_unassisted`` / ``emg_rms_unassisted`` / ``emg_mav_unassisted`` of before. Trajectories unchanged.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 100}
    env_id = "srl_gym/WELiBotAssist-v0"
    MUSCULOSKELETAL = True
    TAU_H_LABELS = ("shoulder flexion", "shoulder abduction", "shoulder rotation", "elbow flexion")
    EVAL_VARIANTS = {"motion": ("circumferential", "rising", "reaching", "combined", "assist")}

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 100}
    RESET_OPTIONS = ("motion",)

    def __init__(self, motion: str = "assist", human: Human | str | None = None, side: str = "right",
                 robot: WELiBotParams | str | None = None, human_effort: float = 0.5,
                 human_bandwidth_hz: float = 2.0, tracking_weight: float = 1.0, emg_weight: float = 1.0,
                 ctrl_weight: float = 0.01, tracking_scale: float = 0.01, hold_time: float = 0.5,
                 start_noise: float = 0.00025, torque_noise: float = 0.02, frame_skip: int = 5,
                 render_mode: str | None = None, width: int = 480, height: int = 480, camera_name: str = "side",
                 action_mode: str = "torque", pd_kp: float = 1500.0, pd_kd: float = 5.0, ee_step: float = 0.02,
                 unassisted_emg: str = "episode", emg_model: str = "torque_share"):
        eid = self.env_id
        if motion not in (*MOTIONS, "random"):
            raise ValueError(f"{eid}: motion must be one of {[*MOTIONS, 'random']}, got {motion!r}")
        self._check_common(render_mode=render_mode, frame_skip=frame_skip, width=width, height=height,
                           camera_name=camera_name, action_mode=action_mode, unassisted_emg=unassisted_emg,
                           emg_model=emg_model)
        self.human_effort = check_number(eid, "human_effort", human_effort, 0.0, 1.0)
        self.start_noise = check_number(eid, "start_noise", start_noise, 0.0, 0.02)
        self.torque_noise = check_number(eid, "torque_noise", torque_noise, 0.0, 0.5)
        self.hold_time = check_number(eid, "hold_time", hold_time, 0.0, 5.0)
        self.human_bandwidth = 2 * np.pi * check_number(eid, "human_bandwidth_hz", human_bandwidth_hz, 0.1, 20.0)
        self.w = {k: check_number(eid, f"{k}_weight", v, 0.0, 1e6)
                  for k, v in (("tracking", tracking_weight), ("emg", emg_weight), ("ctrl", ctrl_weight))}
        self.tracking_scale = check_number(eid, "tracking_scale", tracking_scale, 0.0, 1.0, low_open=True)
        pd = (check_number(eid, "pd_kp", pd_kp, 0.0, 1e5, low_open=True),
              check_number(eid, "pd_kd", pd_kd, 0.0, 1e4),
              check_number(eid, "ee_step", ee_step, 0.0, 0.5, low_open=True))
        if side not in SIDE_SUFFIX:
            raise ValueError(f"{eid}: side must be 'right' or 'left', got {side!r}")
        self.motion = motion
        self.bot = WELiBot(robot)
        self.human = make_human(human)
        self.place = ArmPlacement(side=side)
        s = SIDE_SUFFIX[side]
        arm = tuple("human/" + j + s for j in ARM_JOINTS)
        self.physics = WELiBotPhysics(build_welibot_scene(self.bot, self.human, self.place),
                                      build_arm_model(self.human, self.place), arm)
        p = self.physics
        self._tau_max = np.asarray(self.bot.p.torque_limits, float)
        arc = self.bot.p.rail_arc
        self.actuation = SRLActuation(p.model, p.data, p.srl, action_mode, peak=self._tau_max,
                                      end_effector=CuffPoint(self.bot, p.srl) if action_mode == "ee_delta" else None,
                                      gains=(pd[0], pd[1]), ee_step=pd[2],
                                      target_range=np.array([arc, (-np.pi, np.pi), arc]))
        self._arm_lim = p.human.torque_limits
        self.emg = EMGPair(self.human, tuple(j.removeprefix("human/") for j in arm), tuple(mu + s for mu in MUSCLES),
                           model=emg_model)
        self._refs: dict[str, _Reference] = {}
        for name, (p0, p1) in MOTIONS.items():  # fail at construction if a motion leaves the workspace
            th = self.bot.inverse(np.array([p0, p1]))
            lo, hi = self.bot.p.rail_arc
            if not np.isfinite(th).all() or (th[:, [0, 2]] < lo).any() or (th[:, [0, 2]] > hi).any():
                raise ValueError(f"{eid}: motion {name!r} ({p0} -> {p1} m) leaves the workspace or the rail "
                                 f"arc {np.rad2deg(self.bot.p.rail_arc).round(1).tolist()} deg of this WELiBot")
        self._setup(30, 3)

    # --------------------------------------------------------------------------- references
    def _arm_ik(self, target: np.ndarray, q0: np.ndarray, iters: int = 50) -> np.ndarray:
        """Damped least-squares IK of the arm for the cuff at ``target`` (rail frame), staying near ``q0``."""
        p = self.physics
        am, ad, rh = p.arm_model, p.arm_data, p.ref_human
        q = q0.copy()
        lo, hi = am.jnt_range[[am.dof_jntid[v] for v in rh.vadr]].T
        jac = np.zeros((3, am.nv))
        goal = RAIL_CENTRE + target
        for _ in range(iters):
            ad.qpos[rh.qadr] = q
            mujoco.mj_kinematics(am, ad)
            mujoco.mj_comPos(am, ad)
            err = goal - ad.site_xpos[p.site_cuff_ref]
            if np.linalg.norm(err) < 1e-10:
                break
            mujoco.mj_jacSite(am, ad, jac, None, p.site_cuff_ref)
            Jq = jac[:, rh.vadr]
            lam = 1e-4
            dq = Jq.T @ np.linalg.solve(Jq @ Jq.T + lam * np.eye(3), err)
            dq += 0.05 * (np.eye(4) - np.linalg.pinv(Jq) @ Jq) @ (q0 - q)  # stay near the start posture
            q = clip(q + dq, lo, hi)
        if np.linalg.norm(err) > 1e-6:
            raise ValueError(f"{self.env_id}: the arm cannot put the cuff at {np.round(target, 4).tolist()} m "
                             f"(residual {np.linalg.norm(err):.2e} m)")
        return q

    def _reference(self, name: str) -> _Reference:
        if name in self._refs:
            return self._refs[name]
        p0, p1 = (np.asarray(x, float) for x in MOTIONS[name])
        dist = float(np.linalg.norm(p1 - p0))
        T = motion_duration(dist)
        n = int(np.ceil((T + self.hold_time) / self.dt)) + 2
        t = np.arange(n) * self.dt
        s, v, _ = trapezoid_profile(dist, t)
        e = (p1 - p0) / dist
        p = p0 + s[:, None] * e
        vel = v[:, None] * e
        q = np.zeros((n, 4))
        guess = np.deg2rad([40.0, 20.0, 0.0, 80.0])
        for k in range(n):
            guess = q[k] = self._arm_ik(p[k], guess)
        qd = np.gradient(q, self.dt, axis=0)
        qdd = np.gradient(qd, self.dt, axis=0)
        ph = self.physics
        am, ad, rh = ph.arm_model, ph.arm_data, ph.ref_human
        tau = np.zeros((n, 4))
        for k in range(n):
            ad.qpos[rh.qadr], ad.qvel[rh.vadr], ad.qacc[rh.vadr] = q[k], qd[k], qdd[k]
            mujoco.mj_inverse(am, ad)
            tau[k] = ad.qfrc_inverse[rh.vadr] - ad.qfrc_passive[rh.vadr]
        ref = _Reference(p, vel, q, qd, tau, T)
        self._refs[name] = ref
        return ref

    # --------------------------------------------------------------------------- state
    def _set_configuration(self, P: np.ndarray, q_arm: np.ndarray) -> None:
        """Robot joints for the cuff at P (analytic IK and passive angles) and the arm posture, at rest."""
        set_assembled(self.model, self.data, self.bot, self.bot.inverse(P))
        self.data.qpos[self.physics.human.qadr] = q_arm
        self.data.qvel[:] = 0.0

    def cuff_position(self) -> np.ndarray:
        return self.physics.cuff_position()

    def cuff_velocity(self) -> np.ndarray:
        return self.physics.cuff_velocity()

    def reference_at(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        k = min(k, len(self.ref.p) - 1)
        return self.ref.p[k], self.ref.v[k]

    def _reset_task(self, options: dict) -> dict:
        name = self.motion
        if "motion" in options:
            name = options["motion"]
            if name not in MOTIONS:
                raise ValueError(f"{self.env_id}: options['motion'] must be one of {list(MOTIONS)}, got {name!r}")
        elif name == "random":
            name = list(MOTIONS)[int(self.np_random.integers(len(MOTIONS)))]
        self.current_motion = name
        self.ref = self._reference(name)
        ph = self.physics
        mujoco.mj_resetData(ph.model, ph.data)
        noise = self.np_random.normal(0.0, self.start_noise, 3) if self.start_noise > 0 else np.zeros(3)
        start = self.ref.p[0] + noise
        q_arm = self._arm_ik(start, self.ref.q_arm[0])
        self._set_configuration(start, q_arm)
        mujoco.mj_forward(ph.model, ph.data)
        self.actuation.reset()
        self.k = 0
        self.p_start = self.cuff_position()
        am, ad, rh = ph.arm_model, ph.arm_data, ph.ref_human
        M = np.zeros((am.nv, am.nv))
        ad.qpos[rh.qadr] = q_arm
        mujoco.mj_forward(am, ad)
        mujoco.mj_fullM(am, ad, M)
        M0 = M[np.ix_(rh.vadr, rh.vadr)]
        w = self.human_bandwidth
        self._Kh, self._Dh = M0 * w**2, 2.0 * M0 * w
        self._sq_sum, self._sq_n = 0.0, 0  # running sum of squared tracking errors over the motion, and their count
        nm = len(self.emg.muscles)
        rows = 2 if self.unassisted_emg == "step" else 1  # with the device (then unassisted, where asked per step)
        self._windows = EMGWindows(rows * nm, self.dt)  # eq. 45 online: trailing RMS, MAV over the motion
        return {"motion": name, "p_start": self.p_start.copy(), "p_end": self.ref.p[-1].copy()}

    def _get_obs(self) -> np.ndarray:
        p = self.physics
        d = p.data
        p_ref, v_ref = self.reference_at(self.k)
        o = self._obs_buf  # filled in place, returned as a copy
        o[0:3] = d.qpos[p.srl.qadr]
        o[3:6] = d.qvel[p.srl.vadr]
        o[6:9] = d.site_xpos[p.site_P]
        o[6:9] -= RAIL_CENTRE  # cuff_position()
        o[9:12] = p.cuff_velocity()
        o[12:15] = p_ref
        o[15:18] = v_ref
        o[18:21] = self.ref.p[-1]
        o[21] = min(self.k * self._dt / self.ref.duration, 1.5)
        o[22:26] = d.qpos[p.human.qadr]
        o[26:30] = d.qvel[p.human.vadr]
        return o.copy()

    def human_tracking_torque(self) -> np.ndarray:
        """PD to the reference arm motion plus human_effort x the arm's own inverse-dynamics feed-forward."""
        p = self.physics
        d, h, ref = p.data, p.human, self.ref
        k = min(self.k, len(ref.q_arm) - 1)
        tau = np.empty(len(h))
        pd_feedforward(self._Kh, self._Dh, ref.q_arm[k], ref.qd_arm[k], ref.tau_ff[k], self.human_effort, d.qpos,
                       d.qvel, h.qadr, h.vadr, self._arm_lim, tau)
        return tau

    def _control(self, a: np.ndarray) -> None:
        noise = (self.np_random.normal(0.0, self.torque_noise, 3) * self._tau_max * 0.1
                 if self.torque_noise > 0 else None)
        self.actuation.apply(a, extra_torque=noise)
        self._tau_h = self.human_tracking_torque()
        self.data.ctrl[self.physics.human.act] = self._tau_h

    def _after_step(self) -> None:
        self.k += 1

    def _effort_torque(self) -> np.ndarray:
        return self.physics.human.torque

    def _effort_posture(self) -> tuple[np.ndarray, np.ndarray]:
        h = self.physics.human
        return h.q, h.qd

    def _get_rew(self, a: np.ndarray) -> tuple[float, dict[str, float]]:
        p = self.physics
        pos = p.cuff_position()
        p_ref, _ = self.reference_at(self.k)
        err = norm(pos - p_ref)
        act = self._act
        u = self.actuation.torque_fraction()
        terms = {"reward_tracking": -self.w["tracking"] * min(err / self.tracking_scale, 10.0),
                 "reward_emg": -self.w["emg"] * float(act.sum()),
                 "reward_ctrl": -self.w["ctrl"] * float(u.dot(u))}
        if self.unassisted_emg == "step":  # the unassisted reference's activations every step (see Info)
            tau_u = p.unassisted_torque()
            posture = (self._emg_q, self._emg_qd) if self.emg.needs_posture else ()
            act_ref = self.emg.unassisted_activations(tau_u, *posture)
            sample = np.concatenate([act, act_ref])
        else:
            tau_u = act_ref = None
            sample = act
        in_motion = self.k * self._dt <= self.ref.duration + 1e-9
        if in_motion:  # the tracking RMS and the MAV cover the motion
            self._sq_sum += err**2
            self._sq_n += 1
        rms, mav = self._windows.append(sample, in_motion)
        self._step = (pos, p_ref, err, act, act_ref, tau_u, rms, mav, in_motion)
        return sum_terms(terms), terms

    def _get_info(self) -> dict:
        if not hasattr(self, "_step"):
            return {}
        pos, p_ref, err, act, act_ref, tau_u, rms, mav, in_motion = self._step
        track_rms = math.sqrt(self._sq_sum / self._sq_n) if self._sq_n else err
        names = self.emg.muscles
        n = len(names)  # the device's channels (then the unassisted ones with unassisted_emg="step")
        out = {"motion": self.current_motion, "tracking_error": err,
               "tracking_rms": track_rms, "displacement": pos - self.p_start, "p": pos, "p_ref": p_ref.copy(),
               "tau_r": self.physics.srl.torque, "tau_h": self.physics.human.torque, "in_motion": in_motion,
               "emg_rms": dict(zip(names, rms[:n].tolist())), "emg_mav": dict(zip(names, mav[:n].tolist())),
               "is_success": bool(track_rms < 0.005 and err < 0.005)}
        if act_ref is not None:
            out["emg_rms_unassisted"] = dict(zip(names, rms[n:].tolist()))
            out["emg_mav_unassisted"] = dict(zip(names, mav[n:].tolist()))
        return out

    def unassisted_state(self) -> np.ndarray:
        return self.physics.unassisted_state()

    def unassisted_torque(self, state: np.ndarray | None = None) -> np.ndarray:
        """The arm's four torques without WELiBot (`WELiBotPhysics.unassisted_torque`) [N m]."""
        return self.physics.unassisted_torque(state)

    def _emg_info(self) -> dict:
        if self.unassisted_emg != "step":
            return super()._emg_info()
        _, _, _, act, act_ref, tau_u, _, _, _ = self._step
        out = {"emg": self.emg.as_dict(act), "emg_unassisted": self.emg.as_dict(act_ref), "tau_unassisted": tau_u}
        if self.emg.needs_posture:
            out["emg_q"], out["emg_qd"] = self._emg_q, self._emg_qd
            out["emg_reserve"] = dict(zip(self.emg.joints, self.emg.last_reserve.tolist()))
        return out

    def episode_metrics(self, infos: list[dict]) -> dict:
        """Also ``displacement``, ``tracking_rms`` and ``emg_mav`` of the last step and ``emg_mav_unassisted``: the
        last step's where it was computed every step (``unassisted_emg="step"``), else eq. 45's mean moving RMS of the
        episode's unassisted activations over the motion's steps (the same value)."""
        out = super().episode_metrics(infos)
        last = infos[-1] if infos else {}
        for k in ("displacement", "emg_mav", "emg_mav_unassisted", "tracking_rms"):
            if k in last:
                out[k] = last[k]
        if "emg_mav_unassisted" not in out and "emg_unassisted_series" in out:
            motion = [i["in_motion"] for i in infos if "emg" in i]
            n = sum(motion)  # the motion's steps come first
            if n:
                U = out["emg_unassisted_series"][:n]
                out["emg_mav_unassisted"] = dict(zip(out["emg_mean"], emg_rms(U, self.dt).mean(axis=0).tolist()))
        return out
