"""``srl_gym/WELiBotAssist-v0``: WELiBot moves a seated person's forearm along the paper's straight-line motions."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from srl_gym.devices.welibot import WELiBot, WELiBotParams
from srl_gym.emg import EMGProxy
from srl_gym.envs.base import (
    DIVERGENCE_REWARD,
    OffscreenRenderMixin,
    check_env_options,
    checked_action,
    physics_diverged,
    sum_terms,
)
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
EMG_WINDOW_S = 0.3  # eq. (45): T = 300 ms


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


def emg_rms(a, dt: float, window: float = EMG_WINDOW_S) -> np.ndarray:
    """Moving RMS V(t) = sqrt(1/T int_{-T/2}^{T/2} e^2(t + tau) dtau) of a sampled signal along axis 0, eq. (45)
    (the window is truncated at the ends of the record)."""
    a = np.asarray(a, dtype=float)
    half = max(int(round(0.5 * window / dt)), 0)
    c = np.concatenate([np.zeros((1,) + a.shape[1:]), np.cumsum(a**2, axis=0)])
    n = len(a)
    i = np.arange(n)
    lo, hi = np.maximum(i - half, 0), np.minimum(i + half + 1, n)
    shape = (-1,) + (1,) * (a.ndim - 1)
    return np.sqrt((c[hi] - c[lo]) / (hi - lo).reshape(shape))


@dataclass
class _Reference:
    """Cached reference of one motion on the env's step grid."""

    p: np.ndarray  # cuff path (n, 3) in the rail frame
    v: np.ndarray  # cuff velocity (n, 3)
    q_arm: np.ndarray  # human arm joint reference (n, 4)
    qd_arm: np.ndarray
    tau_ff: np.ndarray  # inverse dynamics of the arm alone along q_arm (n, 4)
    duration: float


class WELiBotAssistEnv(OffscreenRenderMixin, gym.Env):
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
    Torques of slider 1, joint A_1 and slider 2 as fractions of their limits (``WELiBotParams.torque_limits``).

    ## Observation (float64, 30)
    active joint angles (3) and velocities (3); cuff position P (3) and velocity (3) [m, m/s, rail frame];
    reference position and velocity (6); end point (3); phase t / T_motion clipped to [0, 1.5] (1); human arm
    joint angles and velocities (8).

    ## Reward
    ``reward_tracking`` = -w_tracking x min(|P - P_ref| / 1 cm, 10); ``reward_emg`` = -w_emg x the sum of the
    EMG-proxy activations of biceps brachii, anterior deltoid and infraspinatus of the arm;
    ``reward_ctrl`` = -w_ctrl x |action|^2.

    ## Episode end
    Truncation at the registered limit (250 steps = 2.5 s at the default frame_skip); termination if the
    physics diverges. ``info`` (every step): the reward terms, ``tracking_error`` [m], ``emg`` /
    ``emg_unassisted`` (the three muscles), ``emg_rms`` / ``emg_rms_unassisted`` (eq. 45, trailing 300 ms
    window online), ``emg_mav`` / ``emg_mav_unassisted`` (mean of V_EMG over the motion so far),
    ``displacement`` (P - P at the start, eq. 46's input), ``tracking_rms`` over the motion so far and
    ``is_success`` (tracking RMS < 5 mm and current error < 5 mm).
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 100}
    env_id = "srl_gym/WELiBotAssist-v0"
    TAU_H_LABELS = ("shoulder flexion", "shoulder abduction", "shoulder rotation", "elbow flexion")
    EVAL_VARIANTS = {"motion": ("circumferential", "rising", "reaching", "combined", "assist")}

    def __init__(self, motion: str = "assist", human: Human | str | None = None, side: str = "right",
                 robot: WELiBotParams | str | None = None, human_effort: float = 0.5,
                 human_bandwidth_hz: float = 2.0, tracking_weight: float = 1.0, emg_weight: float = 1.0,
                 ctrl_weight: float = 0.05, hold_time: float = 0.5, start_noise: float = 0.00025,
                 torque_noise: float = 0.02, frame_skip: int = 5, render_mode: str | None = None,
                 width: int = 480, height: int = 480, camera_name: str = "side"):
        if motion not in (*MOTIONS, "random"):
            raise ValueError(f"{self.env_id}: motion must be one of {[*MOTIONS, 'random']}, got {motion!r}")
        check_env_options(self, render_mode)
        for name, v, lo, hi in (("human_effort", human_effort, 0.0, 1.0), ("start_noise", start_noise, 0.0, 0.02),
                                ("torque_noise", torque_noise, 0.0, 0.5), ("hold_time", hold_time, 0.0, 5.0),
                                ("human_bandwidth_hz", human_bandwidth_hz, 0.1, 20.0)):
            if not (np.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"{self.env_id}: {name} must be in [{lo}, {hi}], got {v!r}")
        if side not in SIDE_SUFFIX:
            raise ValueError(f"{self.env_id}: side must be 'right' or 'left', got {side!r}")
        check_env_options(self, None, frame_skip)
        self.motion, self.frame_skip = motion, int(frame_skip)
        self.bot = WELiBot(robot)
        self.human = make_human(human)
        self.place = ArmPlacement(side=side)
        self.human_effort, self.hold_time = float(human_effort), float(hold_time)
        self.start_noise, self.torque_noise = float(start_noise), float(torque_noise)
        self.w = {"tracking": tracking_weight, "emg": emg_weight, "ctrl": ctrl_weight}
        self.render_mode, self.width, self.height, self.camera_name = render_mode, width, height, camera_name
        self._renderer = None
        self.model = build_welibot_scene(self.bot, self.human, self.place)
        self.data = mujoco.MjData(self.model)
        self.arm_model = build_arm_model(self.human, self.place)
        self.arm_data = mujoco.MjData(self.arm_model)
        m, s = self.model, SIDE_SUFFIX[side]
        self._act_q = np.array([m.joint(n).qposadr[0] for n in ACTIVE])
        self._act_v = np.array([m.joint(n).dofadr[0] for n in ACTIVE])
        self._act = np.array([m.actuator(n + "_motor").id for n in ACTIVE])
        self._tau_max = np.asarray(self.bot.p.torque_limits, float)
        arm = ["human/" + j + s for j in ARM_JOINTS]
        self._arm_q = np.array([m.joint(n).qposadr[0] for n in arm])
        self._arm_v = np.array([m.joint(n).dofadr[0] for n in arm])
        self._arm_act = np.array([m.actuator(n + "_motor").id for n in arm])
        self._arm_lim = m.actuator_ctrlrange[self._arm_act].copy()
        am = self.arm_model
        self._ref_q = np.array([am.joint(n).qposadr[0] for n in arm])
        self._ref_v = np.array([am.joint(n).dofadr[0] for n in arm])
        self._site_P = m.site("welibot/P").id
        self._site_cuff_ref = am.site("human/cuff").id
        self.emg = EMGProxy(self.human)
        self._emg_ref = EMGProxy(self.human)
        self._emg_joints = np.array([self.emg.joint_names.index(j.removeprefix("human/")) for j in arm])
        self._muscles = np.array([self.emg.index(mu + s) for mu in MUSCLES])
        self._muscle_names = tuple(mu + s for mu in MUSCLES)
        self.human_bandwidth = 2 * np.pi * float(human_bandwidth_hz)
        self._refs: dict[str, _Reference] = {}
        for name, (p0, p1) in MOTIONS.items():  # fail at construction if a motion leaves the workspace
            th = self.bot.inverse(np.array([p0, p1]))
            lo, hi = self.bot.p.rail_arc
            if not np.isfinite(th).all() or (th[:, [0, 2]] < lo).any() or (th[:, [0, 2]] > hi).any():
                raise ValueError(f"{self.env_id}: motion {name!r} ({p0} -> {p1} m) leaves the workspace or the rail "
                                 f"arc {np.rad2deg(self.bot.p.rail_arc).round(1).tolist()} deg of this WELiBot")
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(30,), dtype=np.float64)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

    @property
    def dt(self) -> float:
        return self.model.opt.timestep * self.frame_skip

    # --------------------------------------------------------------------------- references
    def _arm_ik(self, target: np.ndarray, q0: np.ndarray, iters: int = 50) -> np.ndarray:
        """Damped least-squares IK of the arm for the cuff at ``target`` (rail frame), staying near ``q0``."""
        am, ad = self.arm_model, self.arm_data
        q = q0.copy()
        lo, hi = am.jnt_range[[am.dof_jntid[v] for v in self._ref_v]].T
        jac = np.zeros((3, am.nv))
        goal = RAIL_CENTRE + target
        for _ in range(iters):
            ad.qpos[self._ref_q] = q
            mujoco.mj_kinematics(am, ad)
            mujoco.mj_comPos(am, ad)
            err = goal - ad.site_xpos[self._site_cuff_ref]
            if np.linalg.norm(err) < 1e-10:
                break
            mujoco.mj_jacSite(am, ad, jac, None, self._site_cuff_ref)
            Jq = jac[:, self._ref_v]
            lam = 1e-4
            dq = Jq.T @ np.linalg.solve(Jq @ Jq.T + lam * np.eye(3), err)
            dq += 0.05 * (np.eye(4) - np.linalg.pinv(Jq) @ Jq) @ (q0 - q)  # stay near the start posture
            q = np.clip(q + dq, lo, hi)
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
        am, ad = self.arm_model, self.arm_data
        tau = np.zeros((n, 4))
        for k in range(n):
            ad.qpos[self._ref_q], ad.qvel[self._ref_v], ad.qacc[self._ref_v] = q[k], qd[k], qdd[k]
            mujoco.mj_inverse(am, ad)
            tau[k] = ad.qfrc_inverse[self._ref_v] - ad.qfrc_passive[self._ref_v]
        ref = _Reference(p, vel, q, qd, tau, T)
        self._refs[name] = ref
        return ref

    # --------------------------------------------------------------------------- state
    def _set_configuration(self, P: np.ndarray, q_arm: np.ndarray) -> None:
        """Robot joints for the cuff at P (analytic IK and passive angles) and the arm posture, at rest."""
        set_assembled(self.model, self.data, self.bot, self.bot.inverse(P))
        self.data.qpos[self._arm_q] = q_arm
        self.data.qvel[:] = 0.0

    def cuff_position(self) -> np.ndarray:
        return self.data.site_xpos[self._site_P] - RAIL_CENTRE

    def cuff_velocity(self) -> np.ndarray:
        v = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, self._site_P, v, 0)
        return v[3:].copy()

    def reference_at(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        k = min(k, len(self.ref.p) - 1)
        return self.ref.p[k], self.ref.v[k]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        name = self.motion
        if options and "motion" in options:
            name = options["motion"]
            if name not in MOTIONS:
                raise ValueError(f"{self.env_id}: options['motion'] must be one of {list(MOTIONS)}, got {name!r}")
        elif name == "random":
            name = list(MOTIONS)[int(self.np_random.integers(len(MOTIONS)))]
        self.current_motion = name
        self.ref = self._reference(name)
        mujoco.mj_resetData(self.model, self.data)
        noise = self.np_random.normal(0.0, self.start_noise, 3) if self.start_noise > 0 else np.zeros(3)
        start = self.ref.p[0] + noise
        q_arm = self._arm_ik(start, self.ref.q_arm[0])
        self._set_configuration(start, q_arm)
        mujoco.mj_forward(self.model, self.data)
        self.k = 0
        self.p_start = self.cuff_position()
        M = np.zeros((self.arm_model.nv, self.arm_model.nv))
        self.arm_data.qpos[self._ref_q] = q_arm
        mujoco.mj_forward(self.arm_model, self.arm_data)
        mujoco.mj_fullM(self.arm_model, self.arm_data, M)
        M0 = M[np.ix_(self._ref_v, self._ref_v)]
        w = self.human_bandwidth
        self._Kh, self._Dh = M0 * w**2, 2.0 * M0 * w
        self.emg._lam[:] = 0.0
        self._emg_ref._lam[:] = 0.0
        self._hist_emg, self._hist_ref, self._sq_err = [], [], []
        self._recent = deque(maxlen=max(int(round(EMG_WINDOW_S / self.dt)), 1))
        self._mav = (np.zeros(len(self._muscles)), np.zeros(len(self._muscles)))
        return self._obs(), {"motion": name, "p_start": self.p_start.copy(), "p_end": self.ref.p[-1].copy()}

    def _obs(self) -> np.ndarray:
        d = self.data
        p_ref, v_ref = self.reference_at(self.k)
        phase = min(self.k * self.dt / self.ref.duration, 1.5)
        return np.concatenate([d.qpos[self._act_q], d.qvel[self._act_v], self.cuff_position(), self.cuff_velocity(),
                               p_ref, v_ref, self.ref.p[-1], [phase], d.qpos[self._arm_q],
                               d.qvel[self._arm_v]]).astype(np.float64)

    def _human_torque(self) -> np.ndarray:
        """PD to the reference arm motion plus human_effort x the arm's own inverse-dynamics feed-forward."""
        d = self.data
        k = min(self.k, len(self.ref.q_arm) - 1)
        e = self.ref.q_arm[k] - d.qpos[self._arm_q]
        ed = self.ref.qd_arm[k] - d.qvel[self._arm_v]
        tau = self.human_effort * self.ref.tau_ff[k] + self._Kh @ e + self._Dh @ ed
        return np.clip(tau, self._arm_lim[:, 0], self._arm_lim[:, 1])

    def _unassisted_torque(self) -> np.ndarray:
        """Inverse dynamics of the arm alone along its actual motion (no cuff, no robot)."""
        d, am, ad = self.data, self.arm_model, self.arm_data
        ad.qpos[self._ref_q] = d.qpos[self._arm_q]
        ad.qvel[self._ref_v] = d.qvel[self._arm_v]
        ad.qacc[self._ref_v] = d.qacc[self._arm_v]
        mujoco.mj_inverse(am, ad)
        tau = ad.qfrc_inverse[self._ref_v] - ad.qfrc_passive[self._ref_v]
        return np.clip(tau, self._arm_lim[:, 0], self._arm_lim[:, 1])

    def _activations(self, proxy: EMGProxy, tau_arm: np.ndarray) -> np.ndarray:
        full = np.zeros(len(proxy.joint_names))
        full[self._emg_joints] = tau_arm
        return proxy.activations(full)[self._muscles]

    def step(self, action):
        a = checked_action(self.env_id, self.action_space, action)
        d = self.data
        tau_r = np.clip(a, -1.0, 1.0) * self._tau_max
        if self.torque_noise > 0:
            tau_r = tau_r + self.np_random.normal(0.0, self.torque_noise, 3) * self._tau_max * 0.1
        d.ctrl[self._act] = np.clip(tau_r, -self._tau_max, self._tau_max)
        d.ctrl[self._arm_act] = self._human_torque()
        mujoco.mj_step(self.model, d, nstep=self.frame_skip)
        self.k += 1
        if physics_diverged(d):
            return (np.nan_to_num(self._obs()), float(DIVERGENCE_REWARD), True, False,
                    {"physics_diverged": True, "reward_diverged": DIVERGENCE_REWARD})
        p = self.cuff_position()
        p_ref, _ = self.reference_at(self.k)
        err = float(np.linalg.norm(p - p_ref))
        act = self._activations(self.emg, d.actuator_force[self._arm_act])
        act_ref = self._activations(self._emg_ref, self._unassisted_torque())
        terms = {"reward_tracking": -self.w["tracking"] * min(err / 0.01, 10.0),
                 "reward_emg": -self.w["emg"] * float(act.sum()),
                 "reward_ctrl": -self.w["ctrl"] * float(a @ a)}
        reward = sum_terms(terms)
        self._recent.append((act, act_ref))
        recent = np.array(self._recent)  # (n <= 300 ms, 2, muscles)
        rms, rms_ref = np.sqrt((recent**2).mean(axis=0))  # eq. 45 online: trailing window
        if self.k * self.dt <= self.ref.duration + 1e-9:  # MAV over the motion: changes only while it lasts
            self._hist_emg.append(act)
            self._hist_ref.append(act_ref)
            self._sq_err.append(err**2)
            H, R = np.array(self._hist_emg), np.array(self._hist_ref)
            self._mav = emg_rms(H, self.dt).mean(axis=0), emg_rms(R, self.dt).mean(axis=0)
        mav, mav_ref = self._mav
        track_rms = float(np.sqrt(np.mean(self._sq_err))) if self._sq_err else err
        names = self._muscle_names
        info = {**terms, "physics_diverged": False, "motion": self.current_motion, "tracking_error": err,
                "tracking_rms": track_rms, "displacement": p - self.p_start, "p": p, "p_ref": p_ref.copy(),
                "tau_r": d.actuator_force[self._act].copy(), "tau_h": d.actuator_force[self._arm_act].copy(),
                "emg": dict(zip(names, map(float, act))), "emg_unassisted": dict(zip(names, map(float, act_ref))),
                "emg_rms": dict(zip(names, map(float, rms))),
                "emg_rms_unassisted": dict(zip(names, map(float, rms_ref))),
                "emg_mav": dict(zip(names, map(float, mav))),
                "emg_mav_unassisted": dict(zip(names, map(float, mav_ref))),
                "is_success": bool(track_rms < 0.005 and err < 0.005)}
        return self._obs(), float(reward), False, False, info
