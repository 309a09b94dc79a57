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


class DesignConditioned(gym.Wrapper):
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
    # own ``unwrapped`` (the task env keeps its spec; reach it with ``.env``). ``dt`` and ``design`` are the task's.
    @property
    def unwrapped(self):
        return self

    @property
    def spec(self):
        return self._spec if self._spec is not None else self.env.spec

    @spec.setter
    def spec(self, value):
        self._spec = value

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
