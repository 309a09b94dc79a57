"""Hyperparameter search with Optuna for ``python -m srl_gym.train -optimize`` (rl-baselines3-zoo's flags).

Each trial is one ``srl_gym.train`` run of the configuration given on the command line with sampled PPO
hyperparameters (`sample_ppo_params`), ``-n`` steps long, in ``<out>/trials/<number>``. The periodic evaluation
(``--n-evaluations`` of them, ``--eval-episodes`` episodes on the training's evaluation seeds) reports its mean return
to the pruner; a trial that is not pruned is scored at the end on separate validation episodes (seeds
20,000 + e, the ones `srl_gym.pretrained` selects checkpoints on; never the evaluation seeds 1,000,000 + e the
baselines report) by the task score (`srl_gym.rollout.task_score`, its direction from `TASK_SCORES`; a wrapper id such
as DesignConditioned-v0 by the score of the task it wraps, `task_env_id`) or, with
``--objective return``, by the mean return. Written to ``<out>``: the study (an Optuna journal file, so a second
call with the same ``--out`` continues it, as rl-zoo does with ``--storage``), ``report.csv`` (every trial: number,
state, value, parameters, steps, wall time) and ``best.yml`` (the best trial's entry in rl-zoo's format, usable as
``-conf``). With ``--enqueue-config`` the first trial trains the configuration's own values (`enqueue_start`), so
the report shows where the search started. Trials run one after another on one process per ``--n-jobs`` worker,
worker k's sampler seeded with seed + k (so the workers propose different parameters); a trial's training is
deterministic given its parameters and seed, but with ``--n-jobs`` > 1 which parameters the sampler proposes depends
on the order in which trials finish.
"""

from __future__ import annotations

import csv
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, replace
from pathlib import Path

import yaml

from srl_gym.errors import ConfigError

SAMPLERS = ("tpe", "random")
PRUNERS = ("median", "halving", "none")
OBJECTIVES = ("score", "return")  # or a key of the evaluation report, dotted for a nested one
DIRECTIONS = ("maximize", "minimize")
#: validation episodes' first seed (apart from training 0.., evaluation during training 10,000 + seed and the
#: reported evaluation 1,000,000 + e)
VALIDATION_SEED = 20_000
#: net_arch choices by name (the name is what Optuna stores)
NET_ARCH = {"small": [64, 64], "medium": [128, 128], "large": [256, 256]}


#: the searched values: name -> ("cat", choices) or ("log" / "float", low, high); rl-zoo's PPO sampler, narrowed to
#: the budgets of 2 cores. net_arch and log_std_init go to policy_kwargs, residual is the correction's scale.
SPACE = {
    "n_steps": ("cat", [256, 512, 1024, 2048]),
    "batch_size": ("cat", [64, 128, 256]),
    "n_epochs": ("cat", [3, 5, 10]),
    "learning_rate": ("log", 1e-5, 1e-3),
    "gamma": ("cat", [0.95, 0.98, 0.99, 0.995]),
    "gae_lambda": ("cat", [0.9, 0.95, 0.98]),
    "clip_range": ("cat", [0.05, 0.1, 0.2, 0.3]),
    "ent_coef": ("log", 1e-8, 1e-2),
    "net_arch": ("cat", list(NET_ARCH)),
    "log_std_init": ("float", -3.0, -0.5),
    "residual": ("cat", [0.05, 0.1, 0.2]),
}
_POLICY_KEYS = ("net_arch", "log_std_init")


def searched(cfg, fixed: set[str]) -> list[str]:
    """The names the search samples: `SPACE` without what the command line fixed (``-params`` keys, a
    ``policy_kwargs`` override fixes net_arch and log_std_init, ``--residual``) and without ``residual`` for a run
    that is not residual."""
    return [k for k in SPACE if k not in fixed and (k != "residual" or cfg.residual is not None)]


def sample_ppo_params(trial, cfg, fixed: set[str] = frozenset()) -> dict:
    """One trial's entry overrides (``hyperparameters``, ``policy_kwargs``, ``residual``) for the searched names;
    the batch is capped at one rollout (n_steps x n_envs)."""
    values = {}
    for name in searched(cfg, fixed):
        kind, *args = SPACE[name]
        if kind == "cat":
            values[name] = trial.suggest_categorical(name, args[0])
        else:
            values[name] = trial.suggest_float(name, *args, log=kind == "log")
    return entry_overrides(cfg, values)


def entry_overrides(cfg, values: dict) -> dict:
    """Sampled values (Optuna's names and stored choices) as entry overrides: ``hyperparameters``,
    ``policy_kwargs`` (net_arch by name), ``residual``; the batch capped at one rollout (n_steps x n_envs)."""
    out: dict = {"hyperparameters": {}, "policy_kwargs": {}}
    for name, v in values.items():
        if name == "residual":
            out["residual"] = v
        elif name in _POLICY_KEYS:
            out["policy_kwargs"][name] = NET_ARCH[v] if name == "net_arch" else v
        else:
            out["hyperparameters"][name] = v
    hyper = {**cfg.hyperparameters, **out["hyperparameters"]}
    if "batch_size" in hyper and "n_steps" in hyper:  # PPO needs a minibatch inside one rollout
        out["hyperparameters"]["batch_size"] = min(hyper["batch_size"], hyper["n_steps"] * cfg.n_envs)
    return out


def start_params(cfg, fixed: set[str] = frozenset()) -> tuple[dict, list[str]]:
    """The configuration's own values of the searched names, as Optuna parameters (``--enqueue-config``: the first
    trial trains the starting configuration, so a search reports its start under the same budget and validation
    episodes). A name the config leaves unset takes SB3's PPO default; a float outside its range is clamped to it and
    a value that is not one of the choices is left to the sampler; both are listed in the returned notes."""
    import inspect

    from stable_baselines3 import PPO

    defaults = {k: v.default for k, v in inspect.signature(PPO.__init__).parameters.items()
                if v.default is not inspect.Parameter.empty}
    policy_kwargs = {"net_arch": [64, 64], "log_std_init": 0.0, **cfg.policy_kwargs}  # SB3's MlpPolicy defaults
    net_names = {tuple(v): k for k, v in NET_ARCH.items()}
    params, notes = {}, []
    for name in searched(cfg, fixed):
        if name == "residual":
            value = cfg.residual
        elif name == "net_arch":
            arch = policy_kwargs["net_arch"]
            value = net_names.get(tuple(arch)) if isinstance(arch, (list, tuple)) else None
            if value is None:
                notes.append(f"net_arch {arch!r} is not one of {NET_ARCH}: sampled")
                continue
        elif name in _POLICY_KEYS:
            value = policy_kwargs[name]
        else:
            value = cfg.hyperparameters.get(name, defaults.get(name))
        kind, *args = SPACE[name]
        if kind == "cat":
            if value not in args[0]:
                notes.append(f"{name} {value!r} is not one of {args[0]}: sampled")
                continue
        else:
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                notes.append(f"{name} {value!r} is not a number: sampled")
                continue
            low, high = args
            clamped = min(max(float(value), low), high)
            if clamped != value:
                notes.append(f"{name} {value!r} outside [{low:g}, {high:g}]: {clamped:g}")
            value = clamped
        params[name] = value
    return params, notes


def enqueue_start(study, cfg, fixed: set[str] = frozenset()) -> dict | None:
    """Queue the configuration's own values (`start_params`) as the study's next trial, unless a trial of them is
    already in the study; returns the queued parameters (None if there was one)."""
    if any("start_config" in t.user_attrs for t in study.get_trials(deepcopy=False)):
        return None
    params, notes = start_params(cfg, fixed)
    study.enqueue_trial(params, user_attrs={"start_config": "; ".join(notes) or "exact"})
    return params


def make_sampler(name: str, seed: int, n_startup_trials: int):
    import optuna

    if name == "tpe":
        return optuna.samplers.TPESampler(n_startup_trials=n_startup_trials, seed=seed)
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    raise ConfigError(f"--sampler must be one of {', '.join(SAMPLERS)}, got {name!r}")


def make_pruner(name: str, n_startup_trials: int, n_evaluations: int):
    import optuna

    if name == "median":  # rl-zoo: no pruning during the first third of the evaluations
        return optuna.pruners.MedianPruner(n_startup_trials=n_startup_trials, n_warmup_steps=n_evaluations // 3)
    if name == "halving":
        return optuna.pruners.SuccessiveHalvingPruner(min_resource=1, reduction_factor=4)
    if name == "none":
        return optuna.pruners.NopPruner()
    raise ConfigError(f"--pruner must be one of {', '.join(PRUNERS)}, got {name!r}")


def report_value(report: dict, key: str) -> float | None:
    """``key`` of an evaluation report, dotted for a nested value (``emg_change_vs_no_device_pct.soleus_l``)."""
    v = report
    for part in key.split("."):
        if not isinstance(v, dict) or part not in v:
            return None
        v = v[part]
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _numeric_keys(report: dict, prefix: str = "") -> list[str]:
    out = []
    for k, v in report.items():
        if isinstance(v, dict):
            out += _numeric_keys(v, f"{prefix}{k}.")
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out.append(prefix + k)
    return out


def check_objective(cfg, objective: str, direction: str | None) -> None:
    """A report key as the objective must be one the env's evaluation reports (checked on one episode of its
    scripted controller) and comes with a direction; ``score`` / ``return`` have theirs."""
    if objective in OBJECTIVES:
        if direction is not None:
            raise ConfigError(f"--direction is for a report key as --objective; {objective!r} has its own direction")
        return
    if direction not in DIRECTIONS:
        raise ConfigError(f"--objective {objective!r} (a report key) needs --direction {' or '.join(DIRECTIONS)}, got "
                          f"{direction!r}")
    from srl_gym.evaluate import evaluate_controller

    rep = evaluate_controller(cfg.env, 1, env_kwargs=cfg.env_kwargs or None)
    if report_value(rep, objective) is None:
        keys = _numeric_keys({k: v for k, v in rep.items() if k not in ("files", "per_episode")})
        import difflib

        hint = difflib.get_close_matches(objective, keys, n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ConfigError(f"--objective must be score, return or a numeric key of {cfg.env}'s evaluation report, got "
                          f"{objective!r}{extra} (keys: {', '.join(keys)})")


def check_options(cfg, n_trials: int, n_evaluations: int, n_jobs: int, sampler: str, pruner: str,
                  objective: str, n_startup_trials: int, direction: str | None = None) -> None:
    """Every search option checked before anything is written."""
    if cfg.algo != "ppo":
        raise ConfigError(f"-optimize samples PPO hyperparameters; --algo {cfg.algo!r} is not supported")
    for flag, value, low in (("--n-trials", n_trials, 1), ("--n-evaluations", n_evaluations, 1),
                             ("--n-jobs", n_jobs, 1), ("--n-startup-trials", n_startup_trials, 0)):
        if value < low:
            raise ConfigError(f"{flag} must be >= {low}, got {value}")
    if cfg.n_timesteps < n_evaluations:
        raise ConfigError(f"-n {cfg.n_timesteps}: fewer steps than --n-evaluations {n_evaluations}")
    make_sampler(sampler, 0, n_startup_trials)
    make_pruner(pruner, n_startup_trials, n_evaluations)
    check_objective(cfg, objective, direction)


def trial_objective(cfg, entry: dict, out: Path, trial, n_evaluations: int, episodes: int, objective: str,
                    direction: str | None = None):
    """Train one trial's configuration into ``out``, report the periodic evaluations' mean return to ``trial``
    (pruned: `optuna.TrialPruned`), then the objective on the validation episodes (maximised: a minimised one
    negated) and the task score beside it."""
    import optuna
    from stable_baselines3.common.callbacks import BaseCallback

    from srl_gym.evaluate import evaluate_run
    from srl_gym.rollout import TASK_SCORES, task_env_id, task_score
    from srl_gym.train import train

    class ReportToTrial(BaseCallback):
        """After each periodic evaluation: its mean return to the trial; stop the training if pruned."""

        def __init__(self):
            super().__init__()
            self.step = 0
            self.pruned = False

        def _on_step(self) -> bool:
            self.step += 1
            trial.report(float(self.parent.last_mean_reward), self.step)
            self.pruned = trial.should_prune()
            return not self.pruned

    tcfg = replace(cfg, hyperparameters={**cfg.hyperparameters, **entry["hyperparameters"]},
                   policy_kwargs={**cfg.policy_kwargs, **entry["policy_kwargs"]},
                   residual=entry.get("residual", cfg.residual),
                   eval_freq=max(cfg.n_timesteps // n_evaluations, 1), checkpoint_freq=-1)
    report = ReportToTrial()
    t0 = time.perf_counter()
    metrics = train(tcfg, out, progress=False, after_eval=report, final_eval=False)
    if metrics.get("interrupted"):  # Ctrl-C: train() saved what it had; the trial fails, the search stops
        raise KeyboardInterrupt
    trial.set_user_attr("train_steps", int(metrics["train_steps"]))
    trial.set_user_attr("wall_s", time.perf_counter() - t0)
    if report.pruned:
        raise optuna.TrialPruned()
    rep = evaluate_run(out, episodes=episodes, seed=VALIDATION_SEED)
    scored = task_env_id(cfg.env, cfg.env_kwargs)  # a wrapper (DesignConditioned-v0) is judged by its task's score
    score = task_score(scored, rep)
    trial.set_user_attr("return_mean", float(rep["return_mean"]))
    trial.set_user_attr("success_rate", rep.get("success_rate"))
    if score is not None:
        trial.set_user_attr("task_score", score)
    if objective not in OBJECTIVES:
        value = report_value(rep, objective)
        if value is None:
            raise ConfigError(f"trial {trial.number}: the evaluation report has no {objective!r}")
        trial.set_user_attr("objective_value", value)
        return value if direction == "maximize" else -value
    if objective == "return" or score is None:
        return float(rep["return_mean"])
    higher_is_better = TASK_SCORES[scored][1]
    return score if higher_is_better else -score


def _direction_note(env_id: str, objective: str, direction: str | None = None) -> str:
    from srl_gym.rollout import TASK_SCORES

    if objective not in OBJECTIVES:
        return f"{objective} on the validation episodes" + (" (negated: minimised)" if direction == "minimize" else "")
    if objective == "return" or env_id not in TASK_SCORES:
        return "mean return on the validation episodes"
    label, higher = TASK_SCORES[env_id]
    return f"{label} on the validation episodes" + ("" if higher else " (negated: lower is better)")


def _worker(cfg_dict: dict, out: str, study_name: str, fixed: list[str], n_trials: int, n_evaluations: int,
            episodes: int, objective: str, direction: str | None, sampler: str, pruner: str,
            n_startup_trials: int, worker: int = 0) -> None:
    """One process of the search: ``n_trials`` trials of the shared study. Worker k's sampler is seeded with the
    configuration's seed + k: with one seed for all, every worker proposed the same parameters (two workers trained
    identical trials 1 and 2)."""
    import optuna
    import torch

    from srl_gym.train import TrainConfig

    torch.set_num_threads(1)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    cfg = TrainConfig(**cfg_dict)
    study = load_study(Path(out), study_name, sampler, pruner, cfg.seed + worker, n_startup_trials, n_evaluations)

    def objective_fn(trial):
        entry = sample_ppo_params(trial, cfg, set(fixed))
        return trial_objective(cfg, entry, Path(out) / "trials" / str(trial.number), trial, n_evaluations, episodes,
                               objective, direction)

    study.optimize(objective_fn, n_trials=n_trials, catch=(ConfigError,))


def load_study(out: Path, study_name: str, sampler: str, pruner: str, seed: int, n_startup_trials: int,
               n_evaluations: int):
    """The study in ``out/study.journal`` (created, or continued if it exists), maximised."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    storage = JournalStorage(JournalFileBackend(str(out / "study.journal")))
    return optuna.create_study(study_name=study_name, storage=storage, load_if_exists=True, direction="maximize",
                               sampler=make_sampler(sampler, seed, n_startup_trials),
                               pruner=make_pruner(pruner, n_startup_trials, n_evaluations))


def best_entry(cfg, trial) -> dict:
    """The trial's whole configuration (the searched values over the fixed ones) as an rl-zoo entry: the
    hyperparameters at the top level, ``policy_kwargs`` as a Python string."""
    p = trial.params
    over = entry_overrides(cfg, p)
    hyper = {**cfg.hyperparameters, **over["hyperparameters"]}
    entry = {"n_timesteps": int(cfg.n_timesteps), "policy": cfg.policy, "n_envs": int(cfg.n_envs),
             "normalize": bool(cfg.normalize)}
    if cfg.normalize_kwargs:
        entry["normalize"] = repr({"norm_obs": True, "norm_reward": True, **cfg.normalize_kwargs})
    residual = p.get("residual", cfg.residual)
    if residual is not None:
        entry["residual"] = float(residual)
    if cfg.pretrain:
        entry.update({"pretrain": cfg.pretrain, "demos": int(cfg.demos), "bc_epochs": int(cfg.bc_epochs)})
    if cfg.env_kwargs:
        entry["env_kwargs"] = dict(cfg.env_kwargs)
    entry.update({k: (float(v) if isinstance(v, float) else v) for k, v in hyper.items()})
    policy_kwargs = {**cfg.policy_kwargs, **over["policy_kwargs"]}
    if policy_kwargs:
        entry["policy_kwargs"] = "dict(" + ", ".join(f"{k}={v!r}" for k, v in policy_kwargs.items()) + ")"
    return entry


def write_report(study, cfg, out: Path, objective: str, direction: str | None = None) -> dict:
    """``report.csv`` of every trial and ``best.yml`` of the best one; returns a summary."""
    import optuna

    from srl_gym.rollout import task_env_id

    trials = sorted(study.get_trials(deepcopy=False), key=lambda t: t.number)
    names = sorted({k for t in trials for k in t.params})
    attrs = ["objective_value", "task_score", "return_mean", "success_rate", "train_steps", "wall_s", "start_config"]
    with open(out / "report.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["number", "state", "value", *names, *attrs])
        for t in trials:
            value = t.value if t.state == optuna.trial.TrialState.COMPLETE else ""  # a pruned trial's: a return
            w.writerow([t.number, t.state.name, value,
                        *[t.params.get(n, "") for n in names], *[t.user_attrs.get(a, "") for a in attrs]])
    done = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
    summary = {"trials": len(trials), "complete": len(done),
               "pruned": sum(t.state == optuna.trial.TrialState.PRUNED for t in trials),
               "failed": sum(t.state == optuna.trial.TrialState.FAIL for t in trials),
               "objective": _direction_note(task_env_id(cfg.env, cfg.env_kwargs), objective, direction)}
    if done:
        best = study.best_trial
        entry = best_entry(cfg, best)
        header = (f"# Best of {len(done)} complete trials ({summary['pruned']} pruned) of srl_gym.train -optimize, "
                  f"trial {best.number}: objective {best.value:.6g} ({summary['objective']}).\n"
                  f"# Use it with: python -m srl_gym.train --env {cfg.env} -conf {out / 'best.yml'}\n")
        (out / "best.yml").write_text(header + yaml.safe_dump({cfg.env: entry}, sort_keys=False))
        summary.update({"best_trial": best.number, "best_value": best.value, "best_params": best.params,
                        "best_user_attrs": best.user_attrs, "best_run": str(out / "trials" / str(best.number))})
    start = [t for t in trials if "start_config" in t.user_attrs]
    if start:
        summary.update({"start_trial": start[0].number, "start_state": start[0].state.name,
                        "start_value": start[0].value if start[0].state == optuna.trial.TrialState.COMPLETE else None})
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    return summary


def optimize(cfg, out: Path, n_trials: int = 10, n_evaluations: int = 4, episodes: int = 10, n_jobs: int = 1,
             sampler: str = "tpe", pruner: str = "median", n_startup_trials: int = 5, objective: str = "score",
             study_name: str | None = None, fixed: set[str] = frozenset(), direction: str | None = None,
             enqueue_config: bool = False) -> dict:
    """Run ``n_trials`` more trials of the study in ``out`` (split over ``n_jobs`` processes) and write the report.
    ``fixed``: names of `SPACE` the command line set, held at the config's value instead of searched;
    ``enqueue_config``: a new study's trial 0 trains the configuration's own values (`start_params`)."""
    check_options(cfg, n_trials, n_evaluations, n_jobs, sampler, pruner, objective, n_startup_trials, direction)
    out.mkdir(parents=True, exist_ok=True)
    name = study_name or f"{cfg.env.split('/')[-1]}_{cfg.algo}"
    spec = out / "search.json"
    this = {"config": asdict(cfg), "n_evaluations": n_evaluations, "episodes": episodes, "objective": objective,
            "direction": direction, "study_name": name, "searched": searched(cfg, fixed)}
    if spec.is_file():
        old = json.loads(spec.read_text())
        if old != json.loads(json.dumps(this)):
            raise ConfigError(f"{out} holds a search with other settings ({spec}); give another --out to start a new "
                              f"one (a search continues only with the same configuration, budget and objective)")
    else:
        spec.write_text(json.dumps(this, indent=2))
    if enqueue_config:
        enqueue_start(load_study(out, name, sampler, pruner, cfg.seed, n_startup_trials, n_evaluations), cfg, fixed)
    per = [n_trials // n_jobs + (1 if i < n_trials % n_jobs else 0) for i in range(n_jobs)]
    args = (asdict(cfg), str(out), name, sorted(fixed))
    rest = (n_evaluations, episodes, objective, direction, sampler, pruner, n_startup_trials)
    try:
        if n_jobs == 1:
            _worker(*args, n_trials, *rest)
        else:
            with ProcessPoolExecutor(n_jobs) as pool:
                for f in [pool.submit(_worker, *args, k, *rest, w) for w, k in enumerate(per) if k > 0]:
                    f.result()
    finally:  # also after Ctrl-C: the report holds every trial finished so far
        study = load_study(out, name, sampler, pruner, cfg.seed, n_startup_trials, n_evaluations)
        summary = write_report(study, cfg, out, objective, direction)
    return summary


def format_summary(summary: dict, out: Path) -> str:
    lines = [f"{summary['trials']} trials ({summary['complete']} complete, {summary['pruned']} pruned, "
             f"{summary['failed']} failed); objective: {summary['objective']}"]
    if "best_trial" in summary:
        params = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) and not math.isnan(v) else f"{k}={v}"
                           for k, v in summary["best_params"].items())
        lines.append(f"best trial {summary['best_trial']}: {summary['best_value']:.6g} ({params})")
        lines.append(f"best configuration: {out / 'best.yml'}; its run: {summary['best_run']}; every trial: "
                     f"{out / 'report.csv'}")
    if "start_trial" in summary:
        value = summary["start_value"]
        lines.append(f"the starting configuration (trial {summary['start_trial']}): "
                     + (f"{value:.6g}" if value is not None else summary["start_state"].lower()))
    return "\n".join(lines)
