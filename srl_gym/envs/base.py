"""Base class of the srl-gym MuJoCo environments (Gymnasium v5 conventions, DESIGN.md decision 4).

Subclasses choose the scene task, the SRL action channels, the observation and the reward; the base
class builds the model in memory, scales actions in [-1, 1] to the motors, drives the human with a
strength-limited posture controller, checks the physics after every step, computes the EMG proxy
(with and without the SRL) and renders.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from srl_gym.design import DESIGN_LB, DESIGN_UB, SRLDesign
from srl_gym.emg import EMGProxy
from srl_gym.human import Human, HumanConfig, make_human
from srl_gym.models import make_scene

#: MuJoCo warnings that mean the simulation can no longer be trusted.
DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                       mujoco.mjtWarning.mjWARN_BADQVEL)
#: Reward given on the step a simulation diverges (finite, so learning code does not break).
DIVERGENCE_REWARD = -10.0


def checked_action(env_id: str, space: spaces.Box, action) -> np.ndarray:
    """The action as float64, or ValueError naming the env and the action (wrong shape, NaN, inf)."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != space.shape:
        raise ValueError(f"{env_id}: action must have shape {space.shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{env_id}: action contains NaN or inf: {a.tolist()}")
    return a


def check_env_options(env, render_mode: str | None, frame_skip: int = 1, strength: float | None = None) -> None:
    """ValueError naming the env and the value for options every env shares: ``render_mode`` (one of the env's
    ``metadata["render_modes"]``), ``frame_skip`` (>= 1) and ``strength`` of the impaired side (in (0, 1])."""
    modes = env.metadata["render_modes"]
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"{env.env_id}: render_mode {render_mode!r} is not one of {modes}")
    if int(frame_skip) < 1:
        raise ValueError(f"{env.env_id}: frame_skip must be >= 1, got {frame_skip}")
    if strength is not None and not (np.isfinite(strength) and 0.0 < strength <= 1.0):
        raise ValueError(f"{env.env_id}: strength must be in (0, 1], got {strength!r}")


def sum_terms(terms: dict[str, float]) -> float:
    """The step reward: the ``reward_*`` terms added in their order (so ``r == sum of info's terms`` exactly)."""
    total = 0.0
    for v in terms.values():
        total += v
    return float(total)


def physics_diverged(data: mujoco.MjData, reset_warnings: bool = True) -> bool:
    """MuJoCo's divergence warnings fired or the state is not finite (DESIGN.md decision 5)."""
    bad = any(data.warning[w].number > 0 for w in DIVERGENCE_WARNINGS)
    bad = bad or not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all())
    if bad and reset_warnings:
        for w in DIVERGENCE_WARNINGS:
            data.warning[w].number = 0
    return bad


def offscreen_frame(env, camera: str) -> np.ndarray | None:
    """One ``rgb_array`` / ``depth_array`` frame of ``env.model``/``env.data`` from ``camera`` (the renderer is
    created on first use and kept in ``env._renderer``); warns and returns None without a render mode."""
    if env.render_mode is None:
        gym.logger.warn(f"{env.env_id}: render() called without a render_mode")
        return None
    if env._renderer is None:
        env._renderer = mujoco.Renderer(env.model, height=env.height, width=env.width)
        if env.render_mode == "depth_array":
            env._renderer.enable_depth_rendering()
    env._renderer.update_scene(env.data, camera=camera)
    return env._renderer.render().copy()


class OffscreenRenderMixin:
    """``render()`` (rgb/depth frames from ``self.camera_name``, default ``"side"``) and ``close()`` for the envs that
    build their own model (Bracing, SitToStand, WELiBot)."""

    def render(self):
        return offscreen_frame(self, getattr(self, "camera_name", "side"))

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class SRLBaseEnv(gym.Env):
    """Common machinery; see the subclasses for the spec sheet of each task."""

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 50}
    task: str = "grasp_reach"
    env_id: str = "srl_gym/SRLBase"

    def __init__(
        self,
        design: SRLDesign | str | np.ndarray | list | None = None,
        human: Human | HumanConfig | str | None = None,
        frame_skip: int = 10,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera_name: str = "track",
        randomize_design: bool = False,
        design_in_obs: bool = False,
        human_bandwidth_hz: float = 2.0,
        human_damping_ratio: float = 1.0,
    ):
        check_env_options(self, render_mode, frame_skip)
        self.frame_skip = int(frame_skip)
        self.render_mode = render_mode
        self.width, self.height, self.camera_name = int(width), int(height), camera_name
        self.randomize_design = bool(randomize_design)
        self.design_in_obs = bool(design_in_obs)
        self.human_bandwidth = 2.0 * np.pi * float(human_bandwidth_hz)
        self.human_zeta = float(human_damping_ratio)
        self.human: Human = make_human(human)
        self._base_design = SRLDesign.coerce(design)
        self._renderer = None
        self._viewer = None
        self._build(self._base_design)
        self.emg_proxy = EMGProxy(self.human)
        self._emg_ref_proxy = EMGProxy(self.human)  # its own warm start for the unassisted torques
        self._build_reference_model()
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

    # ---------------------------------------------------------------------------------- model
    def _build(self, design: SRLDesign) -> None:
        self.scene = make_scene(design, self.human, self.task)
        self.design = design
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        m = self.model
        names = [m.joint(i).name for i in range(m.njnt)]
        self._human_joints = [n for n in names if n.startswith("human/") and n != "human/root"]
        self._human_qadr = np.array([m.joint(n).qposadr[0] for n in self._human_joints])
        self._human_vadr = np.array([m.joint(n).dofadr[0] for n in self._human_joints])
        self._human_act = np.array([m.actuator(n + "_motor").id for n in self._human_joints])
        self._human_lim = m.actuator_ctrlrange[self._human_act].copy()
        self._srl_joints = [n for n in names if n.startswith("srl/")]
        self._srl_qadr = np.array([m.joint(n).qposadr[0] for n in self._srl_joints])
        self._srl_vadr = np.array([m.joint(n).dofadr[0] for n in self._srl_joints])
        self._srl_act = np.array([m.actuator(n + "_motor").id for n in self._srl_joints])
        self._srl_peak = m.actuator_ctrlrange[self._srl_act, 1].copy()
        self._human_ref = m.key_qpos[0][self._human_qadr].copy()
        self._setup_task()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _build_reference_model(self) -> None:
        """The same human without the SRL, for the unassisted EMG reference (inverse dynamics)."""
        from srl_gym.models.scene import make_human_scene

        self._ref_model = make_human_scene(self.human, self.task)
        self._ref_data = mujoco.MjData(self._ref_model)
        rm = self._ref_model
        self._ref_qadr = np.array([rm.joint(n).qposadr[0] for n in self._human_joints])
        self._ref_vadr = np.array([rm.joint(n).dofadr[0] for n in self._human_joints])
        root = [i for i in range(rm.njnt) if rm.joint(i).name == "human/root"]
        self._ref_root = (rm.joint(root[0]).qposadr[0], rm.joint(root[0]).dofadr[0]) if root else None
        m = self.model
        self._root = (m.joint("human/root").qposadr[0], m.joint("human/root").dofadr[0]) if "human/root" in [
            m.joint(i).name for i in range(m.njnt)] else None

    def set_design(self, design: SRLDesign | str | np.ndarray | list) -> None:
        """Rebuild the model for ``design`` (takes effect at the next ``reset``; the spaces do not change)."""
        self._base_design = SRLDesign.coerce(design)
        self._build(self._base_design)

    @property
    def dt(self) -> float:
        return self.model.opt.timestep * self.frame_skip

    # ---------------------------------------------------------------------------------- to implement
    def _setup_task(self) -> None:
        """Task-specific indices after a (re)build."""

    def _reset_task(self) -> None:
        """Task-specific initial state (uses ``self.np_random``)."""

    def _apply_action(self, action: np.ndarray) -> None:
        raise NotImplementedError

    def _get_obs(self) -> np.ndarray:
        raise NotImplementedError

    def _get_rew(self, action: np.ndarray) -> tuple[float, dict[str, float]]:
        raise NotImplementedError

    def _terminated(self) -> bool:
        return False

    def _task_info(self) -> dict[str, Any]:
        return {}

    # ---------------------------------------------------------------------------------- helpers
    def _design_obs(self) -> np.ndarray:
        return ((self.design.to_vector() - DESIGN_LB) / (DESIGN_UB - DESIGN_LB)).astype(np.float64)

    def _observation_space(self, n: int) -> spaces.Box:
        n = n + (5 if self.design_in_obs else 0)
        return spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float64)

    def _srl_torques(self, a: np.ndarray) -> np.ndarray:
        """Normalised actions in [-1, 1] -> joint torques within the motors' peak torques."""
        return np.clip(a, -1.0, 1.0) * self._srl_peak

    def _human_gains(self) -> None:
        """Gains of the posture controller: a critically damped second-order response of bandwidth w."""
        self._kp = self.human_bandwidth**2
        self._kd = 2.0 * self.human_zeta * self.human_bandwidth
        self._fullM = np.zeros((self.model.nv, self.model.nv))
        self._hh = np.ix_(self._human_vadr, self._human_vadr)

    def _human_control(self, ref: np.ndarray | None = None) -> np.ndarray:
        """Posture-holding human: computed-torque PD to the reference, tau = M_hh (kp e - kd de) + bias,
        with the human block of the joint-space inertia M (the joints are coupled; a per-joint gain
        holding for frame_skip steps made the light wrist and shoulder chain oscillate), then clipped to
        the strength limits (MVC torque x strength factor per direction). ``ref`` replaces the reference
        posture ``self._human_ref`` (the scripted humans of `agents.human` track a delayed or noisy one)."""
        d = self.data
        q = d.qpos[self._human_qadr]
        qd = d.qvel[self._human_vadr]
        mujoco.mj_fullM(self.model, d, self._fullM)
        acc = self._kp * ((self._human_ref if ref is None else ref) - q) - self._kd * qd
        tau = self._fullM[self._hh] @ acc + d.qfrc_bias[self._human_vadr]
        return np.clip(tau, self._human_lim[:, 0], self._human_lim[:, 1])

    def _emg(self) -> tuple[np.ndarray, np.ndarray]:
        """EMG proxy from the human's actual actuator torques, and from the torques the same motion
        needs without the SRL (inverse dynamics of the human-only model)."""
        d = self.data
        tau = d.actuator_force[self._human_act]
        a = self.emg_proxy.activations(tau)
        rd = self._ref_data
        rd.qpos[self._ref_qadr] = d.qpos[self._human_qadr]
        rd.qvel[self._ref_vadr] = d.qvel[self._human_vadr]
        rd.qacc[self._ref_vadr] = d.qacc[self._human_vadr]
        if self._root is not None and self._ref_root is not None:
            qa, va = self._root
            rqa, rva = self._ref_root
            rd.qpos[rqa : rqa + 7] = d.qpos[qa : qa + 7]
            rd.qvel[rva : rva + 6] = d.qvel[va : va + 6]
            rd.qacc[rva : rva + 6] = d.qacc[va : va + 6]
        mujoco.mj_inverse(self._ref_model, rd)
        passive = rd.qfrc_passive[self._ref_vadr]
        tau_ref = np.clip(rd.qfrc_inverse[self._ref_vadr] - passive, self._human_lim[:, 0], self._human_lim[:, 1])
        a_ref = self._emg_ref_proxy.activations(tau_ref)
        return a, a_ref

    # ---------------------------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if self.randomize_design:
            x = self.np_random.uniform(DESIGN_LB, DESIGN_UB)
            self._build(SRLDesign.from_vector(x))
        mujoco.mj_resetDataKeyframe(self.model, self.data, 0)
        self._reset_task()
        self._human_gains()
        mujoco.mj_forward(self.model, self.data)
        self.emg_proxy._lam[:] = 0.0
        self._emg_ref_proxy._lam[:] = 0.0
        obs = self._get_obs()
        if self.render_mode == "human":
            self.render()
        return obs, {"design": self.design.to_vector(), **self._task_info()}

    def step(self, action, human_torque: np.ndarray | None = None):
        """Gymnasium step. ``human_torque`` (one torque per joint of ``self._human_joints`` [N m], already within
        the strength limits) replaces the built-in posture controller for this step: the human agent of
        `srl_gym.multiagent` drives the same env this way."""
        a = checked_action(self.env_id, self.action_space, action)
        d = self.data
        d.ctrl[self._human_act] = self._human_control() if human_torque is None else human_torque
        self._apply_action(a)
        mujoco.mj_step(self.model, d, nstep=self.frame_skip)
        if physics_diverged(d):
            obs = np.nan_to_num(self._get_obs(), nan=0.0, posinf=0.0, neginf=0.0)
            info = {"physics_diverged": True, "reward_diverged": DIVERGENCE_REWARD}
            return obs, float(DIVERGENCE_REWARD), True, False, info
        reward, terms = self._get_rew(a)
        emg, emg_ref = self._emg()
        info = {
            **terms,
            "physics_diverged": False,
            "emg": self.emg_proxy.as_dict(emg),
            "emg_unassisted": self.emg_proxy.as_dict(emg_ref),
            **self._task_info(),
        }
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), float(reward), bool(self._terminated()), False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(f"{self.env_id}: render() called without a render_mode")
            return None
        if self.render_mode == "human":
            if self._viewer is None:
                if not os.environ.get("DISPLAY") and os.environ.get("MUJOCO_GL", "") in ("egl", "osmesa"):
                    raise RuntimeError(f"{self.env_id}: render_mode='human' needs a display; use 'rgb_array'")
                from mujoco import viewer as mj_viewer

                self._viewer = mj_viewer.launch_passive(self.model, self.data)
            self._viewer.sync()
            return None
        return offscreen_frame(self, self.camera_name)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
