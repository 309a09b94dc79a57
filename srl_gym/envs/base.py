"""The one base class of every srl-gym MuJoCo env (Gymnasium ``MujocoEnv``'s role, DESIGN.md decisions 4, 5, 10-12).

A task env builds its scene (a :class:`~srl_gym.envs.physics.Physics` object: model, data and named accessors) and
says what the SRL's action channels are; the base class

- checks the options every env shares (``render_mode``, ``frame_skip``, ``width``/``height``, ``action_mode``, finite
  kwargs) with one-line errors naming the value and the allowed range,
- turns actions in [-1, 1] into motor commands in the chosen action mode (:mod:`srl_gym.envs.actuation`: ``torque``,
  ``joint_pd``, ``ee_delta``), always within the motors' peak torques,
- steps the physics ``frame_skip`` times and treats a diverged simulation as an outcome (``info["physics_diverged"]``,
  a finite penalty, termination; ``mjWARN_BADCTRL`` counts as divergence too),
- owns the EMG pair (:class:`EMGPair`: the proxy of the human with the device, the unassisted reference computed from
  the unassisted torques of the physics) with a public ``reset``,
- assembles ``info`` (every ``reward_*`` term from ``_get_rew``, the EMG proxy, the task's ``_get_info``),
- renders (``rgb_array``/``depth_array`` offscreen, ``human`` in MuJoCo's passive viewer) and seeds.

Task envs implement ``_reset_task``, ``_control`` (the human's torques and any task channel), ``_get_obs``,
``_get_rew`` -> ``(reward, terms)``, ``_get_info``, ``_terminated`` and ``episode_metrics``.
"""

from __future__ import annotations

import math
import numbers
import os
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from srl_gym.emg import EMG_MODELS, EMGProxy
from srl_gym.human import Human

#: MuJoCo warnings that mean the simulation can no longer be trusted (a NaN/inf control, too).
DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                       mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL)
#: Reward given on the step a simulation diverges (finite, so learning code does not break).
DIVERGENCE_REWARD = -10.0
#: How the unassisted EMG reference is delivered (issue 17's speed item: computed only when requested):
#: "episode" = each step's ``info["unassisted_state"]`` records what the reference needs (the human's joint
#: positions, velocities, accelerations and, where the env's reference uses them, its measured ground reactions); the
#: unassisted torques and their activations are computed from those records in ``episode_metrics`` (batched at the
#: episode's end); "torque" = the unassisted torques every step (``info["tau_unassisted"]``), their activations in
#: ``episode_metrics``; "step" = also the activations in every ``info["emg_unassisted"]`` (one more EMG solve per
#: step). The three give the same ``episode_metrics``.
UNASSISTED_EMG = ("episode", "torque", "step")


def checked_action(env_id: str, space: spaces.Box, action) -> np.ndarray:
    """The action as float64, or ValueError naming the env and the action (wrong shape, NaN, inf)."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != space.shape:
        raise ValueError(f"{env_id}: action must have shape {space.shape}, got {a.shape}")
    if not math.isfinite(a.dot(a)) and not np.isfinite(a).all():  # a finite sum of squares means finite entries
        raise ValueError(f"{env_id}: action contains NaN or inf: {a.tolist()}")
    return a


def checked_actions(env_id: str, space: spaces.Box, n: int, actions) -> np.ndarray:
    """The actions of ``n`` copies, (n,) + the space's shape, as float64 (one conversion and one finiteness test for
    the batch), or ValueError naming the env, the shape, or the copies whose actions hold NaN or inf."""
    A = np.asarray(actions, dtype=np.float64)
    if A.shape != (n,) + space.shape:
        raise ValueError(f"{env_id}: actions must have shape {(n,) + space.shape}, got {A.shape}")
    flat = A.reshape(-1)
    if not math.isfinite(flat.dot(flat)) and not np.isfinite(A).all():
        bad = np.flatnonzero(~np.isfinite(A.reshape(n, -1)).all(axis=1)).tolist()
        raise ValueError(f"{env_id}: copies {bad}: action contains NaN or inf: {A[bad].tolist()}")
    return A


def check_number(env_id: str, name: str, value, low: float = -np.inf, high: float = np.inf, *,
                 integer: bool = False, low_open: bool = False) -> float | int:
    """``value`` as a float (or int with ``integer=True``), or ValueError naming the env, the option, the value and
    the allowed range: finite, within [low, high] (``low_open``: (low, high]), integral where asked."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if ok and integer:
        ok = float(value).is_integer()
    if ok:
        v = float(value)
        ok = np.isfinite(v) and (v > low if low_open else v >= low) and v <= high
    if not ok:
        lo = "(" if low_open else "["
        kind = "an integer" if integer else "a finite number"
        raise ValueError(f"{env_id}: {name} must be in {lo}{low:g}, {high:g}] ({kind}), got {value!r}")
    return int(value) if integer else float(value)


def check_env_options(env, render_mode: str | None, frame_skip: int = 1, strength: float | None = None) -> None:
    """ValueError naming the env and the value for options every env shares: ``render_mode`` (one of the env's
    ``metadata["render_modes"]``), ``frame_skip`` (an integer >= 1) and ``strength`` of the impaired side (in
    (0, 1])."""
    modes = env.metadata["render_modes"]
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"{env.env_id}: render_mode {render_mode!r} is not one of {modes}")
    check_number(env.env_id, "frame_skip", frame_skip, 1, 1000, integer=True)
    if strength is not None:
        check_number(env.env_id, "strength", strength, 0.0, 1.0, low_open=True)


def sum_terms(terms: dict[str, float]) -> float:
    """The step reward: the ``reward_*`` terms added in their order (so ``r == sum of info's terms`` exactly)."""
    total = 0.0
    for v in terms.values():
        total += v
    return float(total)


def physics_diverged(data: mujoco.MjData, reset_warnings: bool = True, counts: np.ndarray | None = None) -> bool:
    """MuJoCo's divergence warnings fired or the state is not finite (DESIGN.md decision 5); ``counts`` =
    ``data.warning.number`` read once (a live view, as `Physics.warning_counts` keeps it)."""
    number = data.warning.number if counts is None else counts
    qpos, qvel = data.qpos, data.qvel
    bad = any(number[_WARN_SPAN].tolist()) or not math.isfinite(qpos.dot(qpos) + qvel.dot(qvel))
    if bad and reset_warnings:
        for i in _WARN_IDX:
            number[i] = 0
    return bad


_WARN_IDX = tuple(int(x) for x in DIVERGENCE_WARNINGS)
#: the counters read per step: the watched warnings' index range when it holds no other warning (mujoco 4: BADQPOS,
#: BADQVEL, BADQACC, BADCTRL = 3..6), else their indices
_WARN_SPAN = (slice(min(_WARN_IDX), max(_WARN_IDX) + 1) if max(_WARN_IDX) - min(_WARN_IDX) + 1 == len(set(_WARN_IDX))
              else list(_WARN_IDX))


def check_reset_options(env_id: str, options: dict | None, allowed: tuple[str, ...]) -> dict:
    """``options`` as a dict, or ValueError naming an unknown key and the keys this env accepts."""
    options = dict(options or {})
    unknown = [k for k in options if k not in allowed]
    if unknown:
        raise ValueError(f"{env_id}: unknown reset option(s) {unknown}; this env accepts {list(allowed) or 'none'}")
    return options


class EMGPair:
    """The EMG proxy of one human on one set of joints, with the device and unassisted (DESIGN.md decision 12).

    ``joints`` are names of ``human.joints`` (the joints whose torques the env knows); ``muscles`` the muscle groups
    the env reports (default: every group acting on those joints). ``model`` picks the proxy
    (`srl_gym.emg.make_emg_proxy`): ``"torque_share"`` (fixed shares of each joint's MVC, `srl_gym.emg.EMGProxy`) or
    ``"musculoskeletal"`` (static optimisation over MyoSuite's MyoLeg / MyoArm geometry,
    `srl_gym.musculoskeletal`; needs the joint angles, ``q=``, and uses the velocities; the env's muscles it does
    not model are left out, its reserve torque is ``last_reserve``). Both proxies solve the same restricted static
    optimisation; each keeps its own warm start, and :meth:`reset` clears both (an env calls it at every reset, so a
    reseeded episode repeats bit for bit).
    """

    def __init__(self, human: Human, joints: tuple[str, ...], muscles: tuple[str, ...] | None = None,
                 model: str = "torque_share"):
        self.model = model
        self.joints = tuple(joints)
        self.last_reserve = None
        if model == "musculoskeletal":
            from srl_gym.musculoskeletal import MusculoskeletalProxy

            self.assisted = MusculoskeletalProxy(human, self.joints)
            self.unassisted = self.assisted.twin()
            names = self.assisted.muscle_names
            self.muscles = tuple(m for m in (muscles if muscles is not None else names) if m in names)
            if not self.muscles:
                raise ValueError(f"emg_model='musculoskeletal' models none of the muscles {list(muscles)}")
            self._mus = np.array([names.index(m) for m in self.muscles])
            return
        self.assisted = EMGProxy(human, joints=joints)
        self.unassisted = EMGProxy(human, joints=joints)
        p = self.assisted
        self._cols = np.array([p.joint_names.index(j) for j in joints], dtype=np.int64)
        self.muscles = tuple(muscles) if muscles is not None else tuple(
            m for m, col in zip(p.muscle_names, p.M.T) if (col[self._cols] != 0).any())
        self._mus = np.array([p.index(m) for m in self.muscles], dtype=np.int64)
        self._full = np.zeros(len(p.joint_names))  # the proxy's joint vector (the env's joints at _cols, others 0)

    @property
    def needs_posture(self) -> bool:
        """The proxy needs the joint angles (and uses the velocities) with the torques."""
        return self.model == "musculoskeletal"

    def reset(self) -> None:
        self.assisted.reset()
        self.unassisted.reset()

    def activations(self, tau: np.ndarray, q: np.ndarray | None = None, qd: np.ndarray | None = None) -> np.ndarray:
        """Activations of ``muscles`` for the human's torques ``tau`` on ``joints`` [N m] (warm-started); ``q``,
        ``qd`` [rad, rad/s] of the same joints for the musculoskeletal model."""
        if self.model == "musculoskeletal":
            a, self.last_reserve = self.assisted.step_activations(tau, q, qd)
            return a[self._mus]
        return self.assisted.step_selected(tau, self._cols, self._full, self._mus)

    def unassisted_activations(self, tau: np.ndarray, q: np.ndarray | None = None,
                               qd: np.ndarray | None = None) -> np.ndarray:
        """The same for the unassisted torques (its own warm start)."""
        if self.model == "musculoskeletal":
            return self.unassisted.step_activations(tau, q, qd)[0][self._mus]
        return self.unassisted.step_selected(tau, self._cols, self._full, self._mus)

    def batch(self, T: np.ndarray, Q: np.ndarray | None = None, QD: np.ndarray | None = None) -> np.ndarray:
        """Activations (n, muscles) of a torque series (n, joints) in one batched solve (no warm start); the
        musculoskeletal model needs the angle series ``Q`` (and uses ``QD``)."""
        T = np.asarray(T, float).reshape(-1, len(self.joints))
        if self.model == "musculoskeletal":
            if Q is None:
                raise ValueError("the musculoskeletal EMG model needs the joint angles of the series")
            Q = np.asarray(Q, float).reshape(T.shape)
            QD = None if QD is None else np.asarray(QD, float).reshape(T.shape)
            return self.unassisted.twin().activations(T, Q, QD)[0][:, self._mus]
        full = np.zeros((len(T), len(self._full)))
        full[:, self._cols] = T
        return self.assisted.activations(full)[:, self._mus]

    def as_dict(self, a: np.ndarray) -> dict[str, float]:
        return dict(zip(self.muscles, a.tolist()))


#: below this mean unassisted activation (0.5 % of MVC) a % change is not reported (None): a muscle the motion hardly
#: needs without the device would show thousands of % for a tiny absolute change
MIN_REFERENCE_ACTIVATION = 0.005


def percent_change(value: float, reference: float) -> float | None:
    """100 (value - reference) / reference, or None when the reference activation is below
    ``MIN_REFERENCE_ACTIVATION``."""
    return 100.0 * (value - reference) / reference if reference >= MIN_REFERENCE_ACTIVATION else None


def emg_episode_summary(pair: EMGPair, infos: list[dict], env: SRLEnv | None = None) -> dict:
    """EMG-proxy means of an episode from its per-step ``info`` dicts: ``emg_mean`` (with the device),
    ``emg_unassisted_mean`` (the activations of the episode's ``tau_unassisted`` series, one batched solve; computed
    first from the steps' ``unassisted_state`` records by ``env.unassisted_torque`` where the env recorded those) and
    ``emg_change_pct`` = 100 (with - unassisted) / unassisted per muscle ("% vs unassisted", DESIGN.md decision 12; None
    where the unassisted mean is below ``MIN_REFERENCE_ACTIVATION``)."""
    rows = [i for i in infos if "emg" in i]
    if not rows:
        return {}
    names = list(rows[0]["emg"])
    A = np.array([[i["emg"][k] for k in names] for i in rows])
    if "emg_unassisted" in rows[0]:
        U = np.array([[i["emg_unassisted"][k] for k in names] for i in rows])
    else:
        if "tau_unassisted" in rows[0]:
            T = np.array([i["tau_unassisted"] for i in rows])
        elif env is not None and "unassisted_state" in rows[0]:
            T = np.array([env.unassisted_torque(i["unassisted_state"]) for i in rows])
        else:
            raise ValueError("emg_episode_summary: the infos carry neither tau_unassisted nor unassisted_state "
                             "(pass the env that recorded them)")
        Q = QD = None
        if pair.needs_posture:
            Q = np.array([i["emg_q"] for i in rows])
            QD = np.array([i["emg_qd"] for i in rows])
        U = pair.batch(T, Q, QD)
        U = U[:, [pair.muscles.index(k) for k in names]]
    a, u = A.mean(axis=0), U.mean(axis=0)
    return {"emg_mean": dict(zip(names, a.tolist())), "emg_unassisted_mean": dict(zip(names, u.tolist())),
            "emg_change_pct": dict(zip(names, map(percent_change, a.tolist(), u.tolist()))), "emg_steps": len(rows),
            "emg_series": A, "emg_unassisted_series": U}


def init_kwargs(cls) -> dict[str, Any]:
    """Keyword arguments ``cls(...)`` accepts and their defaults: its ``__init__``'s, and its bases' while an
    ``__init__`` passes ``**kwargs`` on (HandoverEnv to GraspReachEnv)."""
    import inspect

    out: dict[str, Any] = {}
    for c in cls.__mro__:
        init = c.__dict__.get("__init__")
        if init is None or c is object:
            continue
        params = inspect.signature(init).parameters
        for name, p in params.items():
            if name != "self" and p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL):
                out.setdefault(name, p.default)
        if not any(p.kind == p.VAR_KEYWORD for p in params.values()):
            break
    return out


class SRLEnv(gym.Env):
    """Common machinery of every srl-gym env; see the subclasses for their spec sheets.

    Subclasses call :meth:`_setup` from their ``__init__`` once their physics is built, with the SRL's actuation
    (or None for an env without a device, e.g. ``with_srl=False``) and the observation size.
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 100}
    env_id: str = "srl_gym/SRLEnv"
    #: action modes this env supports (DESIGN.md decision 11)
    ACTION_MODES: tuple[str, ...] = ("torque", "joint_pd", "ee_delta")
    #: kwargs giving the same human without the device (the "vs no device" comparison of `srl_gym.evaluate`)
    NO_DEVICE_KWARGS: dict = {}
    #: keys ``reset(options=...)`` accepts
    RESET_OPTIONS: tuple[str, ...] = ()
    #: the env's joints have counterparts in MyoLeg / MyoArm (``emg_model="musculoskeletal"`` is available)
    MUSCULOSKELETAL: bool = False
    #: labels of ``info["tau_h"]`` for plots
    TAU_H_LABELS: tuple[str, ...] | None = None

    physics: Any
    emg: EMGPair | None = None

    def __new__(cls, *args, **kwargs):
        """An unknown keyword argument is a TypeError naming the nearest accepted one (``profle=`` -> ``profile``)
        before anything is built (Python's own message gives no hint)."""
        accepted = list(init_kwargs(cls))
        unknown = [k for k in kwargs if k not in accepted]
        if unknown:
            import difflib

            hints = [f"{k!r} (did you mean {m[0]!r}?)" if (m := difflib.get_close_matches(k, accepted, n=1))
                     else repr(k) for k in unknown]
            raise TypeError(f"{cls.env_id}: unknown keyword argument(s) {', '.join(hints)}; this env takes "
                            f"{', '.join(sorted(accepted))}")
        return super().__new__(cls)

    # ------------------------------------------------------------------------------ construction
    def _check_common(self, *, render_mode: str | None, frame_skip: int, width: int = 480, height: int = 480,
                      camera_name: str | None = None, action_mode: str = "torque",
                      unassisted_emg: str = "episode", strength: float | None = None,
                      emg_model: str = "torque_share") -> None:
        """Validate and store the options every env shares (before anything is built)."""
        check_env_options(self, render_mode, frame_skip, strength)
        check_number(self.env_id, "width", width, 16, 8192, integer=True)
        check_number(self.env_id, "height", height, 16, 8192, integer=True)
        if action_mode not in self.ACTION_MODES:
            raise ValueError(f"{self.env_id}: action_mode must be one of {list(self.ACTION_MODES)}, "
                             f"got {action_mode!r}")
        if unassisted_emg not in UNASSISTED_EMG:
            raise ValueError(f"{self.env_id}: unassisted_emg must be one of {list(UNASSISTED_EMG)}, "
                             f"got {unassisted_emg!r}")
        self.render_mode = render_mode
        self.frame_skip = int(frame_skip)
        self.width, self.height = int(width), int(height)
        if camera_name is not None:
            self.camera_name = camera_name
        self.action_mode = action_mode
        self.unassisted_emg = unassisted_emg
        if emg_model not in EMG_MODELS:
            raise ValueError(f"{self.env_id}: emg_model must be one of {list(EMG_MODELS)}, got {emg_model!r}")
        if emg_model != "torque_share" and not self.MUSCULOSKELETAL:
            raise ValueError(f"{self.env_id}: emg_model='musculoskeletal' is not available for this env; use "
                             f"emg_model='torque_share' (the musculoskeletal model serves SitToStand, GaitFollow and "
                             f"WELiBotAssist, whose joints MyoLeg / MyoArm cover)")
        self.emg_model = emg_model
        self._renderer = None
        self._viewer = None

    def _setup(self, obs_size: int, n_actions: int) -> None:
        """Spaces and render rate once the physics exists (spaces are the same for every design)."""
        self._dt = float(self.physics.model.opt.timestep) * self.frame_skip
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n_actions,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(obs_size,), dtype=np.float64)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}
        self._obs_buf = np.zeros(obs_size)  # for envs that fill their observation in place

    @property
    def model(self) -> mujoco.MjModel:
        return self.physics.model

    @property
    def data(self) -> mujoco.MjData:
        return self.physics.data

    @property
    def dt(self) -> float:
        """Seconds per env step (``frame_skip`` physics steps)."""
        dt = self.__dict__.get("_dt")
        return dt if dt is not None else float(self.physics.model.opt.timestep) * self.frame_skip

    @property
    def gravity(self) -> float:
        """|g| of the model [m/s^2] (every weight the envs compute uses it)."""
        return self.physics.gravity

    # ------------------------------------------------------------------------------ to implement
    def _reset_task(self, options: dict) -> dict:
        """Task-specific initial state (uses ``self.np_random``); returns the reset info."""
        return {}

    def _control(self, a: np.ndarray, **step_kwargs) -> None:
        """Set every control of this step (the human's torques, the SRL through ``self.actuation``, task channels)."""
        raise NotImplementedError

    def _get_obs(self) -> np.ndarray:
        raise NotImplementedError

    def _get_rew(self, a: np.ndarray) -> tuple[float, dict[str, float]]:
        raise NotImplementedError

    def _get_info(self) -> dict[str, Any]:
        """Task entries of ``info`` (also the reset info)."""
        return {}

    def _emg_info(self) -> dict[str, Any]:
        """The EMG entries of a step's ``info``: ``emg`` (with the device) and, by ``unassisted_emg``, the record
        ``unassisted_state`` ("episode") or ``tau_unassisted`` ("torque", "step") and ``emg_unassisted`` ("step")."""
        out = {"emg": self.emg.as_dict(self._act)}
        posture = ()
        if self.emg.needs_posture:  # the musculoskeletal proxy: the angles it was evaluated at, and its reserve
            out["emg_q"], out["emg_qd"] = self._emg_q, self._emg_qd
            out["emg_reserve"] = dict(zip(self.emg.joints, self.emg.last_reserve.tolist()))
            posture = (self._emg_q, self._emg_qd)
        if self.unassisted_emg == "episode":
            out["unassisted_state"] = self.unassisted_state()
            return out
        tau_u = self.unassisted_torque()
        out["tau_unassisted"] = tau_u
        if self.unassisted_emg == "step":
            out["emg_unassisted"] = self.emg.as_dict(self.emg.unassisted_activations(tau_u, *posture))
        return out

    def unassisted_state(self) -> np.ndarray:
        """What :meth:`unassisted_torque` needs of this step, as one flat array (``info["unassisted_state"]``)."""
        raise NotImplementedError

    def unassisted_torque(self, state: np.ndarray | None = None) -> np.ndarray:
        """The torques the same human would need for the same motion without the device, on the EMG pair's joints
        [N m] (DESIGN.md decision 12): of this step, or of a step recorded by :meth:`unassisted_state`."""
        raise NotImplementedError

    def _terminated(self) -> bool:
        return False

    def _after_step(self) -> None:
        """Task bookkeeping after the physics step, before reward and observation (counters, filters)."""

    def _effort_torque(self) -> np.ndarray:
        """The human's torques on the EMG pair's joints this step [N m]; their activations (``self._act``) are
        computed before ``_get_rew`` (by the vector env in one batch for all copies)."""
        raise NotImplementedError

    def _solve_emg(self) -> None:
        """This step's activations ``self._act`` of the human's effort torques (with the posture for the
        musculoskeletal model); the vector env batches the torque-share solve over its copies instead."""
        if self.emg.needs_posture:
            self._emg_q, self._emg_qd = self._effort_posture()
            self._act = self.emg.activations(self._effort_torque(), self._emg_q, self._emg_qd)
        else:
            self._act = self.emg.activations(self._effort_torque())

    def _effort_posture(self) -> tuple[np.ndarray, np.ndarray]:
        """The angles [rad] and velocities [rad/s] of the EMG pair's joints (anatomical signs), for
        ``emg_model="musculoskeletal"``; envs whose joints the model covers implement it."""
        raise ValueError(f"{self.env_id}: emg_model='musculoskeletal' is not available for this env; use "
                         f"emg_model='torque_share'")

    def episode_metrics(self, infos: list[dict]) -> dict:
        """End-of-episode metrics from the episode's per-step ``info`` dicts (what `srl_gym.evaluate` reports)."""
        out = {}
        last = infos[-1] if infos else {}
        if "is_success" in last:
            out["is_success"] = bool(last["is_success"])
        if self.emg is not None:
            out.update(emg_episode_summary(self.emg, infos, self))
        return out

    # ------------------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = check_reset_options(self.env_id, options, self.RESET_OPTIONS)
        info = self._reset_task(options)
        if self.emg is not None:
            self.emg.reset()
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), info

    def step(self, action, **step_kwargs):
        """Gymnasium step. Task envs document extra keyword arguments (e.g. ``human_torque=`` of the envs the
        multi-agent human drives)."""
        a = checked_action(self.env_id, self.action_space, action)
        self._control(a, **step_kwargs)
        d = self.physics.data
        mujoco.mj_step(self.physics.model, d, nstep=self.frame_skip)
        if physics_diverged(d, counts=self.physics.warning_counts):
            obs = np.nan_to_num(self._get_obs(), nan=0.0, posinf=0.0, neginf=0.0)
            return obs, DIVERGENCE_REWARD, True, False, {"physics_diverged": True,
                                                         "reward_diverged": DIVERGENCE_REWARD}
        self._after_step()
        if self.emg is not None:
            self._solve_emg()
        reward, terms = self._get_rew(a)
        info = terms
        info["physics_diverged"] = False
        info.update(self._get_info())
        info.update(self._emg_info())
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), reward, self._terminated(), False, info

    # ------------------------------------------------------------------------------ rendering
    camera_name: str = "side"

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(f"{self.env_id}: render() called without a render_mode")
            return None
        if self.render_mode == "human":
            if self._viewer is None:
                if not os.environ.get("DISPLAY") and os.environ.get("MUJOCO_GL", "") in ("egl", "osmesa"):
                    raise RuntimeError(f"{self.env_id}: render_mode='human' needs a display (DISPLAY is not set); "
                                       f"use render_mode='rgb_array' for offscreen frames")
                from mujoco import viewer as mj_viewer

                self._viewer = mj_viewer.launch_passive(self.model, self.data)
            self._viewer.sync()
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, height=self.height, width=self.width)
            if self.render_mode == "depth_array":
                self._renderer.enable_depth_rendering()
        self._renderer.update_scene(self.data, camera=self.camera_name)
        return self._renderer.render().copy()

    def _drop_renderer(self) -> None:
        """Close the renderer and viewer (after a model rebuild they would show the old model)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def close(self):
        self._drop_renderer()
