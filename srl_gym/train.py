"""``python -m srl_gym.train``: train an SB3 policy on any srl-gym env with rl-zoo style configs.

    python -m srl_gym.train --env srl_gym/GraspReach-v0 --algo ppo --seed 0 --out runs/grasp_ppo
    python -m srl_gym.train --env srl_gym/Bracing-v0 --algo sac --total-timesteps 20000 --env-kwargs profile=aircraft
    python -m srl_gym.train --algo ppo --env srl_gym/GraspReach-v0 -conf configs/train/zoo_grasp_reach.yml \\
        -n 100000 -params n_steps:512 "policy_kwargs:dict(net_arch=[64, 64])" -f logs --progress
    python -m srl_gym.train --out runs/grasp_ppo --resume -n 50000       # 50,000 more steps into the same run
    python -m srl_gym.train -i runs/grasp_ppo --out runs/grasp_ppo_more  # a new run continuing that one
    python -m srl_gym.train --multiagent --task sit_to_stand --total-timesteps 20000 --rounds 2 --out runs/ma_sts
    python -m srl_gym.train --env srl_gym/Bracing-v0 -optimize -n 20000 --n-trials 20 --out runs/tune/bracing

rl-baselines3-zoo's command line works next to the srl-gym flags: ``-n/--n-timesteps``, ``-params/--hyperparams
k:v`` (Python literals, evaluated without running code), ``-conf/--conf-file`` (a zoo YAML keyed by env id, with
the hyperparameters at the top level of the entry), ``-tb/--tensorboard-log``, ``-f/--log-folder`` (run folder
``<log-folder>/<algo>/<env-name>_<n>``, n the next free integer), ``-P/--progress``, ``-i/--trained-agent``,
``--eval-freq``, ``--eval-episodes``, ``--n-eval-envs``, ``--save-freq``, ``--seed``, ``--vec-env``,
``--gym-packages``, ``--env-kwargs k:v``.

Every option is checked before anything is created or trained. The run folder holds ``model.zip``,
``vecnormalize.npz`` (observation/reward statistics as arrays; ``vecnormalize.pkl``, SB3's pickle, beside it),
``config.yaml`` (the resolved configuration), ``versions.json``, ``metrics.json`` (final deterministic evaluation and
the steps actually trained), ``tb/`` (TensorBoard), ``eval/`` and ``checkpoints/``. On CPU, the same seed gives the
same result. ``--multiagent`` trains both agents of `srl_gym.multiagent.human_srl_v0` with independent, alternating
PPO instead (`srl_gym.multiagent.joint_train`: ``srl.zip`` and ``human.zip``). ``-optimize`` searches PPO
hyperparameters with Optuna instead of one run (`srl_gym.tune`: ``report.csv`` and ``best.yml`` in ``--out``).
"""

from __future__ import annotations

import argparse
import ast
import difflib
import inspect
import json
import math
import os
import shutil
import sys
import time
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

from srl_gym.rendering import ensure_headless_gl

ensure_headless_gl()

import gymnasium as gym  # noqa: E402

import srl_gym  # noqa: E402,F401  (registers the ids)
from srl_gym.config import config_dir  # noqa: E402
from srl_gym.errors import ConfigError, SRLGymError, run_cli  # noqa: E402
from srl_gym.runs import ALGOS, algo_class, check_env_id  # noqa: E402
from srl_gym.runs import package_versions as _versions  # noqa: E402

DEFAULT_ENV = "srl_gym/GraspReach-v0"


@dataclass
class TrainConfig:
    """One entry of ``configs/train/<algo>.yaml`` after merging with ``default`` and the command line."""

    env: str
    algo: str
    n_envs: int
    n_timesteps: int  # the step counter the run trains to (with -i/--resume: the steps before plus the new ones)
    policy: str = "MlpPolicy"
    normalize: bool = True
    policy_kwargs: dict = field(default_factory=dict)
    hyperparameters: dict = field(default_factory=dict)
    env_kwargs: dict = field(default_factory=dict)
    seed: int = 0
    vec_env: str = "dummy"
    device: str = "cpu"
    eval_freq: int = 10_000  # -1: no evaluation during training (rl-zoo)
    eval_episodes: int = 10
    checkpoint_freq: int = 50_000  # -1: no checkpoints (rl-zoo --save-freq)
    residual: float | None = None  # scale of the learned correction over the scripted controller (Residual wrapper)
    pretrain: str | None = None  # "bc": behaviour cloning of the scripted controller before RL
    demos: int = 0  # demonstration episodes for --pretrain bc
    bc_epochs: int = 20
    vec_path: str = "sb3"  # "sb3" (make_vec_env) or "srl" (srl_gym.vector: EMG of all copies together)
    normalize_kwargs: dict = field(default_factory=dict)  # VecNormalize options (rl-zoo `normalize: "{...}"`)
    n_eval_envs: int = 1
    tensorboard_log: str | None = None  # None: <run>/tb; else rl-zoo's <tensorboard_log>/<env-name>/<ALGO>_<n>


#: keys of an entry that are not arguments of the algorithm
_ENTRY_KEYS = {"n_envs", "n_timesteps", "policy", "normalize", "normalize_kwargs", "policy_kwargs", "hyperparameters",
               "env_kwargs", "eval_freq", "eval_episodes", "checkpoint_freq", "residual", "pretrain", "demos",
               "bc_epochs"}
#: rl-zoo keys srl_gym.train does not implement, with the reason (refused by name; never a "did you mean")
_ZOO_UNSUPPORTED = {
    "env_wrapper": "only srl_gym.wrappers.Residual is supported (as env_wrapper or --residual): `evaluate` rebuilds "
                   "the env of a run from its config and knows no other wrapper",
    "vec_env_wrapper": "`evaluate` rebuilds the env of a run from its config and knows no VecEnv wrapper",
    "frame_stack": "`evaluate` replays runs without frame stacking; stack inside the env instead",
    "callback": "callbacks are imported from module paths in the file (code execution); srl_gym.train has its own",
    "monitor_kwargs": "the Monitor of srl_gym.train is fixed",
    "noise_type": "action noise is not implemented (SAC needs none; TD3 trains without)",
    "noise_std": "action noise is not implemented (SAC needs none; TD3 trains without)",
    "replay_buffer_class": "a custom replay buffer would be unpickled from model.zip; the default buffer is used",
}
#: VecNormalize options a `normalize` mapping may set
_NORMALIZE_KEYS = ("norm_obs", "norm_reward", "clip_obs", "clip_reward", "epsilon", "gamma")
#: hyperparameters that must be numbers (rl-zoo's "lin_0.001" schedules would be pickled into model.zip)
_NUMERIC = ("learning_rate", "clip_range")


def _check_value(where: str, key: str, value: Any) -> None:
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return
        raise ConfigError(f"{where}: {key} = {value!r} is a string; YAML reads exponents without a dot as text: "
                          f"write e.g. 3.0e-4")


# ------------------------------------------------------------------------------------------ literals (rl-zoo)
_LITERALS = "numbers, strings, True/False/None, lists, tuples, dicts and dict(key=value, ...)"


class _NotLiteral(Exception):
    pass


def _eval_node(node: ast.AST) -> Any:
    if isinstance(node, ast.Constant) and (node.value is None or isinstance(node.value, (bool, int, float, str))):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _eval_node(node.operand)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return -v if isinstance(node.op, ast.USub) else v
    elif isinstance(node, ast.List):
        return [_eval_node(e) for e in node.elts]
    elif isinstance(node, ast.Tuple):
        return tuple(_eval_node(e) for e in node.elts)
    elif isinstance(node, ast.Dict) and all(k is not None for k in node.keys):
        keys = [_eval_node(k) for k in node.keys]
        if all(isinstance(k, (str, int, float, bool, type(None))) for k in keys):
            return dict(zip(keys, [_eval_node(v) for v in node.values]))
    elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args
          and all(kw.arg is not None for kw in node.keywords)):
        return {kw.arg: _eval_node(kw.value) for kw in node.keywords}
    raise _NotLiteral(ast.unparse(node))


def parse_literal(text: str, where: str) -> Any:
    """A Python literal as rl-zoo's ``eval`` reads it (``0.0003``, ``True``, ``[64, 64]``, ``"dict(net_arch=[64])"``,
    ``"{'norm_obs': True}"``), evaluated from the syntax tree: nothing runs. A bare word (``MlpPolicy``) is a string;
    anything else (names of objects, attributes such as ``nn.ReLU``, calls, operators) is refused with a ConfigError."""
    s = str(text).strip()
    if s.isidentifier() and s not in ("True", "False", "None"):
        if s.lower() in ("true", "false", "none", "null"):
            word = "None" if s.lower() in ("none", "null") else s.capitalize()
            raise ConfigError(f"{where}: {s!r} is not a Python literal; write {word}")
        return s
    try:
        tree = ast.parse(s, mode="eval")
    except SyntaxError as exc:
        raise ConfigError(f"{where}: {s!r} is not a Python literal ({exc.msg}); allowed: {_LITERALS}") from None
    try:
        return _eval_node(tree.body)
    except _NotLiteral as exc:
        raise ConfigError(f"{where}: {s!r}: {exc} is not allowed (only {_LITERALS}; nothing is evaluated)") from None


def parse_hyperparams(items: list[str] | None, flag: str = "-params") -> dict:
    """rl-zoo's ``key:value`` overrides (``-params learning_rate:0.0003 n_steps:512``): value after the first colon,
    read by :func:`parse_literal`."""
    out: dict = {}
    for item in items or []:
        key, sep, value = item.partition(":")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise ConfigError(f"{flag} expects key:value (e.g. learning_rate:0.0003), got {item!r}")
        if not value.strip():
            raise ConfigError(f"{flag} {item!r}: no value after the colon")
        if value.strip().startswith(("lin_", "'lin_", '"lin_')):
            raise ConfigError(f"{flag} {key}: rl-zoo schedules ({value.strip()}) are not supported; give a number")
        out[key] = parse_literal(value, f"{flag} {key}")
    return out


# ------------------------------------------------------------------------------------------ config files
def _algo_args(cls) -> set[str]:
    own = {"self", "policy", "env", "seed", "device", "policy_kwargs", "tensorboard_log", "verbose",
           "_init_setup_model"}
    return set(inspect.signature(cls.__init__).parameters) - own


def _as_mapping(where: str, key: str, value: Any) -> dict:
    """A mapping written as YAML or as rl-zoo's Python string (``"dict(net_arch=[64, 64])"``)."""
    if isinstance(value, str):
        value = parse_literal(value, f"{where}: {key}")
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: {key} must be a mapping, got {value!r}")
    return value


def _wrapper_residual(where: str, value: Any) -> float | None:
    """rl-zoo's ``env_wrapper`` naming srl_gym's Residual wrapper (``srl_gym.wrappers.Residual`` or
    ``{srl_gym.wrappers.Residual: {scale: 0.1}}``, alone or in a one-item list) as its scale; None: no wrapper."""
    if value in (None, [], {}):
        return None
    item = value[0] if isinstance(value, list) and len(value) == 1 else value
    name, kw = None, None
    if isinstance(item, str):
        name, kw = item, {}
    elif isinstance(item, dict) and len(item) == 1:
        name, kw = next(iter(item.items()))
        kw = kw or {}
    if name in ("srl_gym.wrappers.Residual", "srl_gym.wrappers.residual.Residual") and isinstance(kw, dict) \
            and set(kw) <= {"scale"}:
        return float(kw.get("scale", 1.0))
    raise ConfigError(f"{where}: zoo key 'env_wrapper' = {value!r} is not supported: {_ZOO_UNSUPPORTED['env_wrapper']}")


def canonical_entry(raw: dict, where: str, cls) -> dict:
    """An entry in srl-gym's layout (``hyperparameters`` nested) from srl-gym's or rl-zoo's layout (algorithm
    arguments at the top level, ``normalize`` / ``policy_kwargs`` as Python strings, ``env_wrapper``)."""
    allowed = _algo_args(cls)
    out: dict = {}
    hyper: dict = {}
    for k, v in raw.items():
        if k == "hyperparameters":
            hyper.update(_as_mapping(where, k, v))
        elif k in ("policy_kwargs", "env_kwargs", "normalize_kwargs"):
            out[k] = _as_mapping(where, k, v)
        elif k == "normalize":
            if isinstance(v, str):
                v = parse_literal(v, f"{where}: normalize")
            if isinstance(v, dict):
                out["normalize"], out["normalize_kwargs"] = True, {**out.get("normalize_kwargs", {}), **v}
            elif isinstance(v, bool):
                out["normalize"] = v
            else:
                raise ConfigError(f"{where}: normalize must be true/false or a mapping of VecNormalize options, "
                                  f"got {v!r}")
        elif k == "env_wrapper":
            scale = _wrapper_residual(where, v)
            if scale is not None:
                out["residual"] = scale
        elif k == "frame_stack" and v in (None, 1):
            continue
        elif k in _ZOO_UNSUPPORTED:
            raise ConfigError(f"{where}: zoo key {k!r} is not supported by srl_gym.train ({_ZOO_UNSUPPORTED[k]})")
        elif k in _ENTRY_KEYS:
            out[k] = v
        elif k in allowed:
            hyper[k] = v
        else:
            known = sorted(_ENTRY_KEYS | allowed | set(_ZOO_UNSUPPORTED))
            hint = difflib.get_close_matches(k, known, n=1)
            extra = f"; did you mean {hint[0]!r}?" if hint else ""
            raise ConfigError(f"{where}: {k!r} is neither a key of srl_gym.train ({', '.join(sorted(_ENTRY_KEYS))}) "
                              f"nor an argument of {cls.__name__}{extra}")
    for k, v in hyper.items():
        if k not in allowed:
            hint = difflib.get_close_matches(k, sorted(allowed), n=1)
            extra = f"; did you mean {hint[0]!r}?" if hint else ""
            raise ConfigError(f"{where}: hyperparameter {k!r} is not an argument of {cls.__name__}{extra}")
        if k in _ZOO_UNSUPPORTED:
            raise ConfigError(f"{where}: zoo key {k!r} is not supported by srl_gym.train ({_ZOO_UNSUPPORTED[k]})")
        _check_value(where, f"hyperparameters.{k}", v)
        if k in _NUMERIC and not (isinstance(v, (int, float)) and not isinstance(v, bool)):
            raise ConfigError(f"{where}: {k} must be a number, got {v!r} (schedules such as 'lin_0.001' are not "
                              f"supported)")
    if hyper:
        out["hyperparameters"] = hyper
    for k, v in (out.get("policy_kwargs") or {}).items():
        _check_value(where, f"policy_kwargs.{k}", v)
    bad = sorted(set(out.get("normalize_kwargs") or {}) - set(_NORMALIZE_KEYS))
    if bad:
        raise ConfigError(f"{where}: normalize option {bad[0]!r} is not one of {', '.join(_NORMALIZE_KEYS)}")
    policy = out.get("policy")
    if policy is not None and policy not in cls.policy_aliases:
        raise ConfigError(f"{where}: policy {policy!r} is not one of {cls.__name__}'s "
                          f"{', '.join(sorted(cls.policy_aliases))} (custom policy classes are not supported)")
    return out


def merge_entries(base: dict, over: dict) -> dict:
    """``over`` on top of ``base``: ``hyperparameters``, ``env_kwargs`` and ``normalize_kwargs`` merge key by key,
    everything else (``policy_kwargs`` included, as in rl-zoo) is replaced."""
    out = dict(base)
    for k, v in over.items():
        out[k] = {**(out.get(k) or {}), **v} if k in ("hyperparameters", "env_kwargs", "normalize_kwargs") else v
    return out


def load_train_config(algo: str, env_id: str, path: str | os.PathLike | None = None) -> dict:
    """The merged entry (``default`` updated by the env's own entry) of an algorithm's config file, in srl-gym's or
    rl-zoo's format (the entry keyed by env id with the hyperparameters at its top level)."""
    from srl_gym.config import load_yaml

    path = Path(path) if path else config_dir() / "train" / f"{algo}.yaml"
    data = load_yaml(path)
    cls = algo_class(algo)
    if "default" not in data and env_id not in data:
        ids = [k for k in data if isinstance(k, str)]
        hint = difflib.get_close_matches(env_id, ids, n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ConfigError(f"{path}: no entry for {env_id} and no default (entries: {', '.join(ids) or 'none'}){extra}")
    merged: dict = {}
    for name in ("default", env_id):
        entry = data.get(name) or {}
        if not isinstance(entry, dict):
            raise ConfigError(f"{path}: entry {name!r} must be a mapping")
        merged = merge_entries(merged, canonical_entry(entry, f"{path}: {name}", cls))
    if "n_timesteps" not in merged:
        raise ConfigError(f"{path}: no n_timesteps for {env_id} (and no default)")
    merged.setdefault("n_envs", 1)  # rl-zoo's default
    return merged


def parse_env_kwargs(items: list[str]) -> dict:
    """``key=value`` pairs (values parsed as YAML: numbers, booleans, lists; strings otherwise) or rl-zoo's
    ``key:value`` (values parsed as Python literals, :func:`parse_literal`)."""
    out = {}
    for item in items or []:
        if "=" in item:
            k, v = item.split("=", 1)
            try:
                val = yaml.safe_load(v)
            except yaml.YAMLError:
                val = v
        elif ":" in item:
            k, v = item.split(":", 1)
            val = parse_literal(v, f"--env-kwargs {k.strip()}")
        else:
            raise ConfigError(f"--env-kwargs expects key=value (or rl-zoo's key:value), got {item!r}")
        out[k.strip()] = val
    return out


def make_env(cfg: TrainConfig, env_kwargs: dict | None = None) -> gym.Env:
    """One env of the run: the id with its kwargs, under the residual wrapper when ``cfg.residual`` is set."""
    env = gym.make(cfg.env, **{**cfg.env_kwargs, **(env_kwargs or {})})
    if cfg.residual is not None:
        from srl_gym.wrappers import Residual

        env = Residual(env, scale=cfg.residual)
    return env


def make_env_fn(cfg: TrainConfig):
    def check():
        try:
            env = make_env(cfg)
        except SRLGymError:
            raise
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"--env-kwargs {cfg.env_kwargs} for {cfg.env}: {exc}") from exc
        env.close()

    return check


def _given(value, default):
    """The command-line value when one was given (0 included, so it fails validation), else the default."""
    return default if value is None else value


#: the defaults of the options whose argparse default is None (None = "not given", so a run continued with
#: -i/--resume keeps its own value)
CLI_DEFAULTS = {"env": DEFAULT_ENV, "algo": "ppo", "seed": 0, "vec_env": "dummy", "device": "cpu", "vec_path": "sb3"}


def env_name(env_id: str) -> str:
    """rl-zoo's folder name of an env id (``srl_gym/GraspReach-v0`` -> ``srl_gym-GraspReach-v0``)."""
    return env_id.replace("/", "-")


def build_config(args: argparse.Namespace, base: dict | None = None) -> TrainConfig:
    """The run's configuration from the command line: the config file's entry (``--config/-conf``, default
    ``configs/train/<algo>.yaml``), then ``-params``, then the explicit options. ``base``: the ``config.yaml`` of the
    run continued with ``-i``/``--resume``, which replaces the config file (its values stand unless an option, a
    ``-params`` override or an explicit ``--config`` changes them)."""
    import importlib

    for module in getattr(args, "gym_packages", None) or []:
        try:
            importlib.import_module(module)
        except ImportError as exc:
            raise ConfigError(f"--gym-packages {module}: cannot import it ({exc})") from None
    base = dict(base or {})

    def opt(name):
        return _given(getattr(args, name, None), base.get(name, CLI_DEFAULTS.get(name)))

    algo, env = opt("algo"), opt("env")
    if algo not in ALGOS:
        hint = difflib.get_close_matches(str(algo).lower(), ALGOS, n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ConfigError(f"unknown --algo {algo!r}{extra} (available: {', '.join(ALGOS)})")
    check_env_id(env)
    for key in ("env", "algo"):
        if base and base.get(key) != opt(key):
            raise ConfigError(f"the model continued was trained with --{key} {base.get(key)}, not {opt(key)}")
    cls = algo_class(algo)
    if base:
        entry = {k: v for k, v in base.items() if k in _ENTRY_KEYS}
        if args.config:
            entry = merge_entries(entry, load_train_config(algo, env, args.config))
    else:
        entry = load_train_config(algo, env, args.config)
    entry = merge_entries(entry, canonical_entry(parse_hyperparams(getattr(args, "hyperparams", None)), "-params",
                                                 cls))
    env_kwargs = {**(entry.get("env_kwargs") or {}), **parse_env_kwargs(args.env_kwargs)}
    if args.design is not None:
        from srl_gym.runs import design_kwargs

        env_kwargs.update(design_kwargs(args.design))
    seed = int(opt("seed"))
    if seed < 0:  # rl-zoo: a random seed (recorded in config.yaml)
        import numpy as np

        seed = int(np.random.default_rng().integers(2**31 - 1))
    cfg = TrainConfig(
        env=env, algo=algo, n_envs=int(_given(args.n_envs, entry.get("n_envs", 1))),
        n_timesteps=int(_given(args.total_timesteps, entry["n_timesteps"])), policy=entry.get("policy", "MlpPolicy"),
        normalize=bool(entry.get("normalize", True)), policy_kwargs=dict(entry.get("policy_kwargs") or {}),
        hyperparameters=dict(entry.get("hyperparameters") or {}), env_kwargs=env_kwargs, seed=seed,
        vec_env=opt("vec_env"), device=opt("device"),
        eval_freq=int(_given(args.eval_freq, entry.get("eval_freq", 10_000))),
        eval_episodes=int(_given(args.eval_episodes, entry.get("eval_episodes", 10))),
        checkpoint_freq=int(_given(getattr(args, "save_freq", None), entry.get("checkpoint_freq", 50_000))),
        residual=_given(args.residual, entry.get("residual")), pretrain=_given(args.pretrain, entry.get("pretrain")),
        demos=int(_given(args.demos, entry.get("demos", 0))),
        bc_epochs=int(_given(args.bc_epochs, entry.get("bc_epochs", 20))), vec_path=opt("vec_path"),
        normalize_kwargs=dict(entry.get("normalize_kwargs") or {}),
        n_eval_envs=int(_given(getattr(args, "n_eval_envs", None), base.get("n_eval_envs", 1))),
        tensorboard_log=_given(getattr(args, "tensorboard_log", None), base.get("tensorboard_log")),
    )
    if cfg.residual is not None:
        cfg.residual = float(cfg.residual)
        if not (0.0 < cfg.residual <= 2.0):
            raise ConfigError(f"--residual must be in (0, 2] (the correction's scale), got {cfg.residual}")
    if cfg.pretrain not in (None, "bc"):
        raise ConfigError(f"--pretrain must be 'bc', got {cfg.pretrain!r}")
    if cfg.pretrain == "bc":
        if cfg.residual is not None:
            raise ConfigError("--pretrain bc and --residual exclude each other: a residual policy starts at the "
                              "scripted controller already")
        if cfg.demos < 1:
            raise ConfigError(f"--pretrain bc needs --demos >= 1 (episodes of the scripted controller), got "
                              f"{cfg.demos}")
        if cfg.algo != "ppo":
            raise ConfigError(f"--pretrain bc clones into PPO's policy; --algo {cfg.algo!r} is not supported")
    if cfg.vec_path not in ("sb3", "srl"):
        raise ConfigError(f"--vec-path must be sb3 or srl, got {cfg.vec_path!r}")
    if cfg.vec_env not in ("dummy", "subproc"):
        raise ConfigError(f"--vec-env must be dummy or subproc, got {cfg.vec_env!r}")
    if cfg.vec_path == "srl" and cfg.residual is not None:
        raise ConfigError("--vec-path srl steps the task envs directly; it does not take --residual")
    for name, value in (("--n-envs", cfg.n_envs), ("--total-timesteps", cfg.n_timesteps),
                        ("--eval-episodes", cfg.eval_episodes), ("--n-eval-envs", cfg.n_eval_envs)):
        if value < 1:
            raise ConfigError(f"{name} must be >= 1, got {value}")
    for name, value, what in (("--eval-freq", cfg.eval_freq, "no evaluation during training"),
                              ("--save-freq", cfg.checkpoint_freq, "no checkpoints")):
        if value < 1 and value != -1:
            raise ConfigError(f"{name} must be >= 1 (or -1: {what}), got {value}")
    if cfg.device != "cpu" and not cfg.device.startswith("cuda"):
        raise ConfigError(f"--device must be cpu or cuda[:i], got {cfg.device!r}")
    make_env_fn(cfg)()  # unknown env kwargs fail here, before any folder exists
    return cfg


def package_versions() -> dict:
    return _versions(("stable-baselines3", "torch"))


def accepts_kwarg(env_id: str, name: str) -> bool:
    """The env class of ``env_id`` takes keyword ``name`` (directly or through ``**kwargs``)."""
    from gymnasium.envs.registration import load_env_creator

    entry = gym.spec(env_id).entry_point
    creator = load_env_creator(entry) if isinstance(entry, str) else entry
    params = inspect.signature(creator).parameters
    return name in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())


def make_vec(cfg: TrainConfig, n: int, seed: int, env_kwargs: dict | None = None):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    kw = {**cfg.env_kwargs, **(env_kwargs or {})}
    if cfg.vec_path == "srl":
        from srl_gym.vector import make_sb3_vec_env

        # --vec-env subproc: the copies in one worker process per core (srl_gym.vector.SB3ProcessVecEnv)
        workers = min(n, os.cpu_count() or 1) if cfg.vec_env == "subproc" else 1
        return make_sb3_vec_env(cfg.env, n, seed, workers=workers, **kw)
    cls = SubprocVecEnv if cfg.vec_env == "subproc" else DummyVecEnv
    kwargs = {"start_method": "spawn"} if cfg.vec_env == "subproc" else None
    env_id = "srl_gym:" + cfg.env if cfg.env.startswith("srl_gym/") else cfg.env
    wrapper = None
    if cfg.residual is not None:
        from srl_gym.wrappers import Residual

        wrapper = Residual
    return make_vec_env(env_id, n_envs=n, seed=seed, vec_env_cls=cls, vec_env_kwargs=kwargs, env_kwargs=kw,
                        wrapper_class=wrapper, wrapper_kwargs={"scale": cfg.residual} if wrapper else None)


def emg_eval_callback(**kwargs):
    """SB3 ``EvalCallback`` that also logs ``eval/emg_change_pct``: the summed EMG-proxy activity of all muscle
    groups over the evaluation episodes, % change versus the unassisted human (negative = less effort), for envs
    whose ``info`` carries ``emg`` and ``emg_unassisted``. The curve is saved to ``eval/emg.npz``."""
    import numpy as np
    from stable_baselines3.common.callbacks import EvalCallback

    class EMGEvalCallback(EvalCallback):
        def __init__(self, evaluate_at_start: bool = False, **kw):
            super().__init__(**kw)
            self._emg = self._ref = 0.0
            self.emg_timesteps: list[int] = []
            self.emg_change_pct: list[float] = []
            self.evaluate_at_start = evaluate_at_start

        def _on_training_start(self) -> None:
            # a policy that starts good (cloned, or residual over the scripted controller) is a candidate for the
            # best model too: evaluate it before the first update
            if self.evaluate_at_start and self.eval_freq > 0:
                n = self.n_calls
                self.n_calls = 0
                self._on_step()
                self.n_calls = n

        def load_history(self) -> None:
            """The evaluations already in ``log_path`` (a continued run): the curve goes on from them and a new best
            model must beat the best so far. Skipped when the episodes per evaluation changed."""
            path = Path(f"{self.log_path}.npz") if self.log_path is not None else None
            if path is None or not path.is_file():
                return
            try:
                with np.load(path, allow_pickle=False) as z:
                    d = {k: z[k] for k in z.files}
                emg_path = path.parent / "emg.npz"
                emg = dict(np.load(emg_path, allow_pickle=False)) if emg_path.is_file() else {}
            except (OSError, ValueError):
                return
            results = d.get("results")
            if results is None or results.ndim != 2 or results.shape[1] != self.n_eval_episodes:
                return
            self.evaluations_timesteps = [int(t) for t in d["timesteps"]]
            self.evaluations_results = [list(map(float, r)) for r in results]
            self.evaluations_length = [list(map(int, r)) for r in d["ep_lengths"]]
            if "successes" in d and d["successes"].shape == results.shape:
                self.evaluations_successes = [list(map(bool, r)) for r in d["successes"]]
            if len(results):
                self.best_mean_reward = float(results.mean(axis=1).max())
            if "timesteps" in emg:
                self.emg_timesteps = [int(t) for t in emg["timesteps"]]
                self.emg_change_pct = [float(c) for c in emg["emg_change_pct"]]

        def _log_success_callback(self, locals_: dict, globals_: dict) -> None:
            super()._log_success_callback(locals_, globals_)
            info = locals_["info"]
            if "emg" in info and "emg_unassisted" in info:
                self._emg += float(sum(info["emg"].values()))
                self._ref += float(sum(info["emg_unassisted"].values()))

        def _on_step(self) -> bool:
            evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
            self._emg = self._ref = 0.0
            keep_going = super()._on_step()
            if evaluating and self._ref > 0.0:
                change = 100.0 * (self._emg - self._ref) / self._ref
                self.emg_timesteps.append(self.num_timesteps)
                self.emg_change_pct.append(change)
                self.logger.record("eval/emg_change_pct", change)
                self.logger.dump(self.num_timesteps)
                if self.log_path is not None:
                    np.savez(Path(self.log_path).parent / "emg.npz", timesteps=self.emg_timesteps,
                             emg_change_pct=self.emg_change_pct)
            return keep_going

    return EMGEvalCallback(**kwargs)


def pretrain_from_demos(cfg: TrainConfig, model, venv=None) -> dict:
    """``--pretrain bc``: ``cfg.demos`` episodes of the id's scripted controller (seeds 2,000,000 + e, apart from
    training and evaluation), cloned into ``model``'s policy (`srl_gym.imitation.behaviour_clone`); ``venv``'s
    normalisation statistics are set from the demonstrations."""
    from srl_gym.imitation import behaviour_clone, collect_demonstrations
    from srl_gym.policy import scripted_controller

    env = make_env(cfg)
    demos = collect_demonstrations(env, scripted_controller(env), cfg.demos, 2_000_000)
    env.close()
    return behaviour_clone(model, demos, venv, epochs=cfg.bc_epochs, seed=cfg.seed,
                           log_std=cfg.policy_kwargs.get("log_std_init", -1.0))


def SaveBestNormalization(venv, folder: Path):  # noqa: N802 - an SB3 callback factory
    """SB3 callback for ``EvalCallback(callback_on_new_best=...)``: the training env's normalisation statistics next to
    each new best model (``best/vecnormalize.npz``), so the best model is usable without the final statistics."""
    from stable_baselines3.common.callbacks import BaseCallback

    from srl_gym.runs import save_normalization

    class _Save(BaseCallback):
        def _on_step(self) -> bool:
            Path(folder).mkdir(parents=True, exist_ok=True)
            save_normalization(venv, Path(folder) / "vecnormalize.npz")
            return True

    return _Save()


# ------------------------------------------------------------------------------------------ continuing a run
@dataclass
class Start:
    """A model to continue training from (``-i/--trained-agent`` or ``--resume``)."""

    model: Path  # the .zip
    num_timesteps: int  # its step counter
    run: Path | None = None  # the run folder of srl_gym.train it belongs to (config.yaml)
    cfg: dict | None = None  # that run's config.yaml
    norm: Path | None = None  # normalisation statistics beside the model (vecnormalize.npz, or a pickle)
    tb_run: Path | None = None  # the TensorBoard run it logged to


def _latest(root: Path, name: str) -> int:
    """The largest n of the folders ``<root>/<name>_<n>`` (0 when none), as rl-zoo / SB3 count runs."""
    tails = [p.name[len(name) + 1:] for p in root.glob(f"{name}_*") if p.is_dir()]
    return max((int(t) for t in tails if t.isdigit()), default=0)


def resolve_start(path: str | Path, flag: str) -> Start:
    """The model to continue from ``path``: a run folder (its ``model.zip``) or a model ``.zip`` (a run's, its
    ``best/best_model.zip``, a checkpoint, or rl-zoo's ``<env-name>.zip``)."""
    import zipfile

    p = Path(path)
    if p.is_dir():
        model = p / "model.zip"
        if not model.is_file():
            raise ConfigError(f"{flag} {p}: no model.zip in this folder (a run folder of srl_gym.train holds one)")
    elif p.is_file():
        if p.suffix != ".zip":
            raise ConfigError(f"{flag} {p}: not a model .zip of SB3 or a run folder")
        model = p
    else:
        raise ConfigError(f"{flag} {p}: no such file or folder")
    try:
        with zipfile.ZipFile(model) as z:
            steps = int(json.loads(z.read("data")).get("num_timesteps", 0))
    except (OSError, KeyError, ValueError, TypeError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"{flag} {model}: not a model file of SB3 ({type(exc).__name__}: {exc})") from None
    start = Start(model=model, num_timesteps=steps)
    for folder in (model.parent, model.parent.parent):
        if (folder / "config.yaml").is_file():
            try:
                cfg = yaml.safe_load((folder / "config.yaml").read_text())
            except (OSError, yaml.YAMLError) as exc:
                raise ConfigError(f"{flag}: {folder / 'config.yaml'} is not readable YAML ({exc})".splitlines()[0]) \
                    from None
            if not isinstance(cfg, dict) or not {"env", "algo"} <= set(cfg):
                raise ConfigError(f"{flag}: {folder / 'config.yaml'} is not a config of srl_gym.train (needs env and "
                                  f"algo)")
            start.run, start.cfg = folder, {k: v for k, v in cfg.items() if k in TrainConfig.__dataclass_fields__}
            break
    here = model.parent
    stem = model.stem
    candidates = [here / "vecnormalize.npz", here / "vecnormalize.pkl"]
    if stem.startswith("model_") and stem.endswith("_steps"):  # CheckpointCallback's model_<n>_steps.zip
        candidates.append(here / stem.replace("model_", "model_vecnormalize_", 1).replace("_steps", "_steps.pkl"))
    candidates.append(here / stem / "vecnormalize.pkl")  # rl-zoo's <env-name>.zip beside <env-name>/
    start.norm = next((c for c in candidates if c.is_file()), None)
    if start.run is not None:
        try:
            recorded = json.loads((start.run / "metrics.json").read_text()).get("tensorboard_run")
        except (OSError, ValueError, AttributeError):
            recorded = None
        if recorded:
            start.tb_run = Path(recorded) if Path(recorded).is_absolute() else start.run / recorded
        elif (start.run / "tb").is_dir() and _latest(start.run / "tb", "run"):
            start.tb_run = start.run / "tb" / f"run_{_latest(start.run / 'tb', 'run')}"
    return start


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def config_differences(old: dict, new: TrainConfig, ignore: tuple[str, ...] = ("n_timesteps",)) -> list[str]:
    """``key: old -> new`` for every setting of ``new`` that differs from the stored config ``old`` (missing keys of an
    older config.yaml count as their defaults)."""
    defaults = {f.name: f.default for f in fields(TrainConfig) if f.default is not MISSING}
    defaults.update({f.name: f.default_factory() for f in fields(TrainConfig) if f.default_factory is not MISSING})
    before = _flat(yaml.safe_load(yaml.safe_dump({k: v for k, v in {**defaults, **old}.items()
                                                  if k in TrainConfig.__dataclass_fields__})))
    after = _flat(yaml.safe_load(yaml.safe_dump(asdict(new))))
    return [f"{k}: {before.get(k)!r} -> {after.get(k)!r}" for k in sorted(set(before) | set(after))
            if k.split(".")[0] not in ignore and before.get(k) != after.get(k)]


def rollout_size(cfg: TrainConfig) -> int:
    """The steps SB3 adds to ``num_timesteps`` at a time: PPO collects ``n_steps`` per env before each update; the
    off-policy algorithms step all envs at once."""
    if cfg.algo == "ppo":
        return int(cfg.hyperparameters.get("n_steps", 2048)) * cfg.n_envs
    return cfg.n_envs


def _train_normalization(path: Path, venv, trust: bool):
    """VecNormalize over ``venv`` in training mode with the statistics of ``path`` (npz, or a pickle with trust)."""
    import numpy as np
    from stable_baselines3.common.vec_env import VecNormalize

    from srl_gym.runs import load_normalization

    if path.suffix == ".npz":
        vn = load_normalization(path, venv)
        with np.load(path, allow_pickle=False) as z:
            vn.norm_reward = bool(z["norm_reward"])
    elif trust:
        vn = VecNormalize.load(str(path), venv)
    else:
        raise ConfigError(f"{path} is a pickle (loading it can run code from the file) and there is no "
                          f"vecnormalize.npz beside the model; pass --trust to load it (only for files you made)")
    vn.training = True
    return vn


def check_start(cfg: TrainConfig, start: Start, trust: bool) -> None:
    """Everything continuing from ``start`` needs, checked before anything is written: the model loads into the env
    of ``cfg`` and the normalisation statistics fit it."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from srl_gym.runs import load_model

    if cfg.normalize and start.norm is None:
        raise ConfigError(f"{start.model}: no normalisation statistics beside it (vecnormalize.npz) and the config "
                          f"normalises observations; give -params normalize:False if the model was trained without")
    env = make_env(cfg)
    try:
        load_model(asdict(cfg), start.model, env, trust=trust, device="cpu")
        if cfg.normalize:
            _train_normalization(start.norm, DummyVecEnv([lambda: env]), trust)
    finally:
        env.close()


def _tensorboard_run(cfg: TrainConfig, out: Path, start: Start | None) -> Path:
    """The TensorBoard run folder: a continued run logs on into the run it continues (its copy in ``out`` when the
    run was copied), a new one into the next free ``<root>/<name>_<n>`` (root ``<out>/tb``, or rl-zoo's
    ``<tensorboard_log>/<env-name>`` with name the algorithm, e.g. ``PPO_1``)."""
    if start is not None and start.tb_run is not None and cfg.tensorboard_log == (start.cfg or {}).get(
            "tensorboard_log"):
        if start.run is not None and start.tb_run.is_relative_to(start.run):
            return out / start.tb_run.relative_to(start.run)
        return start.tb_run
    if cfg.tensorboard_log is None:
        root, name = out / "tb", "run"
    else:
        root, name = Path(cfg.tensorboard_log) / env_name(cfg.env), cfg.algo.upper()
    return root / f"{name}_{_latest(root, name) + 1}"


def train(cfg: TrainConfig, out: Path, progress: bool = True, start: Start | None = None,
          trust: bool = False, after_eval=None, final_eval: bool = True) -> dict:
    """Train, save and evaluate one run into ``out``; returns the final metrics. ``start``: continue that model (its
    normalisation statistics, step counter and TensorBoard run) up to ``cfg.n_timesteps`` steps in all.
    ``after_eval``: an SB3 callback run after each periodic evaluation (its ``parent`` is the EvalCallback; returning
    False stops the training, as `srl_gym.tune` prunes). ``final_eval=False``: no final evaluation (the metrics hold
    the training's counters only)."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    from srl_gym.runs import load_model, save_normalization

    torch.set_num_threads(1)  # reproducible on CPU
    set_random_seed(cfg.seed)
    # the envs and the model first: SB3 checks the hyperparameters when it builds the model, so a bad value
    # fails before anything is written (issue 19 item 10)
    venv = make_vec(cfg, cfg.n_envs, cfg.seed)
    # the evaluation env reports the unassisted EMG every step (the callback's eval/emg_change_pct needs it)
    step_emg = {"unassisted_emg": "step"} if cfg.env.startswith("srl_gym/") and accepts_kwarg(cfg.env,
                                                                                              "unassisted_emg") else {}
    eval_env = make_vec(cfg, cfg.n_eval_envs, cfg.seed + 10_000, step_emg)
    if cfg.normalize:
        nk = {"gamma": cfg.hyperparameters.get("gamma", 0.99), **cfg.normalize_kwargs}
        if start is not None:
            venv = _train_normalization(start.norm, venv, trust)
        else:
            venv = VecNormalize(venv, **{"norm_obs": True, "norm_reward": True, **nk})
        eval_env = VecNormalize(eval_env, **{**nk, "norm_obs": venv.norm_obs, "norm_reward": False, "training": False})
    if start is not None:
        model = load_model(asdict(cfg), start.model, venv, env=venv, trust=trust, device=cfg.device, seed=cfg.seed,
                           verbose=0, **cfg.hyperparameters)
    else:
        try:
            model = algo_class(cfg.algo)(cfg.policy, venv, seed=cfg.seed, device=cfg.device, verbose=0,
                                         policy_kwargs=cfg.policy_kwargs, **cfg.hyperparameters)
        except (AssertionError, ValueError, TypeError) as exc:  # SB3's own checks of the hyperparameters
            venv.close()
            eval_env.close()
            raise ConfigError(f"{cfg.algo} hyperparameters {cfg.hyperparameters} (policy_kwargs "
                              f"{cfg.policy_kwargs}): {' '.join(str(exc).split())}") from exc
    out.mkdir(parents=True, exist_ok=True)
    previous: dict = {}
    if start is not None and start.run is not None:
        try:
            previous = json.loads((start.run / "metrics.json").read_text())
        except (OSError, ValueError):
            previous = {}
        if start.run.resolve() != out.resolve():  # a new run continuing another: its history comes along
            for sub in ("eval", "best") + (("tb",) if cfg.tensorboard_log is None else ()):
                if (start.run / sub).is_dir():
                    shutil.copytree(start.run / sub, out / sub, dirs_exist_ok=True)
    (out / "config.yaml").write_text(yaml.safe_dump(asdict(cfg), sort_keys=False))
    (out / "versions.json").write_text(json.dumps(package_versions(), indent=2))
    tb_run = _tensorboard_run(cfg, out, start)
    model.set_logger(configure(str(tb_run), ["tensorboard"]))
    bc = None
    if cfg.pretrain == "bc" and start is None:
        bc = pretrain_from_demos(cfg, model, venv if cfg.normalize else None)
        (out / "bc.json").write_text(json.dumps(bc, indent=2))
    callbacks = []
    if cfg.eval_freq > 0:
        at_start = start is None and (cfg.pretrain is not None or cfg.residual is not None)
        save_best = SaveBestNormalization(venv, out / "best") if cfg.normalize else None
        cb = emg_eval_callback(eval_env=eval_env, n_eval_episodes=cfg.eval_episodes,
                               eval_freq=max(cfg.eval_freq // cfg.n_envs, 1), best_model_save_path=str(out / "best"),
                               log_path=str(out / "eval"), deterministic=True, verbose=0, evaluate_at_start=at_start,
                               callback_on_new_best=save_best, callback_after_eval=after_eval)
        cb.load_history()  # a continued run keeps its evaluation curve and best model
        callbacks.append(cb)
    if cfg.checkpoint_freq > 0:
        callbacks.append(CheckpointCallback(save_freq=max(cfg.checkpoint_freq // cfg.n_envs, 1),
                                            save_path=str(out / "checkpoints"), name_prefix="model",
                                            save_vecnormalize=cfg.normalize))
    before = int(model.num_timesteps)
    unit = rollout_size(cfg)
    more = cfg.n_timesteps - before
    # SB3 trains whole rollouts; asking for the rounded-up count trains the same and shows the right progress total
    learn = math.ceil(more / unit) * unit if cfg.algo == "ppo" else more
    if learn != more:
        print(f"note: {cfg.algo} trains whole rollouts of n_steps x n_envs = {unit} steps: {more} steps requested, "
              f"{learn} will be trained", flush=True)
    t0 = time.perf_counter()
    interrupted = False
    try:
        model.learn(total_timesteps=learn, callback=CallbackList(callbacks), progress_bar=progress,
                    reset_num_timesteps=start is None)
    except KeyboardInterrupt:
        interrupted = True
    wall = time.perf_counter() - t0
    model.save(out / "model.zip")
    if cfg.normalize:
        venv.save(str(out / "vecnormalize.pkl"))  # SB3's format (rl-zoo, VecNormalize.load)
        save_normalization(venv, out / "vecnormalize.npz")  # the same statistics as arrays (loaded without pickle)
    venv.close()
    eval_env.close()
    after = int(model.num_timesteps)
    sessions = [*previous.get("sessions", []), {"steps_before": before, "steps_after": after, "requested": more,
                                                "wall_time_s": wall, "interrupted": interrupted}]
    train_info = {"train_wall_time_s": wall, "train_steps": after, "train_steps_session": after - before,
                  "train_steps_requested": more, "train_steps_per_s": (after - before) / max(wall, 1e-9),
                  "tensorboard_run": str(tb_run.relative_to(out)) if tb_run.is_relative_to(out) else str(tb_run),
                  "sessions": sessions}
    if interrupted or not final_eval:
        metrics = {"interrupted": True, **train_info} if interrupted else dict(train_info)
        (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
        return metrics
    from srl_gym.evaluate import evaluate_run

    metrics = evaluate_run(out, episodes=cfg.eval_episodes)
    metrics.update(train_info)
    if bc is not None:
        metrics["bc"] = bc
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics


class _HelpFormatter(argparse.HelpFormatter):
    """Each option's default once: argparse's "(default: X)" only where the help does not say it already and the
    default is a value (None means "from the config" and the help says which)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if ("default" in text or not action.option_strings or action.default in (None, True, False, [], ())
                or action.default is argparse.SUPPRESS):
            return text
        return f"{text} (default: %(default)s)"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m srl_gym.train", description=__doc__.splitlines()[0],
                                 formatter_class=_HelpFormatter)
    ap.add_argument("--env", default=None, help=f"registered env id (default: {DEFAULT_ENV})")
    ap.add_argument("--algo", default=None, help=f"one of {', '.join(ALGOS)} (default: ppo)")
    ap.add_argument("--config", "-conf", "--conf-file", dest="config", default=None, metavar="FILE",
                    help="hyperparameter YAML, srl-gym's or rl-zoo's format (default: configs/train/<algo>.yaml)")
    ap.add_argument("-params", "--hyperparams", nargs="+", default=None, metavar="KEY:VALUE",
                    help="override single hyperparameters or config keys, values as Python literals like rl-zoo "
                         "(e.g. learning_rate:0.0003 n_steps:512 policy_kwargs:\"dict(net_arch=[64, 64])\")")
    ap.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: the config's n_envs)")
    ap.add_argument("--vec-env", choices=["dummy", "subproc"], default=None,
                    help="vectorised env class (default: dummy)")
    ap.add_argument("-n", "--n-timesteps", "--total-timesteps", dest="total_timesteps", type=int, default=None,
                    metavar="N",
                    help="training steps (default: the config's n_timesteps); with -i/--resume: the steps to add to "
                         "the model's counter (--resume without -n trains the rest up to the config's n_timesteps)")
    ap.add_argument("--seed", type=int, default=None,
                    help="random seed; -1 draws one (default: 0; CPU runs are reproducible for one --vec-env: dummy "
                         "and subproc runs differ)")
    ap.add_argument("--design", default=None, help="SRL design: preset name or 'l1,l2,l3,l4,c' in metres")
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                    help="env keyword arguments (key=value as YAML, or rl-zoo's key:value as Python literals)")
    ap.add_argument("--eval-episodes", type=int, default=None,
                    help="episodes per evaluation (default: the config's, else 10)")
    ap.add_argument("--eval-freq", type=int, default=None,
                    help="training steps between evaluations, -1 for none (default: the config's, else 10000)")
    ap.add_argument("--n-eval-envs", type=int, default=None, help="envs of the evaluation during training (default: 1)")
    ap.add_argument("--save-freq", type=int, default=None,
                    help="training steps between checkpoints, -1 for none (default: the config's, else 50000)")
    ap.add_argument("--out", default=None, help="run folder (default: runs/<env>_<algo>_s<seed>)")
    ap.add_argument("-f", "--log-folder", default=None, metavar="DIR",
                    help="rl-zoo layout: the run folder is DIR/<algo>/<env-name>_<n>, n the next free number")
    ap.add_argument("-tb", "--tensorboard-log", default=None, metavar="DIR",
                    help="TensorBoard logs in DIR/<env-name>/<ALGO>_<n> like rl-zoo (default: <run folder>/tb)")
    ap.add_argument("-i", "--trained-agent", default=None, metavar="PATH",
                    help="continue training this model (.zip or run folder): its weights, normalisation statistics, "
                         "step counter and TensorBoard run, into a new run folder")
    ap.add_argument("--resume", action="store_true",
                    help="continue the run in --out (as -i with the output back into it); refused if the config "
                         "differs in anything but the number of steps")
    ap.add_argument("--overwrite", action="store_true", help="replace the run already in --out (refused without)")
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error")
    ap.add_argument("--trust", action="store_true",
                    help="with -i: load pickled files (SB3's own loading, vecnormalize.pkl): only for files you made")
    ap.add_argument("--gym-packages", nargs="+", default=[], metavar="MODULE",
                    help="modules to import before the env id is looked up (they register more ids)")
    ap.add_argument("--residual", type=float, default=None, metavar="SCALE",
                    help="learn a correction of the scripted controller's action (srl_gym.wrappers.Residual; the env "
                         "gets clip(scripted + SCALE * action))")
    ap.add_argument("--pretrain", choices=["bc"], default=None,
                    help="behaviour cloning of the scripted controller into the policy before RL (PPO)")
    ap.add_argument("--demos", type=int, default=None, help="demonstration episodes for --pretrain bc")
    ap.add_argument("--bc-epochs", type=int, default=None, help="passes over the demonstrations (default: 20)")
    ap.add_argument("--vec-path", choices=["sb3", "srl"], default=None,
                    help="sb3: SB3's make_vec_env; srl: srl_gym.vector (the copies in one process, EMG of all "
                         "copies together; with --vec-env subproc split over one process per core) (default: sb3)")
    ap.add_argument("--device", default=None, help="torch device (default: cpu)")
    ap.add_argument("-P", "--progress", dest="progress", action="store_true", default=True,
                    help="show a progress bar (the default)")
    ap.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    op = ap.add_argument_group("hyperparameter search (Optuna, rl-zoo's flags; srl_gym.tune)")
    op.add_argument("-optimize", "--optimize-hyperparameters", dest="optimize", action="store_true",
                    help="search PPO hyperparameters instead of one run: each trial trains -n steps of the config "
                         "with sampled values (what -params, --residual set stays fixed); the study, report.csv and "
                         "best.yml go to --out (default: runs/tune/<env-name>_<algo>_s<seed>); the same --out "
                         "continues the study")
    op.add_argument("--n-trials", type=int, default=None, help="trials to run (default: 10)")
    op.add_argument("--n-jobs", type=int, default=None, help="worker processes sharing the study (default: 1)")
    op.add_argument("--sampler", default=None, help="tpe or random (default: tpe)")
    op.add_argument("--pruner", default=None, help="median, halving or none (default: median)")
    op.add_argument("--n-startup-trials", type=int, default=None,
                    help="trials sampled at random before TPE and pruning (default: 5)")
    op.add_argument("--n-evaluations", type=int, default=None,
                    help="periodic evaluations per trial, reported to the pruner (default: 4)")
    op.add_argument("--objective", default=None,
                    help="score (the default): the task score (srl_gym.rollout.task_score) on validation episodes, "
                         "seeds 20,000 + e; return: their mean return; or a key of the evaluation report, dotted for "
                         "a nested one (e.g. emg_change_vs_no_device_pct.soleus_l), with --direction")
    op.add_argument("--direction", default=None, help="maximize or minimize, for a report key as --objective")
    op.add_argument("--study-name", default=None, help="Optuna study name (default: <env-name>_<algo>)")
    op.add_argument("--enqueue-config", action="store_true", default=None,
                    help="the first trial trains the configuration's own values (SB3's defaults where it sets none; "
                         "report.csv's start_config column marks it), so the search measures its starting point on "
                         "the same budget and validation episodes")
    ma = ap.add_argument_group("multi-agent (human + SRL, srl_gym.multiagent.joint_train)")
    ma.add_argument("--multiagent", action="store_true", help="train the human and the SRL with independent PPO")
    ma.add_argument("--task", default="sit_to_stand", help="human_srl_v0 task (with --multiagent)")
    ma.add_argument("--rounds", type=int, default=2, help="alternations SRL -> human (with --multiagent)")
    ma.add_argument("--human-start", default="healthy", help="scripted human of the first SRL phase")
    return ap


def main_multiagent(args: argparse.Namespace) -> int:
    from srl_gym.multiagent.joint_train import train_joint

    steps = int(_given(args.total_timesteps, 20_000))
    args.seed = int(_given(args.seed, 0))
    args.algo = _given(args.algo, "ppo")
    out = Path(args.out or f"runs/multiagent_{args.task}_s{args.seed}")
    try:
        if args.algo != "ppo":
            raise ConfigError(f"--multiagent trains independent PPO; --algo {args.algo!r} is not supported")
        m = train_joint(args.task, steps, int(args.rounds), int(args.seed), out, human_start=args.human_start,
                        env_kwargs=parse_env_kwargs(args.env_kwargs), eval_episodes=int(_given(args.eval_episodes, 5)))
    except SRLGymError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    f = m["final"]
    print(f"human_srl_v0[{args.task}] independent PPO, {m['train_steps_per_agent']} steps per agent in "
          f"{m['train_wall_time_s']:.0f} s; evaluation over {f['episodes']} episodes: success {f['success_rate']:.0%}, "
          f"return human {f['return_human']:.2f}, SRL {f['return_srl']:.2f}")
    print(f"policies saved in {out / 'srl.zip'} and {out / 'human.zip'}")
    return 0


#: files whose presence marks a folder as holding a run of this module
RUN_FILES = ("model.zip", "config.yaml", "metrics.json")
#: what a run of this module writes into its folder (removed by --overwrite, nothing else is)
RUN_CONTENT = (*RUN_FILES, "versions.json", "vecnormalize.npz", "vecnormalize.pkl", "bc.json", "tb", "eval", "best",
               "checkpoints")


def _clear_run(out: Path) -> None:
    for name in RUN_CONTENT:
        p = out / name
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        elif p.exists() or p.is_symlink():
            p.unlink()


def _new_log_folder(log_folder: str, cfg: TrainConfig) -> Path:
    """rl-zoo's ``<log-folder>/<algo>/<env-name>_<n>`` with n the next free number; created here, so two runs never
    share one."""
    root = Path(log_folder) / cfg.algo
    root.mkdir(parents=True, exist_ok=True)
    n = _latest(root, env_name(cfg.env)) + 1
    while True:
        out = root / f"{env_name(cfg.env)}_{n}"
        try:
            out.mkdir()
            return out
        except FileExistsError:
            n += 1


_ZOO_ONLY = ("trained_agent", "resume", "log_folder", "hyperparams", "tensorboard_log", "optimize")
#: the options of -optimize and their defaults (None on the parser, so that one given without -optimize is refused)
OPTIMIZE_DEFAULTS = {"n_trials": 10, "n_jobs": 1, "sampler": "tpe", "pruner": "median", "n_startup_trials": 5,
                     "n_evaluations": 4, "objective": "score", "direction": None, "study_name": None,
                     "enqueue_config": False}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.multiagent:
        given = [name for name in _ZOO_ONLY if getattr(args, name)]
        if given:
            print(f"error: --multiagent does not take --{given[0].replace('_', '-')}", file=sys.stderr)
            return 2
        return main_multiagent(args)
    return run_cli(lambda: _main(args), args.debug, "error: interrupted")


def _main_optimize(args: argparse.Namespace) -> int:
    """``-optimize``: an Optuna search (`srl_gym.tune`) over the configuration the other options give."""
    from srl_gym.tune import format_summary, optimize

    for name in ("resume", "trained_agent", "overwrite"):
        if getattr(args, name):
            raise ConfigError(f"-optimize starts each trial from scratch; it does not take --{name.replace('_', '-')}")
    if _given(args.algo, "ppo") != "ppo":
        raise ConfigError(f"-optimize samples PPO hyperparameters; --algo {args.algo!r} is not supported")
    cfg = build_config(args)
    given = canonical_entry(parse_hyperparams(args.hyperparams), "-params", algo_class(cfg.algo))
    fixed = set(given.get("hyperparameters", {}))
    if "policy_kwargs" in given:
        fixed |= {"net_arch", "log_std_init"}
    if args.residual is not None:
        fixed.add("residual")
    if args.out:
        out = Path(args.out)
    elif args.log_folder:
        out = Path(args.log_folder) / cfg.algo / f"tune_{env_name(cfg.env)}_s{cfg.seed}"
    else:
        out = Path(f"runs/tune/{env_name(cfg.env)}_{cfg.algo}_s{cfg.seed}")
    o = {k: _given(getattr(args, k), v) for k, v in OPTIMIZE_DEFAULTS.items()}
    summary = optimize(cfg, out, episodes=cfg.eval_episodes, fixed=fixed, **o)
    print(f"{cfg.env} {cfg.algo} search, {cfg.n_timesteps} steps per trial: {format_summary(summary, out)}")
    return 0


def _main(args: argparse.Namespace) -> int:
    if args.resume and not args.out:
        raise ConfigError("--resume continues the run in --out RUN: give --out")
    for a, b in (("resume", "overwrite"), ("resume", "trained_agent"), ("resume", "log_folder"), ("out", "log_folder")):
        if getattr(args, a) and getattr(args, b):
            flag_a, flag_b = (f"--{x.replace('_', '-')}" for x in (a, b))
            raise ConfigError(f"{flag_a} and {flag_b} exclude each other")
    if args.optimize:
        return _main_optimize(args)
    alone = [k for k in OPTIMIZE_DEFAULTS if getattr(args, k) is not None]
    if alone:
        raise ConfigError(f"--{alone[0].replace('_', '-')} is an option of the hyperparameter search: add -optimize")
    start = None
    if args.resume:
        run = Path(args.out)
        if not (run / "config.yaml").is_file() or not (run / "model.zip").is_file():
            raise ConfigError(f"--resume: {run} holds no run to continue (needs config.yaml and model.zip); drop "
                              f"--resume to start a new run there")
        start = resolve_start(run, "--resume")
    elif args.trained_agent:
        start = resolve_start(args.trained_agent, "-i")
    cfg = build_config(args, base=start.cfg if start else None)
    if start is not None:
        done = start.num_timesteps
        if args.total_timesteps is not None:
            cfg.n_timesteps = done + cfg.n_timesteps
        elif args.resume:
            if cfg.n_timesteps <= done:
                raise ConfigError(f"--resume: {args.out} has trained {done} steps, its config's n_timesteps is "
                                  f"{cfg.n_timesteps}: give -n N to train N more")
        else:
            cfg.n_timesteps = done + cfg.n_timesteps
    if args.resume:
        diff = config_differences(start.cfg, cfg)
        if diff:
            raise ConfigError(f"--resume: the config of {args.out} differs in {'; '.join(diff)}; a resumed run keeps "
                              f"its config (only -n may change): start a new run from it with -i {args.out} --out NEW")
        out = Path(args.out)
    elif args.log_folder:
        out = None
    else:
        out = Path(args.out or f"runs/{cfg.env.split('/')[-1]}_{cfg.algo}_s{cfg.seed}")
        if start is not None and start.run is not None and out.resolve() == start.run.resolve():
            raise ConfigError(f"-i {args.trained_agent} would train into its own run folder; continue it in place "
                              f"with --out {out} --resume")
        held = [n for n in RUN_FILES if (out / n).exists()]
        if held and not args.overwrite:
            raise ConfigError(f"{out} already holds a run ({', '.join(held)}); give another --out, --overwrite to "
                              f"replace it or --resume to continue it")
    if start is not None:
        check_start(cfg, start, args.trust)
    created = out is None
    if out is None:
        out = _new_log_folder(args.log_folder, cfg)
    elif args.overwrite:
        _clear_run(out)
    try:
        metrics = train(cfg, out, progress=args.progress, start=start, trust=args.trust)
    except ConfigError:
        if created and out.is_dir() and not any(out.iterdir()):  # nothing left behind by a refused run
            out.rmdir()
        raise
    before = metrics["train_steps"] - metrics["train_steps_session"]
    steps = (f"{metrics['train_steps_session']} steps trained in {metrics['train_wall_time_s']:.0f} s "
             f"({metrics['train_steps_per_s']:.0f} steps/s)")
    notes = []
    if metrics["train_steps_session"] != metrics["train_steps_requested"]:
        notes.append(f"model.num_timesteps; {metrics['train_steps_requested']} requested, {cfg.algo} trains whole "
                     f"rollouts of {rollout_size(cfg)} steps")
    if start is not None:
        notes.append(f"step counter {before} -> {metrics['train_steps']}")
    if notes:
        steps += f" ({'; '.join(notes)})"
    if metrics.get("interrupted"):
        print(f"{cfg.env} {cfg.algo} seed {cfg.seed}: interrupted, {steps}; model saved in {out}; continue with: "
              f"python -m srl_gym.train --out {out} --resume", file=sys.stderr)
        return 130
    from srl_gym.assistance import format_rate
    print(f"{cfg.env} {cfg.algo} seed {cfg.seed}: {steps}; evaluation over {metrics['episodes']} episodes: success "
          f"{format_rate(metrics['success_rate'])}, return {metrics['return_mean']:.2f} ± {metrics['return_std']:.2f}")
    print(f"run saved in {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
