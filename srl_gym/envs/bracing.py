"""``srl_gym/Bracing-v0``: the SRL braces a crouching worker against the environment (Parietti 2014)."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from srl_gym.emg import EMGProxy
from srl_gym.envs.base import (
    DIVERGENCE_REWARD,
    OffscreenRenderMixin,
    check_env_options,
    checked_action,
    physics_diverged,
    sum_terms,
)
from srl_gym.human import make_human
from srl_gym.models.bracing import build_bracing_scene, profile_segments
from srl_gym.statics.bracing import (
    ParietiModel,
    external_load,
    load_bearing_efficiency,
    optimal_srl_torques,
    planar_jacobian,
    srl_ik_to_point,
)


def profile_candidates(segments, hip: np.ndarray, reach: float, k: int) -> np.ndarray:
    """``k`` contact points spread over the parts of the profile within ``reach`` of the hip (Parietti Fig. 5:
    the intersection of the SRL workspace and the environment), shape (k, 2); NaN rows pad when none."""
    pts = []
    for s in segments:
        p0, p1 = np.asarray(s.p0, float), np.asarray(s.p1, float)
        t = np.linspace(0.0, 1.0, 400)[:, None]
        line = p0 + t * (p1 - p0)
        pts.append(line[np.linalg.norm(line - hip, axis=1) <= reach - 1e-6])
    pts = np.concatenate(pts) if pts else np.zeros((0, 2))
    out = np.full((k, 2), np.nan)
    if len(pts):
        idx = np.round(np.linspace(0, len(pts) - 1, k)).astype(int)
        out[:] = pts[idx]
    return out


class BracingEnv(OffscreenRenderMixin, gym.Env):
    """Parietti & Asada (2014): a worker holds a crouch; the SRL chooses where to brace, then shares the load.

    Planar sagittal model of half the human-machine system (`srl_gym.models.bracing`): foot fixed, ankle,
    knee and hip hinges, torso + SRL base of 40 kg with its CoM 0.15 m from the hip; a 3-joint SRL arm
    (wrist 30, elbow 40, shoulder 70 N m; links 0.4 m) hangs from the hip. The environment profile
    (``"floor"`` or ``"aircraft"``: floor, hull wall, overhead beam; ``randomize_profile`` moves the wall
    and the beam) gives K candidate contacts, spread over its parts within the SRL's reach.

    The first step *selects the contact*: ``action[0]`` in [-1, 1] picks candidate
    ``round((a0 + 1) / 2 (K - 1))``; the arm is placed there by inverse kinematics (the reach itself is not
    simulated) and its hand is welded to the contact (a gripping, no-slip contact as in Parietti). Every
    later step, ``action[1:4]`` are the wrist, elbow and shoulder torques as fractions of their limits.
    The worker holds the crouch (a stiff posture controller: Parietti's analysis is static); the torque
    the worker must produce is what the SRL leaves: tau_H = J_H^T (F_ext - J_R^-T tau_R) (Parietti eq.
    12) at the braced configuration, so a better contact and better torques lower the human's effort.

    ## Observation (float64, 3 + 3 + 3 + 3 + 1 + 2 + 3K)
    human joint angles and velocities, SRL joint angles and velocities, braced flag, chosen contact
    relative to the hip (x, z), and per candidate (x, z relative to the hip, valid flag).

    ## Reward
    ``reward_human`` = -w_human ||tau_H||^2 / 10^4, ``reward_robot`` = -w_robot ||tau_R||^2 / 10^4,
    ``reward_emg`` = -w_emg x mean activation of the leg muscles (EMG proxy of the right leg).

    ## Episode end
    Truncation at the registered limit (100 steps = 1 s); termination if the physics diverges.
    ``info``: ``tau_h``, ``tau_r`` [N m], ``contact``, ``eta`` (load-bearing efficiency, eqs. 6-8),
    ``tau_h_sq``, the EMG proxy and its unassisted reference.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 100}
    env_id = "srl_gym/Bracing-v0"

    def __init__(self, posture_deg: tuple[float, float, float] | None = None, profile: str = "floor",
                 randomize_profile: bool = False, n_candidates: int = 16, frame_skip: int = 5,
                 human_weight: float = 1.0, robot_weight: float = 0.1, emg_weight: float = 0.5,
                 render_mode: str | None = None, width: int = 480, height: int = 360, robot: str = "srl_parietti2014"):
        check_env_options(self, render_mode)
        if n_candidates < 2:
            raise ValueError(f"{self.env_id}: n_candidates must be >= 2, got {n_candidates}")
        self.pm = ParietiModel.load(robot)
        self.posture = self.pm.posture(*(posture_deg or (None, None, None)))
        self.profile, self.randomize_profile = profile, bool(randomize_profile)
        self.K, self.frame_skip = int(n_candidates), int(frame_skip)
        self.w = {"human": human_weight, "robot": robot_weight, "emg": emg_weight}
        self.render_mode, self.width, self.height = render_mode, width, height
        self._renderer = None
        self.tau_max = np.asarray(self.pm.srl_tau_max, float)  # wrist, elbow, shoulder
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(15 + 3 * self.K,), dtype=np.float64)
        self.emg = EMGProxy(make_human())
        self._emg_ref = EMGProxy(make_human())  # its own warm start
        self._legs = [self.emg.joint_names.index(n) for n in ("ankle_flex_r", "knee_flex_r", "hip_flex_r")]
        legs = ("soleus", "medial_gastrocnemius", "tibialis_anterior", "vastus_lateralis", "rectus_femoris",
                "hamstrings", "gluteus_maximus", "iliopsoas")
        self._leg_muscles = [self.emg.index(m + "_r") for m in legs]
        self._build(profile_segments(profile))

    @property
    def dt(self) -> float:
        return self.model.opt.timestep * self.frame_skip

    def _build(self, segments) -> None:
        self.segments = segments
        self.model = build_bracing_scene(self.pm, segments)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._q = {n: m.joint(n).qposadr[0] for n in ("human/ankle", "human/knee", "human/hip", "srl/shoulder",
                                                      "srl/elbow", "srl/wrist")}
        self._v = {n: m.joint(n).dofadr[0] for n in self._q}
        self._act = {n: m.actuator(n + "_motor").id for n in self._q}
        self._eq = m.equality("srl/brace").id
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------------------ helpers
    def hip(self) -> np.ndarray:
        return self.pm.hip(self.posture)

    def _set_human_posture(self) -> None:
        a1, a2, beta = self.posture
        d = self.data
        d.qpos[self._q["human/ankle"]] = a1
        d.qpos[self._q["human/knee"]] = a2
        d.qpos[self._q["human/hip"]] = beta - a1 - a2

    def _srl_jacobian(self):
        """J_R from the SRL's current angles, as a chain grounded at the contact (Parietti App. A)."""
        if self.contact is None:
            return None
        d = self.data
        beta = self.posture[2]
        phi_u = beta + d.qpos[self._q["srl/shoulder"]]  # hip -> elbow, absolute
        phi_l = phi_u + d.qpos[self._q["srl/elbow"]]  # elbow -> hand, absolute
        a1 = phi_l + np.pi  # contact -> elbow
        a2 = (phi_u + np.pi) - a1  # elbow -> hip, relative
        return planar_jacobian(self.pm.srl_links, a1, a2)

    def _place_arm(self, contact: np.ndarray) -> bool:
        """Put the SRL hand on ``contact`` (elbow away from the body) and weld it there."""
        sols = srl_ik_to_point(self.pm.srl_links, contact, self.hip())
        if not sols:
            return False
        beta = self.posture[2]
        best = None
        for a1, a2 in sols:  # contact -> elbow -> hip
            elbow = contact + self.pm.srl_links[0] * np.array([np.cos(a1), np.sin(a1)])
            phi_u = np.arctan2(*(elbow - self.hip())[::-1])
            phi_l = np.arctan2(*(contact - elbow)[::-1])
            cand = (phi_u - beta, phi_l - phi_u)
            J = planar_jacobian(self.pm.srl_links, a1, a2)
            _, th = self._solve(J)
            if best is None or th @ th < best[0]:
                best = (th @ th, cand)
        d = self.data
        d.qpos[self._q["srl/shoulder"]], d.qpos[self._q["srl/elbow"]] = best[1]
        d.qpos[self._q["srl/wrist"]] = 0.0
        mujoco.mj_forward(self.model, d)
        hand = self.model.body("srl/hand").id
        eqd = self.model.eq_data[self._eq]
        # weld data (checked against mujoco 4.0.1): anchor in body2 (= world) coordinates (3), relpos in
        # body1's frame (3), relquat (4), torquescale (1). The weld holds xpos1 + R1 relpos = anchor and
        # q1 * relquat = q2, so anchor = the hand's position and relquat = conj(the hand's orientation).
        q = d.xquat[hand]
        eqd[:] = 0.0
        eqd[0:3] = d.xpos[hand]
        eqd[6:10] = [q[0], -q[1], -q[2], -q[3]]
        eqd[10] = 1.0
        d.eq_active[self._eq] = 1
        return True

    @staticmethod
    def _to_anatomical(tau: np.ndarray) -> np.ndarray:
        """Parietti's (tau_1H, tau_2H, tau_3H) -> our (ankle dorsiflexion, knee flexion, hip flexion) torques.

        Parietti's worker faces -x (knee ahead of the ankle at alpha_1H = 150 deg) and his torques turn the
        distal segment counter-clockwise; mirrored to a worker facing +x: ankle +tau_1H, knee -tau_2H,
        hip +tau_3H (the crouch then needs plantarflexion, knee and hip extension, as it should).
        """
        return np.array([tau[0], -tau[1], tau[2]])

    def _solve(self, J_R, tau_r=None):
        """(tau_R, tau_H): tau_H = J_H^T (F_ext - J_R^-T tau_R); tau_R optimal if not given."""
        J_H = self.pm.J_H(self.posture)
        F = external_load(self.pm.mass_total, self.pm.d_w, self.posture[2], self.pm.g)
        if tau_r is None:
            return optimal_srl_torques(J_H, J_R, F, self.tau_max)
        return tau_r, J_H.T @ (F - np.linalg.solve(J_R.T, tau_r))

    # ------------------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if self.randomize_profile:
            self._build(profile_segments("aircraft", wall_x=float(self.np_random.uniform(0.4, 0.9)),
                                         beam_z=float(self.np_random.uniform(0.9, 1.3))))
        mujoco.mj_resetData(self.model, self.data)
        self._set_human_posture()
        self.data.qpos[self._q["srl/shoulder"]] = -np.pi / 2 - self.posture[2] + self.np_random.uniform(-0.05, 0.05)
        self.data.eq_active[self._eq] = 0
        mujoco.mj_forward(self.model, self.data)
        self.candidates = profile_candidates(self.segments, self.hip(), sum(self.pm.srl_links), self.K)
        self.contact = None
        self.J_R = None
        self._eta = None
        self._emg_unassisted = None
        self.tau_r = np.zeros(3)
        J_H = self.pm.J_H(self.posture)
        self.tau_h = J_H.T @ external_load(self.pm.mass_total, self.pm.d_w, self.posture[2], self.pm.g)
        return self._obs(), {"candidates": self.candidates.copy()}

    def _obs(self) -> np.ndarray:
        d = self.data
        q = [d.qpos[self._q[n]] for n in self._q]
        v = [d.qvel[self._v[n]] for n in self._v]
        hip = self.hip()
        chosen = np.zeros(2) if self.contact is None else self.contact - hip
        cand = np.nan_to_num(self.candidates - hip, nan=0.0)
        valid = np.isfinite(self.candidates[:, 0]).astype(float)
        return np.concatenate([q[:3], v[:3], q[3:], v[3:], [float(self.contact is not None)], chosen,
                               np.column_stack([cand, valid]).ravel()]).astype(np.float64)

    def step(self, action):
        a = checked_action(self.env_id, self.action_space, action)
        d = self.data
        if self.contact is None:
            valid = np.flatnonzero(np.isfinite(self.candidates[:, 0]))
            if valid.size:
                k = int(np.clip(np.round((a[0] + 1) / 2 * (self.K - 1)), 0, self.K - 1))
                k = int(valid[np.argmin(np.abs(valid - k))])
                if self._place_arm(self.candidates[k]):
                    self.contact = self.candidates[k].copy()
                    self.J_R = self._srl_jacobian()
        tau_r = np.clip(a[1:4], -1, 1) * self.tau_max if self.contact is not None else np.zeros(3)
        if self.contact is not None:
            self.tau_r, self.tau_h = self._solve(self.J_R, tau_r)
        # The worker holds the crouch (a stiff posture controller: the kinematic abstraction of Parietti's
        # static analysis); the SRL applies tau_R through the welded, closed chain. tau_H is the static
        # torque the worker needs given tau_R (eq. 12), at the braced configuration.
        hq = np.array([d.qpos[self._q[n]] for n in ("human/ankle", "human/knee", "human/hip")])
        hv = np.array([d.qvel[self._v[n]] for n in ("human/ankle", "human/knee", "human/hip")])
        a1, a2, beta = self.posture
        ref = np.array([a1, a2, beta - a1 - a2])
        bias = np.array([d.qfrc_bias[self._v[n]] for n in ("human/ankle", "human/knee", "human/hip")])
        hold = 2000.0 * (ref - hq) - 100.0 * hv + bias
        for n, t in zip(("human/ankle", "human/knee", "human/hip"), hold):
            d.ctrl[self._act[n]] = t
        for n, t in zip(("srl/wrist", "srl/elbow", "srl/shoulder"), self.tau_r):
            d.ctrl[self._act[n]] = t
        mujoco.mj_step(self.model, d, nstep=self.frame_skip)
        if physics_diverged(d):
            return (np.nan_to_num(self._obs()), float(DIVERGENCE_REWARD), True, False,
                    {"physics_diverged": True, "reward_diverged": DIVERGENCE_REWARD})
        full = np.zeros(len(self.emg.joint_names))
        full[self._legs] = self._to_anatomical(self.tau_h)
        act = self.emg.activations(full)
        if self._emg_unassisted is None:  # the unbraced load is the same all episode
            unassisted = self.pm.J_H(self.posture).T @ external_load(self.pm.mass_total, self.pm.d_w,
                                                                     self.posture[2], self.pm.g)
            full_u = np.zeros_like(full)
            full_u[self._legs] = self._to_anatomical(unassisted)
            self._emg_unassisted = self.emg.as_dict(EMGProxy.activations(self._emg_ref, full_u))
        terms = {
            "reward_human": -self.w["human"] * float(self.tau_h @ self.tau_h) / 1e4,
            "reward_robot": -self.w["robot"] * float(self.tau_r @ self.tau_r) / 1e4,
            "reward_emg": -self.w["emg"] * float(np.mean(act[self._leg_muscles])),
        }
        reward = sum_terms(terms)
        if self.contact is not None and self._eta is None:
            self._eta = load_bearing_efficiency(self.J_R, self.pm.J_H(self.posture))
        info = {**terms, "physics_diverged": False, "tau_h": self.tau_h.copy(), "tau_r": self.tau_r.copy(),
                "tau_h_sq": float(self.tau_h @ self.tau_h),
                "contact": None if self.contact is None else self.contact.copy(),
                "eta": self._eta, "emg": self.emg.as_dict(act), "emg_unassisted": dict(self._emg_unassisted)}
        return self._obs(), float(reward), False, False, info
