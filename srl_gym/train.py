"""``python -m srl_gym.train``: train an SB3 policy on any srl-gym env with rl-zoo style configs.

    python -m srl_gym.train --env srl_gym/GraspReach-v0 --algo ppo --seed 0 --out runs/grasp_ppo
    python -m srl_gym.train --env srl_gym/Bracing-v0 --algo sac --total-timesteps 20000 --env-kwargs profile=aircraft
    python -m srl_gym.train --multiagent --task sit_to_stand --total-timesteps 20000 --rounds 2 --out runs/ma_sts

Every option is checked before anything is created or trained. The run folder holds ``model.zip``,
``vecnormalize.pkl`` (observation/reward statistics), ``config.yaml`` (the resolved configuration),
``versions.json``, ``metrics.json`` (final deterministic evaluation), ``tb/`` (TensorBoard) and
``checkpoints/``. On CPU, the same seed gives the same result. ``--multiagent`` trains both agents of
`srl_gym.multiagent.human_srl_v0` with independent, alternating PPO instead (`srl_gym.multiagent.joint_train`:
``srl.zip`` and ``human.zip``).
"""

from __future__ import annotations

import argparse
import difflib
import inspect
import json
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from srl_gym.rendering import ensure_headless_gl

ensure_headless_gl()

import gymnasium as gym  # noqa: E402

import srl_gym  # noqa: E402,F401  (registers the ids)
from srl_gym.config import config_dir  # noqa: E402
from srl_gym.errors import ConfigError, SRLGymError  # noqa: E402
from srl_gym.runs import ALGOS, algo_class, check_env_id  # noqa: E402
from srl_gym.runs import package_versions as _versions  # noqa: E402

DEFAULT_ENV = "srl_gym/GraspReach-v0"


@dataclass
class TrainConfig:
    """One entry of ``configs/train/<algo>.yaml`` after merging with ``default`` and the command line."""

    env: str
    algo: str
    n_envs: int
    n_timesteps: int
    policy: str = "MlpPolicy"
    normalize: bool = True
    policy_kwargs: dict = field(default_factory=dict)
    hyperparameters: dict = field(default_factory=dict)
    env_kwargs: dict = field(default_factory=dict)
    seed: int = 0
    vec_env: str = "dummy"
    device: str = "cpu"
    eval_freq: int = 10_000
    eval_episodes: int = 10
    checkpoint_freq: int = 50_000
    residual: float | None = None  # scale of the learned correction over the scripted controller (Residual wrapper)
    pretrain: str | None = None  # "bc": behaviour cloning of the scripted controller before RL
    demos: int = 0  # demonstration episodes for --pretrain bc
    bc_epochs: int = 20
    vec_path: str = "sb3"  # "sb3" (make_vec_env) or "srl" (srl_gym.vector: EMG of all copies together)


_ENTRY_KEYS = {"n_envs", "n_timesteps", "policy", "normalize", "policy_kwargs", "hyperparameters", "env_kwargs",
               "eval_freq", "eval_episodes", "checkpoint_freq", "residual", "pretrain", "demos", "bc_epochs"}


def _check_value(where: str, key: str, value: Any) -> None:
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return
        raise ConfigError(f"{where}: {key} = {value!r} is a string; YAML reads exponents without a dot as text: "
                          f"write e.g. 3.0e-4")


def load_train_config(algo: str, env_id: str, path: str | os.PathLike | None = None) -> dict:
    """The merged entry (``default`` updated by the env's own entry) of an algorithm's config file."""
    from srl_gym.config import load_yaml

    path = Path(path) if path else config_dir() / "train" / f"{algo}.yaml"
    data = load_yaml(path)
    merged: dict = {}
    for name in ("default", env_id):
        entry = data.get(name) or {}
        if not isinstance(entry, dict):
            raise ConfigError(f"{path}: entry {name!r} must be a mapping")
        for k, v in entry.items():
            if k not in _ENTRY_KEYS:
                hint = difflib.get_close_matches(k, sorted(_ENTRY_KEYS), n=1)
                extra = f"; did you mean {hint[0]!r}?" if hint else ""
                raise ConfigError(f"{path}: {name}.{k}: unknown key{extra} (allowed: {', '.join(sorted(_ENTRY_KEYS))})")
            merged[k] = {**merged.get(k, {}), **v} if isinstance(v, dict) and k != "policy_kwargs" else v
    for k in ("n_envs", "n_timesteps"):
        if k not in merged:
            raise ConfigError(f"{path}: no {k} for {env_id} (and no default)")
    cls = algo_class(algo)
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env", "seed", "device",
                                                                    "policy_kwargs", "tensorboard_log", "verbose"}
    for k, v in (merged.get("hyperparameters") or {}).items():
        if k not in allowed:
            hint = difflib.get_close_matches(k, sorted(allowed), n=1)
            extra = f"; did you mean {hint[0]!r}?" if hint else ""
            raise ConfigError(f"{path}: hyperparameter {k!r} is not an argument of {cls.__name__}{extra}")
        _check_value(str(path), f"hyperparameters.{k}", v)
    for k, v in (merged.get("policy_kwargs") or {}).items():
        _check_value(str(path), f"policy_kwargs.{k}", v)
    return merged


def parse_env_kwargs(items: list[str]) -> dict:
    """``key=value`` pairs; values are parsed as YAML (numbers, booleans, lists), strings otherwise."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ConfigError(f"--env-kwargs expects key=value, got {item!r}")
        k, v = item.split("=", 1)
        try:
            val = yaml.safe_load(v)
        except yaml.YAMLError:
            val = v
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


def build_config(args: argparse.Namespace) -> TrainConfig:
    if args.algo not in ALGOS:
        hint = difflib.get_close_matches(args.algo, ALGOS, n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ConfigError(f"unknown --algo {args.algo!r}{extra} (available: {', '.join(ALGOS)})")
    check_env_id(args.env)
    entry = load_train_config(args.algo, args.env, args.config)
    env_kwargs = {**(entry.get("env_kwargs") or {}), **parse_env_kwargs(args.env_kwargs)}
    if args.design is not None:
        from srl_gym.design import SRLDesign

        parts = args.design.replace(",", " ").split()
        design = SRLDesign.preset(args.design) if len(parts) == 1 else SRLDesign.from_vector([float(p) for p in parts])
        env_kwargs["design"] = design.to_vector().tolist()
    cfg = TrainConfig(
        env=args.env, algo=args.algo, n_envs=int(_given(args.n_envs, entry["n_envs"])),
        n_timesteps=int(_given(args.total_timesteps, entry["n_timesteps"])), policy=entry.get("policy", "MlpPolicy"),
        normalize=bool(entry.get("normalize", True)), policy_kwargs=dict(entry.get("policy_kwargs") or {}),
        hyperparameters=dict(entry.get("hyperparameters") or {}), env_kwargs=env_kwargs, seed=int(args.seed),
        vec_env=args.vec_env, device=args.device, eval_freq=int(_given(args.eval_freq, entry.get("eval_freq", 10_000))),
        eval_episodes=int(_given(args.eval_episodes, entry.get("eval_episodes", 10))),
        checkpoint_freq=int(entry.get("checkpoint_freq", 50_000)),
        residual=_given(args.residual, entry.get("residual")), pretrain=_given(args.pretrain, entry.get("pretrain")),
        demos=int(_given(args.demos, entry.get("demos", 0))), bc_epochs=int(_given(args.bc_epochs,
                                                                                 entry.get("bc_epochs", 20))),
        vec_path=args.vec_path,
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
    if cfg.vec_path == "srl" and cfg.residual is not None:
        raise ConfigError("--vec-path srl steps the task envs directly; it does not take --residual")
    for name, value in (("--n-envs", cfg.n_envs), ("--total-timesteps", cfg.n_timesteps),
                        ("--eval-freq", cfg.eval_freq), ("--eval-episodes", cfg.eval_episodes)):
        if value < 1:
            raise ConfigError(f"{name} must be >= 1, got {value}")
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

        return make_sb3_vec_env(cfg.env, n, seed, **kw)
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


def train(cfg: TrainConfig, out: Path, progress: bool = True) -> dict:
    """Train, save and evaluate one run into ``out``; returns the final metrics."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)  # reproducible on CPU
    set_random_seed(cfg.seed)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(yaml.safe_dump(asdict(cfg), sort_keys=False))
    (out / "versions.json").write_text(json.dumps(package_versions(), indent=2))
    venv = make_vec(cfg, cfg.n_envs, cfg.seed)
    # the evaluation env reports the unassisted EMG every step (the callback's eval/emg_change_pct needs it)
    step_emg = {"unassisted_emg": "step"} if cfg.env.startswith("srl_gym/") and accepts_kwarg(cfg.env,
                                                                                              "unassisted_emg") else {}
    eval_env = make_vec(cfg, 1, cfg.seed + 10_000, step_emg)
    if cfg.normalize:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=cfg.hyperparameters.get("gamma", 0.99))
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, training=False)
    model = algo_class(cfg.algo)(cfg.policy, venv, seed=cfg.seed, device=cfg.device, verbose=0,
                                 tensorboard_log=str(out / "tb"), policy_kwargs=cfg.policy_kwargs,
                                 **cfg.hyperparameters)
    bc = None
    if cfg.pretrain == "bc":
        bc = pretrain_from_demos(cfg, model, venv if cfg.normalize else None)
        (out / "bc.json").write_text(json.dumps(bc, indent=2))
    callbacks = CallbackList([
        emg_eval_callback(eval_env=eval_env, n_eval_episodes=cfg.eval_episodes,
                          eval_freq=max(cfg.eval_freq // cfg.n_envs, 1), best_model_save_path=str(out / "best"),
                          log_path=str(out / "eval"), deterministic=True, verbose=0,
                          evaluate_at_start=cfg.pretrain is not None or cfg.residual is not None,
                          callback_on_new_best=SaveBestNormalization(venv, out / "best") if cfg.normalize else None),
        CheckpointCallback(save_freq=max(cfg.checkpoint_freq // cfg.n_envs, 1), save_path=str(out / "checkpoints"),
                           name_prefix="model", save_vecnormalize=cfg.normalize),
    ])
    t0 = time.perf_counter()
    model.learn(total_timesteps=cfg.n_timesteps, callback=callbacks, progress_bar=progress, tb_log_name="run")
    wall = time.perf_counter() - t0
    model.save(out / "model.zip")
    if cfg.normalize:
        from srl_gym.runs import save_normalization

        venv.save(str(out / "vecnormalize.pkl"))  # SB3's format (rl-zoo, VecNormalize.load)
        save_normalization(venv, out / "vecnormalize.npz")  # the same statistics as arrays (loaded without pickle)
    venv.close()
    eval_env.close()
    from srl_gym.evaluate import evaluate_run

    metrics = evaluate_run(out, episodes=cfg.eval_episodes)
    metrics.update({"train_wall_time_s": wall, "train_steps": int(model.num_timesteps),
                    "train_steps_per_s": model.num_timesteps / wall})
    if bc is not None:
        metrics["bc"] = bc
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m srl_gym.train", description=__doc__.splitlines()[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--env", default=DEFAULT_ENV, help="registered env id")
    ap.add_argument("--algo", default="ppo", help=f"one of {', '.join(ALGOS)}")
    ap.add_argument("--config", default=None, help="hyperparameter YAML (default configs/train/<algo>.yaml)")
    ap.add_argument("--n-envs", type=int, default=None, help="parallel envs (default from the config)")
    ap.add_argument("--vec-env", choices=["dummy", "subproc"], default="dummy", help="vectorised env class")
    ap.add_argument("--total-timesteps", type=int, default=None, help="training steps (default from the config)")
    ap.add_argument("--seed", type=int, default=0, help="random seed (CPU runs are reproducible)")
    ap.add_argument("--design", default=None, help="SRL design: preset name or 'l1,l2,l3,l4,c' in metres")
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="env keyword arguments")
    ap.add_argument("--eval-episodes", type=int, default=None,
                    help="episodes per evaluation (default from the config, else 10)")
    ap.add_argument("--eval-freq", type=int, default=None,
                    help="training steps between evaluations (default from the config, else 10000)")
    ap.add_argument("--out", default=None, help="run folder (default runs/<env>_<algo>_s<seed>)")
    ap.add_argument("--residual", type=float, default=None, metavar="SCALE",
                    help="learn a correction of the scripted controller's action (srl_gym.wrappers.Residual; the env "
                         "gets clip(scripted + SCALE * action))")
    ap.add_argument("--pretrain", choices=["bc"], default=None,
                    help="behaviour cloning of the scripted controller into the policy before RL (PPO)")
    ap.add_argument("--demos", type=int, default=None, help="demonstration episodes for --pretrain bc")
    ap.add_argument("--bc-epochs", type=int, default=None, help="passes over the demonstrations (default 20)")
    ap.add_argument("--vec-path", choices=["sb3", "srl"], default="sb3",
                    help="sb3: SB3's make_vec_env; srl: srl_gym.vector (one process, EMG of all copies together)")
    ap.add_argument("--device", default="cpu", help="torch device")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--overwrite", action="store_true", help="replace the run already in --out (refused without)")
    ma = ap.add_argument_group("multi-agent (human + SRL, srl_gym.multiagent.joint_train)")
    ma.add_argument("--multiagent", action="store_true", help="train the human and the SRL with independent PPO")
    ma.add_argument("--task", default="sit_to_stand", help="human_srl_v0 task (with --multiagent)")
    ma.add_argument("--rounds", type=int, default=2, help="alternations SRL -> human (with --multiagent)")
    ma.add_argument("--human-start", default="healthy", help="scripted human of the first SRL phase")
    return ap


def main_multiagent(args: argparse.Namespace) -> int:
    from srl_gym.multiagent.joint_train import train_joint

    steps = int(_given(args.total_timesteps, 20_000))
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


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.multiagent:
        return main_multiagent(args)
    try:
        cfg = build_config(args)
    except SRLGymError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out or f"runs/{cfg.env.split('/')[-1]}_{cfg.algo}_s{cfg.seed}")
    held = [n for n in RUN_FILES if (out / n).exists()]
    if held and not args.overwrite:
        print(f"error: {out} already holds a run ({', '.join(held)}); give another --out, or --overwrite to replace "
              f"it", file=sys.stderr)
        return 2
    metrics = train(cfg, out, progress=not args.no_progress)
    from srl_gym.assistance import format_rate
    print(f"{cfg.env} {cfg.algo} seed {cfg.seed}: {cfg.n_timesteps} steps in {metrics['train_wall_time_s']:.0f} s "
          f"({metrics['train_steps_per_s']:.0f} steps/s); evaluation over {metrics['episodes']} episodes: success "
          f"{format_rate(metrics['success_rate'])}, return {metrics['return_mean']:.2f} ± {metrics['return_std']:.2f}")
    print(f"run saved in {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
