"""Run folders of ``python -m srl_gym.train`` and what both the trainer and the evaluator need: the algorithm
classes, env-id checks, package versions, opening a saved run for rollouts."""

from __future__ import annotations

import difflib
from pathlib import Path

import gymnasium as gym
import numpy as np
import yaml

from srl_gym.errors import ConfigError

ALGOS = ("ppo", "sac", "td3")


def algo_class(algo: str):
    """The SB3 class of ``algo`` (``ppo``, ``sac``, ``td3``)."""
    import stable_baselines3 as sb3

    classes = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}
    if algo not in classes:
        hint = difflib.get_close_matches(str(algo).lower(), ALGOS, n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ConfigError(f"unknown algo {algo!r}{extra} (available: {', '.join(ALGOS)})")
    return classes[algo]


#: what a model.zip of SB3 stores with cloudpickle and :func:`load_model` rebuilds instead of unpickling
_REBUILT_AS_NONE = ("_last_obs", "_last_episode_starts", "_last_original_obs", "ep_info_buffer", "ep_success_buffer",
                    "rollout_buffer_class", "replay_buffer_class", "action_noise", "clip_range_vf")


def load_model(cfg: dict, path: str | Path, spaces, env=None, trust: bool = False, **kwargs):
    """The SB3 model of a run (``cfg``: its ``config.yaml``) from ``path`` without unpickling anything: SB3 keeps the
    spaces, the policy class and the schedules of a model.zip as cloudpickle blobs, which run code when loaded; they
    are rebuilt here from ``spaces`` (an object with ``observation_space`` / ``action_space``, e.g. the env) and
    ``cfg``, and the weights load with ``torch.load(weights_only=True)`` as SB3 does. A blob this does not know is
    refused (``trust=True``: SB3's own loading, only for files you made)."""
    import json
    import zipfile

    from stable_baselines3.common.utils import ConstantSchedule

    cls = algo_class(cfg["algo"])
    if trust:
        return cls.load(path, env=env, **kwargs)
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"{path}: not a model file of SB3 ({type(exc).__name__}: {exc})") from None
    hp = dict(cfg.get("hyperparameters") or {})

    def number(key, default):
        v = hp.get(key, default)
        return float(v) if isinstance(v, (int, float)) else default

    policy = cfg.get("policy", "MlpPolicy")
    if policy not in cls.policy_aliases:
        raise ConfigError(f"{path}: policy {policy!r} is not one of {cls.__name__}'s {sorted(cls.policy_aliases)}")
    rebuilt = {"observation_space": spaces.observation_space, "action_space": spaces.action_space,
               "policy_class": cls.policy_aliases[policy],
               "lr_schedule": ConstantSchedule(number("learning_rate", 3e-4)),
               "clip_range": number("clip_range", 0.2), **{k: None for k in _REBUILT_AS_NONE}}
    freq = hp.get("train_freq", 1)  # off-policy algorithms: SB3 converts an int or (n, unit) itself
    rebuilt["train_freq"] = tuple(freq) if isinstance(freq, list) else freq
    custom = {}
    for key, item in data.items():
        if isinstance(item, dict) and ":serialized:" in item:
            if key not in rebuilt:
                raise ConfigError(f"{path}: holds a pickled {key!r} that srl_gym does not rebuild; loading it would "
                                  f"run code from the file (evaluate --trust loads it anyway, only for files you made)")
            custom[key] = rebuilt[key]
    try:
        return cls.load(path, env=env, custom_objects=custom, **kwargs)
    except (OSError, KeyError, ValueError, RuntimeError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"{path}: cannot load the model ({type(exc).__name__}: {exc})") from None


def check_env_id(env_id: str) -> None:
    """ConfigError with a "did you mean" for an id Gymnasium does not know."""
    import srl_gym  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        ours = sorted(k for k in gym.registry if k.startswith("srl_gym/"))
        hint = difflib.get_close_matches(env_id, ours, n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ConfigError(f"unknown env id {env_id!r}{extra} (srl-gym ids: {', '.join(ours)})")


def package_versions(extra: tuple[str, ...] = ()) -> dict[str, str]:
    """Versions of the packages a result depends on (provenance)."""
    import importlib.metadata as md
    import platform

    out = {"python": platform.python_version()}
    for pkg in ("srl-gym", "numpy", "scipy", "mujoco", "gymnasium", "pymoo", "niapy", *extra):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            pass
    return out


def design_kwargs(design: str | None) -> dict:
    """``{"design": [...]}`` for a preset name or ``"l1,l2,l3,l4,c"`` (``{}`` for None)."""
    if design is None:
        return {}
    from srl_gym.design import SRLDesign

    parts = design.replace(",", " ").split()
    try:
        d = SRLDesign.preset(design) if len(parts) == 1 else SRLDesign.from_vector([float(p) for p in parts])
    except ValueError as exc:
        raise ConfigError(f"--design {design!r}: {exc}") from None
    return {"design": d.to_vector().tolist()}


def run_env_kwargs(cfg: dict, design: str | None = None) -> dict:
    """The env kwargs of a run's ``config.yaml`` with ``design`` applied: a run trained over randomised designs
    (``randomize_design: true``, e.g. the design-conditioned policies of the design loop) is evaluated on that
    one design, not on new random ones."""
    env_kwargs = {**cfg.get("env_kwargs", {}), **design_kwargs(design)}
    if design is not None and env_kwargs.get("randomize_design"):
        env_kwargs["randomize_design"] = False
    return env_kwargs


NORMALIZATION = "vecnormalize.npz"


def save_normalization(venv, path: str | Path) -> None:
    """A ``VecNormalize``'s statistics and settings as arrays (``vecnormalize.npz``: loaded without unpickling)."""
    np.savez(path, obs_mean=venv.obs_rms.mean, obs_var=venv.obs_rms.var, obs_count=np.array(venv.obs_rms.count),
             ret_mean=np.array(venv.ret_rms.mean), ret_var=np.array(venv.ret_rms.var),
             ret_count=np.array(venv.ret_rms.count), clip_obs=np.array(venv.clip_obs),
             clip_reward=np.array(venv.clip_reward), gamma=np.array(venv.gamma), epsilon=np.array(venv.epsilon),
             norm_obs=np.array(venv.norm_obs), norm_reward=np.array(venv.norm_reward))


def load_normalization(path: str | Path, venv):
    """A ``VecNormalize`` over ``venv`` with the statistics of :func:`save_normalization` (evaluation mode)."""
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        with np.load(path, allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
        vn = VecNormalize(venv, training=False, norm_obs=bool(d["norm_obs"]), norm_reward=False,
                          clip_obs=float(d["clip_obs"]), clip_reward=float(d["clip_reward"]), gamma=float(d["gamma"]),
                          epsilon=float(d["epsilon"]))
        vn.obs_rms.mean, vn.obs_rms.var, vn.obs_rms.count = d["obs_mean"], d["obs_var"], float(d["obs_count"])
        vn.ret_rms.mean, vn.ret_rms.var, vn.ret_rms.count = (float(d["ret_mean"]), float(d["ret_var"]),
                                                             float(d["ret_count"]))
    except (OSError, ValueError, KeyError) as exc:
        raise ConfigError(f"{path}: not a normalisation file of srl_gym.train ({type(exc).__name__}: {exc})") from None
    if vn.obs_rms.mean.shape != venv.observation_space.shape:
        raise ConfigError(f"{path}: statistics for observations {vn.obs_rms.mean.shape}, the env gives "
                          f"{venv.observation_space.shape}")
    return vn


def open_run(run_dir: str | Path, design: str | None = None, render_mode: str | None = None, trust: bool = False):
    """A run folder of ``srl_gym.train`` ready to roll out: ``(cfg, env, vec, policy)`` with ``vec`` the 1-env
    (normalised) VecEnv over ``env`` and ``policy(obs)`` the deterministic action of the saved model. Nothing is
    unpickled (:func:`load_model`, ``vecnormalize.npz``) unless ``trust``: a run folder with only SB3's
    ``vecnormalize.pkl`` is refused without it."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    run = Path(run_dir)
    cfg_path = run / "config.yaml"
    if not cfg_path.exists() or not (run / "model.zip").exists():
        raise ConfigError(f"{run} is not a run folder of srl_gym.train (needs config.yaml and model.zip)")
    cfg = yaml.safe_load(cfg_path.read_text())
    render = {"render_mode": render_mode} if render_mode else {}
    env = gym.make(cfg["env"], **run_env_kwargs(cfg, design), **render)
    if cfg.get("residual") is not None:
        from srl_gym.wrappers import Residual

        env = Residual(env, scale=float(cfg["residual"]))
    vec = DummyVecEnv([lambda: env])
    if (run / NORMALIZATION).exists():  # arrays only: nothing is unpickled
        vec = load_normalization(run / NORMALIZATION, vec)
    elif (run / "vecnormalize.pkl").exists():  # a run folder from before vecnormalize.npz
        if not trust:
            raise ConfigError(f"{run / 'vecnormalize.pkl'} is a pickle (loading it can run code from the file) and "
                              f"the run has no {NORMALIZATION}; pass --trust to load it (only for files you made)")
        vec = VecNormalize.load(str(run / "vecnormalize.pkl"), vec)
        vec.training = False
        vec.norm_reward = False
    model = load_model(cfg, run / "model.zip", env, trust=trust, device="cpu")

    def policy(obs):
        return model.predict(obs, deterministic=True)[0]

    return cfg, env, vec, policy
