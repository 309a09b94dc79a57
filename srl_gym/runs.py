"""Run folders of ``python -m srl_gym.train`` and what both the trainer and the evaluator need: the algorithm
classes, env-id checks, package versions, opening a saved run for rollouts."""

from __future__ import annotations

import difflib
import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np
import yaml

from srl_gym.errors import ConfigError, SRLGymError

ALGOS = ("ppo", "sac", "td3")


class RunFileError(SRLGymError, ValueError):
    """A file of a run folder that cannot be used: empty, damaged, not what its name says, or disagreeing with the
    run's ``config.yaml`` (the message names the file and what is wrong). A failure, not a usage error: the
    command lines exit with code 1 for it."""


def _short(exc: BaseException, limit: int = 300) -> str:
    """``Type: message`` of ``exc`` on one line."""
    text = " ".join(str(exc).split())
    text = text if len(text) <= limit else text[: limit - 3] + "..."
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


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


#: keys of a model.zip's ``data`` that only one algorithm's models hold (read from the JSON, nothing unpickled)
_ALGO_MARKERS = {"ppo": ("gae_lambda", "n_epochs", "clip_range"), "sac": ("buffer_size", "target_entropy"),
                 "td3": ("buffer_size", "policy_delay", "target_policy_noise")}


def model_algo(data: dict) -> str | None:
    """The algorithm (``ppo``, ``sac``, ``td3``) whose model a model.zip's ``data`` JSON describes, from keys only
    that algorithm saves (None when none or several match)."""
    found = [a for a, keys in _ALGO_MARKERS.items() if all(k in data for k in keys)]
    return found[0] if len(found) == 1 else None


def _read_model_data(path: Path) -> dict:
    import json
    import zipfile

    if not path.is_file():
        raise RunFileError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise RunFileError(f"{path}: empty file (0 bytes), not a model saved by SB3")
    try:
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
            if "data" not in names:
                held = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "") if names else "nothing"
                raise RunFileError(f"{path}: not a model saved by SB3: a zip without SB3's 'data' entry (truncated, "
                                   f"damaged or another kind of zip? it holds {held})")
            data = json.loads(z.read("data"))
            if "policy.pth" not in names:
                raise RunFileError(f"{path}: a zip without SB3's 'policy.pth' entry (the weights); the file is "
                                   f"incomplete")
    except RunFileError:
        raise
    except zipfile.BadZipFile as exc:
        raise RunFileError(f"{path}: not a zip archive, so not a model saved by SB3 (truncated or damaged? "
                           f"{path.stat().st_size} bytes; {_short(exc)})") from exc
    except (OSError, ValueError, EOFError, zipfile.LargeZipFile, NotImplementedError) as exc:
        raise RunFileError(f"{path}: damaged model file, its 'data' entry cannot be read ({_short(exc)})") from exc
    if not isinstance(data, dict):
        raise RunFileError(f"{path}: SB3's 'data' entry is a {type(data).__name__}, expected a JSON object")
    return data


def load_model(cfg: dict, path: str | Path, spaces, env=None, trust: bool = False, **kwargs):
    """The SB3 model of a run (``cfg``: its ``config.yaml``) from ``path`` without unpickling anything: SB3 keeps the
    spaces, the policy class and the schedules of a model.zip as cloudpickle blobs, which run code when loaded; they
    are rebuilt here from ``spaces`` (an object with ``observation_space`` / ``action_space``, e.g. the env) and
    ``cfg``, and the weights load with ``torch.load(weights_only=True)`` as SB3 does. A blob this does not know is
    refused (``trust=True``: SB3's own loading, only for files you made). An empty, damaged or foreign file, or a
    model of another algorithm than ``cfg["algo"]``, raises :class:`RunFileError` naming the file."""
    from stable_baselines3.common.utils import ConstantSchedule

    path = Path(path)
    cls = algo_class(cfg["algo"])
    data = _read_model_data(path)
    saved = model_algo(data)
    if saved is not None and saved != cfg["algo"]:
        raise RunFileError(f"{path}: holds a {saved.upper()} model but the run's config.yaml says algo: {cfg['algo']}"
                           f" (set algo: {saved} there, or use the model.zip trained with {cfg['algo'].upper()})")
    if trust:
        try:
            return cls.load(path, env=env, **kwargs)
        except Exception as exc:  # noqa: BLE001 - anything SB3 raises on a damaged file
            raise RunFileError(f"{path}: cannot load the model ({_short(exc)})") from exc
    hp = dict(cfg.get("hyperparameters") or {})

    def number(key, default):
        v = hp.get(key, default)
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else default

    policy = cfg.get("policy", "MlpPolicy")
    if policy not in cls.policy_aliases:
        raise RunFileError(f"{path}: policy {policy!r} is not one of {cls.__name__}'s {sorted(cls.policy_aliases)}")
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
    except pickle.UnpicklingError as exc:  # torch.load(weights_only=True) on damaged or non-tensor weights
        raise RunFileError(f"{path}: its weights (policy.pth and the other .pth entries) are damaged or hold more "
                           f"than tensors, so torch's safe loading refused them ({_short(exc, 120)})") from exc
    except Exception as exc:  # noqa: BLE001 - damaged weights raise EOFError, RuntimeError, ...
        raise RunFileError(f"{path}: cannot load the model ({_short(exc)})") from exc


def check_env_id(env_id: str) -> None:
    """ConfigError with a "did you mean" for an id Gymnasium does not know."""
    import srl_gym  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        ours = sorted(k for k in gym.registry if k.startswith("srl_gym/"))
        hint = difflib.get_close_matches(env_id, ours, n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ConfigError(f"unknown env id {env_id!r}{extra} (srl-gym ids: {', '.join(ours)})")


def package_versions(extra: tuple[str, ...] = ()) -> dict[str, str]:
    """Versions of the packages a result depends on (provenance), with the srl-gym checkout's code revision
    (``srl-gym revision``, :func:`code_revision`)."""
    import importlib.metadata as md
    import platform

    out = {"python": platform.python_version()}
    for pkg in ("srl-gym", "numpy", "scipy", "mujoco", "gymnasium", "pymoo", "niapy", *extra):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            pass
    out["srl-gym revision"] = code_revision()
    return out


_REVISION: list[str] = []


def code_revision() -> str:
    """The git commit of the srl-gym checkout this code runs from (12 hex digits, ``-dirty`` when tracked files
    differ from it), or ``unknown`` outside a git checkout (an installed wheel: its version says it). Read once per
    process."""
    if not _REVISION:
        import subprocess

        root = Path(__file__).resolve().parents[1]

        def git(*args: str) -> subprocess.CompletedProcess:
            return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=10)

        try:
            top = git("rev-parse", "--show-toplevel")
            ours = top.returncode == 0 and Path(top.stdout.strip()).resolve() == root  # not a repo around a venv
            head = git("rev-parse", "--short=12", "HEAD").stdout.strip() if ours else ""
            dirty = bool(head) and git("diff", "--quiet", "HEAD", "--").returncode != 0
            _REVISION.append(head + ("-dirty" if dirty else "") if head else "unknown")
        except (OSError, subprocess.SubprocessError):
            _REVISION.append("unknown")
    return _REVISION[0]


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


_NORM_KEYS = ("obs_mean", "obs_var", "obs_count", "ret_mean", "ret_var", "ret_count", "clip_obs", "clip_reward",
              "gamma", "epsilon", "norm_obs", "norm_reward")


def load_normalization(path: str | Path, venv):
    """A ``VecNormalize`` over ``venv`` with the statistics of :func:`save_normalization` (evaluation mode). An
    empty, damaged or foreign file, or statistics that are not finite or do not fit the env, raise
    :class:`RunFileError` naming the file."""
    import zipfile

    from stable_baselines3.common.vec_env import VecNormalize

    path = Path(path)
    what = f"not a normalisation file of srl_gym.train ({NORMALIZATION}: numpy arrays)"
    if not path.is_file() or path.stat().st_size == 0:
        raise RunFileError(f"{path}: {'empty file (0 bytes)' if path.is_file() else 'no such file'}, {what}")
    if not zipfile.is_zipfile(path):  # np.load would call anything else a pickle
        raise RunFileError(f"{path}: {what}; it is not an .npz archive (truncated or damaged?)")
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in _NORM_KEYS if k not in z.files]
            if missing:
                raise RunFileError(f"{path}: {what}; it lacks {', '.join(missing)}")
            d = {k: z[k] for k in _NORM_KEYS}
        scalars = {k: float(d[k]) for k in _NORM_KEYS if k not in ("obs_mean", "obs_var")}
        mean, var = np.asarray(d["obs_mean"], dtype=np.float64), np.asarray(d["obs_var"], dtype=np.float64)
    except RunFileError:
        raise
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as exc:
        raise RunFileError(f"{path}: damaged normalisation file ({_short(exc)})") from exc
    bad = [k for k, v in (("obs_mean", mean), ("obs_var", var), *scalars.items()) if not np.all(np.isfinite(v))]
    if bad or np.any(var < 0) or mean.shape != var.shape:
        why = (f"non-finite {', '.join(bad)}" if bad else "negative obs_var" if np.any(var < 0)
               else f"obs_mean {mean.shape} and obs_var {var.shape} differ in shape")
        raise RunFileError(f"{path}: damaged normalisation statistics ({why})")
    if mean.shape != venv.observation_space.shape:
        raise RunFileError(f"{path}: statistics for observations {mean.shape}, the env gives "
                           f"{venv.observation_space.shape}")
    vn = VecNormalize(venv, training=False, norm_obs=bool(d["norm_obs"]), norm_reward=False,
                      clip_obs=scalars["clip_obs"], clip_reward=scalars["clip_reward"], gamma=scalars["gamma"],
                      epsilon=scalars["epsilon"])
    vn.obs_rms.mean, vn.obs_rms.var, vn.obs_rms.count = mean, var, scalars["obs_count"]
    vn.ret_rms.mean, vn.ret_rms.var, vn.ret_rms.count = scalars["ret_mean"], scalars["ret_var"], scalars["ret_count"]
    return vn


def _load_pickled_normalization(path: Path, venv):
    """SB3's ``vecnormalize.pkl`` (only with ``trust``: unpickling runs code from the file)."""
    from stable_baselines3.common.vec_env import VecNormalize

    if path.stat().st_size == 0:
        raise RunFileError(f"{path}: empty file (0 bytes), not a VecNormalize pickle of SB3")
    try:
        vec = VecNormalize.load(str(path), venv)
    except Exception as exc:  # noqa: BLE001 - unpickling a damaged file raises anything
        raise RunFileError(f"{path}: not a VecNormalize pickle of SB3 ({_short(exc)})") from exc
    vec.training = False
    vec.norm_reward = False
    return vec


#: keys of a run's config.yaml that evaluating it reads, with their types
_RUN_KEYS = {"env": ((str,), "a string"), "algo": ((str,), "a string"), "policy": ((str,), "a string"),
             "env_kwargs": ((dict,), "a mapping"), "hyperparameters": ((dict,), "a mapping"),
             "policy_kwargs": ((dict,), "a mapping"), "residual": ((int, float), "a number")}


def read_run_config(path: str | Path) -> dict:
    """A run's ``config.yaml`` as written by ``srl_gym.train``, checked for what evaluating it needs (a mapping with
    ``env`` a registered id, ``algo`` one of :data:`ALGOS`, ``env_kwargs`` a mapping, ...); anything else raises
    :class:`RunFileError` naming the file, the key and what is wrong."""
    path = Path(path)
    try:
        text = path.read_text()
    except UnicodeDecodeError as exc:
        raise RunFileError(f"{path}: not a text file ({_short(exc)})") from exc
    except OSError as exc:
        raise RunFileError(f"{path}: cannot be read ({_short(exc)})") from exc
    try:
        cfg = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise RunFileError(f"{path}: not valid YAML{where} ({' '.join(str(problem).split())})") from exc
    if not isinstance(cfg, dict):
        got = "an empty file" if cfg is None else f"a {type(cfg).__name__}"
        raise RunFileError(f"{path}: expected the run's settings as a mapping (env: ..., algo: ...), got {got}")
    missing = [k for k in ("env", "algo") if k not in cfg]
    if missing:
        raise RunFileError(f"{path}: no {' and no '.join(repr(k) for k in missing)} key (a config.yaml written by "
                           f"srl_gym.train has both)")
    for key, (types, want) in _RUN_KEYS.items():
        value = cfg.get(key)
        if value is None and key not in ("env", "algo"):
            continue
        if not isinstance(value, types) or isinstance(value, bool):
            raise RunFileError(f"{path}: {key} must be {want}, got {value!r}")
    if cfg["algo"] not in ALGOS:
        hint = difflib.get_close_matches(cfg["algo"].lower(), ALGOS, n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise RunFileError(f"{path}: algo {cfg['algo']!r} is not one of {', '.join(ALGOS)}{extra}")
    try:
        check_env_id(cfg["env"])
    except ConfigError as exc:
        raise RunFileError(f"{path}: env: {exc}") from exc
    return cfg


def open_run(run_dir: str | Path, design: str | None = None, render_mode: str | None = None, trust: bool = False,
             deterministic: bool = True):
    """A run folder of ``srl_gym.train`` ready to roll out: ``(cfg, env, vec, policy)`` with ``vec`` the 1-env
    (normalised) VecEnv over ``env`` and ``policy(obs)`` the saved model's action (its mode with ``deterministic``,
    else a sample). Nothing is unpickled (:func:`load_model`, ``vecnormalize.npz``) unless ``trust``: a run folder
    with only SB3's ``vecnormalize.pkl`` is refused without it. A path that is not a run folder raises
    :class:`ConfigError`; an unusable file of the folder :class:`RunFileError` naming it."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    run = Path(run_dir)
    cfg_path = run / "config.yaml"
    if not run.is_dir():
        raise ConfigError(f"{run}: no such run folder (a folder of srl_gym.train with config.yaml and model.zip)")
    if not cfg_path.exists() or not (run / "model.zip").exists():
        raise ConfigError(f"{run} is not a run folder of srl_gym.train (needs config.yaml and model.zip)")
    cfg = read_run_config(cfg_path)
    render = {"render_mode": render_mode} if render_mode else {}
    env_kwargs = run_env_kwargs(cfg, design)
    try:
        env = gym.make(cfg["env"], **env_kwargs, **render)
    except (TypeError, ValueError) as exc:  # SRLGymError of the env (ConfigError, InvalidDesignError) included
        if design is not None and isinstance(exc, SRLGymError):
            raise
        raise RunFileError(f"{cfg_path}: {cfg['env']} does not accept env_kwargs {cfg.get('env_kwargs') or {}} "
                           f"({' '.join(str(exc).split())})") from exc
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
        vec = _load_pickled_normalization(run / "vecnormalize.pkl", vec)
    model = load_model(cfg, run / "model.zip", env, trust=trust, device="cpu")

    def policy(obs):
        return model.predict(obs, deterministic=deterministic)[0]

    return cfg, env, vec, policy
