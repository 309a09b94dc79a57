"""Design-conditioned envs: the normalised design in the observation, optionally a new design at every reset.

``srl_gym/DesignConditioned-v0`` wraps any srl-gym task id::

    env = gym.make("srl_gym/DesignConditioned-v0", env_id="srl_gym/SitToStand-v0", randomize_design=True)
    obs, info = env.reset(seed=0)            # a uniform random design inside Huo eq. (3)'s bounds
    obs, info = env.reset(options={"design": "huo2025_optimal"})   # a given design for this episode

The observation is the task's observation followed by (l1, l2, l3, l4, c) mapped to [0, 1] by the bounds
``DESIGN_LB``/``DESIGN_UB``. One policy trained on this env over randomised designs can then be evaluated on
any design (the bi-level design loop's *design-conditioned* inner mode). With a fixed design and
``randomize_design=False`` the episodes are exactly those of the wrapped task env with the same seed.

A new design is installed with the env's ``set_design`` hook when it has one (`SRLBaseEnv`: rebuilds the
MuJoCo model in place); otherwise the task env is created again with ``design=`` (e.g. SitToStand-v0, whose
constructor builds its model). Designs are drawn from the wrapper's own generator, seeded by ``reset(seed=...)``,
so the same seed gives the same sequence of designs and episodes. A random design the task env cannot build
(it raises ``ValueError``) is redrawn (rejection sampling; the designs the policy trains on are those the task
accepts).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from srl_gym.design import DESIGN_LB, DESIGN_UB, SRLDesign
from srl_gym.errors import ConfigError, SRLGymError

WRAPPER_ID = "srl_gym/DesignConditioned-v0"
MAX_DRAWS = 100  # random designs tried per reset before giving up


def normalized_design(design: SRLDesign) -> np.ndarray:
    """(l1, l2, l3, l4, c) mapped to [0, 1] by the bounds of Huo eq. (3)."""
    return (design.to_vector() - DESIGN_LB) / (DESIGN_UB - DESIGN_LB)


class _RegisteredWrapper(gym.Wrapper):
    """A wrapper registered as an env id of its own: ``gym.make`` records the spec on ``env.unwrapped``, so the wrapper
    is its own ``unwrapped`` and keeps that spec (``_spec``, None until set: the wrapped env's spec)."""

    _spec = None

    @property
    def unwrapped(self):
        return self

    @property
    def spec(self):
        return self._spec if self._spec is not None else self.env.spec

    @spec.setter
    def spec(self, value):
        self._spec = value


class DesignConditioned(_RegisteredWrapper):
    """Appends the normalised design to the observation; samples a design per reset if ``randomize_design``."""

    def __init__(self, env_id: str, design=None, randomize_design: bool = False, **env_kwargs):
        if env_id == WRAPPER_ID:
            raise ConfigError(f"{WRAPPER_ID} cannot wrap itself; pass a task id such as srl_gym/GraspReach-v0")
        if env_id not in gym.registry:
            ours = sorted(k for k in gym.registry if k.startswith("srl_gym/") and k != WRAPPER_ID)
            raise ConfigError(f"{WRAPPER_ID}: unknown env_id {env_id!r} (srl-gym ids: {', '.join(ours)})")
        for key in ("randomize_design", "design_in_obs"):
            if key in env_kwargs:
                raise ConfigError(f"{WRAPPER_ID}: {key} is handled by the wrapper; do not pass it to {env_id}")
        self._spec = None
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self.randomize_design = bool(randomize_design)
        self.design = SRLDesign.coerce(design)
        super().__init__(gym.make(env_id, design=self.design.to_vector().tolist(), **self.env_kwargs))
        inner = self.env.observation_space
        if not isinstance(inner, spaces.Box) or len(inner.shape) != 1:
            raise ConfigError(f"{WRAPPER_ID}: {env_id} needs a flat Box observation, got {inner}")
        self.observation_space = spaces.Box(np.concatenate([inner.low, np.zeros(5)]),
                                            np.concatenate([inner.high, np.ones(5)]), dtype=np.float64)
        # the wrapper's own space object: it stays the same (and keeps its seed) when the task env is re-created
        self.action_space = self.env.action_space
        self._design_obs = normalized_design(self.design)
        self._rng = np.random.default_rng()
        self.spec_max_steps = None if self.env.spec is None else self.env.spec.max_episode_steps

    # ``gym.make`` records the spec on ``env.unwrapped``: this wrapper is the registered env of its id, so it is its
    # own ``unwrapped`` (_RegisteredWrapper; the task env keeps its spec; reach it with ``.env``). ``dt`` and
    # ``design`` are the task's.

    @property
    def _np_random(self):  # the task env's generator (Gymnasium's checker reads it from ``unwrapped``)
        return self.task_env._np_random

    @property
    def dt(self) -> float:
        return self.env.unwrapped.dt

    @property
    def task_env(self):
        """The wrapped task env (its unwrapped instance)."""
        return self.env.unwrapped

    def set_design(self, design) -> None:
        """Install ``design`` (SRLDesign, preset or 5-vector) for the next episodes."""
        design = SRLDesign.coerce(design)
        hook = getattr(self.task_env, "set_design", None)
        if hook is not None:
            hook(design)
        else:  # build the new task env first: a design it rejects leaves the current one in place
            new = gym.make(self.env_id, design=design.to_vector().tolist(), **self.env_kwargs)
            self.env.close()
            self.env = new
        self.design = design
        self._design_obs = normalized_design(design)

    def _obs(self, obs) -> np.ndarray:
        return np.concatenate([np.asarray(obs, dtype=np.float64), self._design_obs])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        options = dict(options or {})
        if "design" in options:
            self.set_design(options.pop("design"))
        elif self.randomize_design:
            rebuilt = getattr(self.task_env, "set_design", None) is None
            self._draw_design()
            if rebuilt and seed is None:  # a new env has a fresh generator: seed it from ours
                seed = int(self._rng.integers(2**31 - 1))
        obs, info = self.env.reset(seed=seed, options=options or None)
        info = {**info, "design": self.design.to_vector()}
        return self._obs(obs), info

    def _draw_design(self) -> None:
        """A uniform random design the task env accepts: designs it cannot build (e.g. a leg that cannot reach the
        floor raises ``ValueError``) are redrawn, at most ``MAX_DRAWS`` times."""
        errors = []
        for _ in range(MAX_DRAWS):
            x = self._rng.uniform(DESIGN_LB, DESIGN_UB)
            try:
                self.set_design(SRLDesign.from_vector(x))
                return
            except (ValueError, SRLGymError) as exc:
                errors.append(str(exc))
        raise ConfigError(f"{WRAPPER_ID}: {self.env_id} rejected {MAX_DRAWS} random designs in a row (last: "
                          f"{errors[-1]}); randomise a narrower design range or fix the task")

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        return self._obs(obs), r, term, trunc, info

    def episode_metrics(self, infos: list[dict]) -> dict:
        """The task env's end-of-episode metrics (`srl_gym.envs.base.SRLEnv.episode_metrics`)."""
        hook = getattr(self.task_env, "episode_metrics", None)
        return hook(infos) if callable(hook) else {}


def make_design_conditioned(env_id: str = "srl_gym/GraspReach-v0", **kwargs) -> DesignConditioned:
    """Entry point of ``srl_gym/DesignConditioned-v0`` (episode limits come from the wrapped id)."""
    return DesignConditioned(env_id, **kwargs)


RESIDUAL_ID = "srl_gym/Residual-v0"


class Residual(_RegisteredWrapper):
    """Residual learning over the scripted controller (issue #15): the env receives
    ``clip(a_scripted + scale * a, -1, 1)``, where ``a_scripted`` is the id's scripted controller's action
    (`srl_gym.policy.scripted_controller`) and ``a`` in [-1, 1] the learned correction. With ``a = 0`` every episode is
    the scripted controller's, exactly.

    ``base_in_obs`` (default True) appends ``a_scripted`` to the observation, so the policy sees what it corrects.
    ``info`` gains ``action_scripted`` and ``action_applied``. The controller follows the wrapped task env: a task env
    the inner wrapper re-creates (`DesignConditioned` on an env without ``set_design``) gets a new controller.
    """

    def __init__(self, env: gym.Env, scale: float = 0.2, base_in_obs: bool = True):
        super().__init__(env)
        if not (isinstance(scale, (int, float)) and np.isfinite(scale) and 0.0 < scale <= 2.0):
            raise ConfigError(f"{RESIDUAL_ID}: scale must be in (0, 2], got {scale!r}")
        space = env.action_space
        if not isinstance(space, spaces.Box) or not (np.all(space.low == -1) and np.all(space.high == 1)):
            raise ConfigError(f"{RESIDUAL_ID}: needs a Box(-1, 1) action space, got {space}")
        self.scale, self.base_in_obs = float(scale), bool(base_in_obs)
        self.action_space = spaces.Box(-1.0, 1.0, shape=space.shape, dtype=np.float32)
        inner = env.observation_space
        if self.base_in_obs:
            n = space.shape[0]
            self.observation_space = spaces.Box(np.concatenate([inner.low, -np.ones(n)]),
                                                np.concatenate([inner.high, np.ones(n)]), dtype=np.float64)
        self._ctrl, self._ctrl_env, self._base = None, None, np.zeros(space.shape)
        self._spec = None

    # As `DesignConditioned` (_RegisteredWrapper): its own ``unwrapped``; the task env keeps its spec, which names its
    # scripted controller.

    @property
    def _np_random(self):
        return self.env.unwrapped._np_random

    @property
    def dt(self) -> float:
        return self.env.unwrapped.dt

    @property
    def design(self):
        return getattr(self.env.unwrapped, "design", None)

    @property
    def task_env(self):
        """The wrapped task env (its unwrapped instance)."""
        return self._task().unwrapped

    def render(self):
        return self.env.render()

    def _task(self):
        """The env the scripted controller is built for: the task env under a `DesignConditioned`, else this env."""
        e = self.env
        while isinstance(e, gym.Wrapper) and not isinstance(e, DesignConditioned):
            e = e.env
        return e.env if isinstance(e, DesignConditioned) else self.env

    @property
    def controller(self):
        from srl_gym.policy import scripted_controller

        task = self._task()
        if self._ctrl is None or self._ctrl_env is not task.unwrapped:
            self._ctrl, self._ctrl_env = scripted_controller(task), task.unwrapped
        return self._ctrl

    def _obs(self, obs: np.ndarray) -> np.ndarray:
        if not self.base_in_obs:
            return obs
        return np.concatenate([np.asarray(obs, dtype=np.float64), self._base])

    def _scripted_obs(self, obs: np.ndarray) -> np.ndarray:
        """The task env's own observation (a DesignConditioned wrapper appends the design)."""
        n = self._task().observation_space.shape[0]
        return np.asarray(obs)[:n]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        ctrl = self.controller
        ctrl.reset()
        self._base = np.asarray(ctrl.predict(self._scripted_obs(obs))[0], dtype=np.float64)
        return self._obs(obs), info

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        applied = np.clip(self._base + self.scale * a, -1.0, 1.0).astype(self.env.action_space.dtype)
        obs, r, term, trunc, info = self.env.step(applied)
        info = {**info, "action_scripted": self._base.copy(), "action_applied": applied}
        if not (term or trunc):
            self._base = np.asarray(self.controller.predict(self._scripted_obs(obs))[0], dtype=np.float64)
        return self._obs(obs), r, term, trunc, info

    def episode_metrics(self, infos: list[dict]) -> dict:
        from srl_gym.rollout import episode_metrics

        return episode_metrics(self.env, infos)


def make_residual(env_id: str = "srl_gym/GraspReach-v0", scale: float = 0.2, base_in_obs: bool = True,
                  **env_kwargs) -> Residual:
    """Entry point of ``srl_gym/Residual-v0``: ``Residual(gym.make(env_id, **env_kwargs), scale)`` (episode limits
    come from the wrapped id)."""
    if env_id in (RESIDUAL_ID,):
        raise ConfigError(f"{RESIDUAL_ID} cannot wrap itself; pass a task id such as srl_gym/GraspReach-v0")
    return Residual(gym.make(env_id, **env_kwargs), scale=scale, base_in_obs=base_in_obs)
