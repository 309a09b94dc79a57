"""Pretrained agents shipped in the package (issue #15), stored without pickle.

Each agent is a folder ``srl_gym/pretrained/<name>/`` holding ``policy.npz`` (the SB3 actor-critic's parameters as
arrays, the observation normalisation ``obs_mean``/``obs_var``/``clip_obs``/``epsilon``) and ``manifest.json`` (env id
and kwargs, the wrapper - ``residual`` scale over the scripted controller, or the design-conditioned task -, the
policy's architecture, and how it was made: command, seed, budget, git revision, the measured score beside the
scripted controller's). Loading reads arrays and JSON only (``np.load(allow_pickle=False)``): no object is
unpickled.

    agent = load_agent(env)                       # the shipped agent of env's id, with SB3's predict()
    python -m srl_gym.evaluate --env srl_gym/GraspReach-v0 --controller pretrained --episodes 20 --json
    python -m srl_gym.pretrained list             # what is shipped, with the measured scores
    python -m srl_gym.pretrained build            # regenerate every agent (configs/train/pretrained.yaml)
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from srl_gym.errors import ConfigError

ROOT = Path(__file__).resolve().parent
MANIFEST = "manifest.json"
WEIGHTS = "policy.npz"


def available() -> dict[str, dict]:
    """name -> manifest of every shipped agent."""
    out = {}
    for d in sorted(ROOT.iterdir()):
        if (d / MANIFEST).is_file() and (d / WEIGHTS).is_file():
            out[d.name] = json.loads((d / MANIFEST).read_text())
    return out


def agent_for(env_id: str, conditioned: bool = False) -> str:
    """The name of the shipped agent of ``env_id`` (its design-conditioned one with ``conditioned``)."""
    for name, m in available().items():
        if m["env_id"] == env_id and bool(m.get("design_conditioned")) == conditioned:
            return name
    kind = "design-conditioned " if conditioned else ""
    have = ", ".join(f"{m['env_id']}{' (conditioned)' if m.get('design_conditioned') else ''}"
                     for m in available().values()) or "none"
    raise ConfigError(f"no {kind}pretrained agent for {env_id!r} is shipped (available: {have})")


def export_policy(model, vecnorm, path: Path, manifest: dict) -> None:
    """Write ``model``'s policy (an SB3 ``ActorCriticPolicy``) and ``vecnorm``'s observation statistics (or None)
    as ``policy.npz`` + ``manifest.json`` in ``path``."""
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    arrays = {f"param/{k}": v.detach().cpu().numpy() for k, v in model.policy.state_dict().items()}
    if vecnorm is not None:
        arrays.update(obs_mean=vecnorm.obs_rms.mean, obs_var=vecnorm.obs_rms.var,
                      clip_obs=np.array(vecnorm.clip_obs), epsilon=np.array(vecnorm.epsilon))
    np.savez_compressed(path / WEIGHTS, **arrays)
    (path / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")


class PretrainedAgent:
    """A shipped policy with SB3's ``predict()`` for one env (deterministic by default, observation normalisation
    applied; a residual agent adds its correction to the env's scripted controller, as during training)."""

    def __init__(self, name: str, env=None):
        import torch
        from gymnasium import spaces
        from stable_baselines3.common.policies import ActorCriticPolicy

        d = ROOT / name
        if not (d / MANIFEST).is_file():
            raise ConfigError(f"no pretrained agent {name!r} (available: {', '.join(available()) or 'none'})")
        self.name, self.manifest = name, json.loads((d / MANIFEST).read_text())
        with np.load(d / WEIGHTS, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
        m = self.manifest
        obs_space = spaces.Box(-np.inf, np.inf, shape=(int(m["obs_dim"]),), dtype=np.float64)
        act_space = spaces.Box(-1.0, 1.0, shape=(int(m["act_dim"]),), dtype=np.float32)
        kwargs = dict(m.get("policy_kwargs") or {})
        if "activation_fn" in kwargs:
            kwargs["activation_fn"] = getattr(torch.nn, kwargs["activation_fn"])
        self.policy = ActorCriticPolicy(obs_space, act_space, lambda _: 0.0, **kwargs)
        state = {k[len("param/"):]: torch.as_tensor(v) for k, v in data.items() if k.startswith("param/")}
        self.policy.load_state_dict(state)
        self.policy.set_training_mode(False)
        self.norm = ((data["obs_mean"], data["obs_var"], float(data["clip_obs"]), float(data["epsilon"]))
                     if "obs_mean" in data else None)
        self.env = env
        self.residual = m.get("residual")
        self._ctrl = None
        if self.residual is not None and env is not None:
            from srl_gym.wrappers import Residual

            self._residual = Residual(env, scale=float(self.residual))
        self._base = None

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.norm is None:
            return obs
        mean, var, clip, eps = self.norm
        return np.clip((obs - mean) / np.sqrt(var + eps), -clip, clip)

    def reset(self) -> None:
        if self.residual is not None:
            self._base = None

    def policy_action(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """The policy's own action for an observation of the training env (before any residual)."""
        import torch

        with torch.no_grad():
            a, _ = self.policy.predict(self.normalize(np.asarray(obs, dtype=np.float64)), deterministic=deterministic)
        return np.clip(np.asarray(a, dtype=np.float32), -1.0, 1.0)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation, dtype=np.float64)
        batched = obs.ndim == 2
        if batched and obs.shape[0] != 1:
            raise ValueError(f"PretrainedAgent drives one env; got a batch of {obs.shape[0]} observations")
        o = obs[0] if batched else obs
        if episode_start is not None and np.any(episode_start):
            self.reset()
        if self.residual is None:
            a = self.policy_action(o, deterministic)
        else:
            if self.env is None:
                raise ConfigError(f"pretrained agent {self.name!r} is residual: build it with the env "
                                  f"(load_agent(env)) so it can ask the scripted controller")
            ctrl = self._residual.controller
            if self._base is None:
                ctrl.reset()
            base = np.asarray(ctrl.predict(self._residual._scripted_obs(o))[0], dtype=np.float64)
            self._base = base
            corr = self.policy_action(np.concatenate([o, base]), deterministic)
            a = np.clip(base + float(self.residual) * corr, -1.0, 1.0).astype(np.float32)
        return (a[None] if batched else a), state


def load_agent(env, name: str | None = None) -> PretrainedAgent:
    """The shipped agent for ``env`` (by its id; the design-conditioned agent for a `DesignConditioned` env), or
    the agent ``name``; its observation size must be the env's."""
    from srl_gym.policy import env_id_of
    from srl_gym.wrappers import DesignConditioned

    base = env.unwrapped if hasattr(env, "unwrapped") else env
    conditioned = isinstance(base, DesignConditioned)
    env_id = base.env_id if conditioned else env_id_of(env)
    agent = PretrainedAgent(name or agent_for(env_id, conditioned), env)
    m = agent.manifest
    expected = int(m["obs_dim"]) - (int(m["act_dim"]) if m.get("residual") is not None else 0)
    mode = (m.get("env_kwargs") or {}).get("action_mode", "torque")
    if getattr(base, "action_mode", mode) != mode:
        raise ConfigError(f"pretrained agent {agent.name!r} acts in action_mode={mode!r}, the env in "
                          f"{base.action_mode!r}; make the env with action_mode={mode!r} (the manifest's kwargs "
                          f"{m.get('env_kwargs')})")
    if env.observation_space.shape != (expected,):
        raise ConfigError(f"pretrained agent {agent.name!r} expects observations of size {expected}, the env gives "
                          f"{env.observation_space.shape}; make the env with the manifest's kwargs "
                          f"{m.get('env_kwargs')}")
    return agent
