"""Inner loop of the bi-level design study: the learned-performance score of one design on one task.

Four modes (docs/bilevel.md):

- ``conditioned``: one policy trained once (:func:`pretrain`) on ``srl_gym/DesignConditioned-v0`` over uniform
  random designs, evaluated on each proposed design in ``episodes`` deterministic episodes;
- ``finetune``: that policy trained ``finetune_timesteps`` more on the proposed design, then evaluated;
- ``scratch``: a new policy per design with the shipped SB3 config (``configs/train/<algo>.yaml``) and
  ``scratch_timesteps`` (``srl_gym.train.train``), then evaluated;
- ``scripted``: the task's scripted controller (``agents.scripted``), no learning (the control).

Every evaluation is an :class:`InnerJob`; :func:`run_inner_job` runs one in any process (pool or Ray worker),
never raises, and returns a JSON-ready result with status ``ok`` / ``diverged`` / ``failed`` and the reason.
Evaluations go through :func:`srl_gym.evaluate.run_episodes` on the env of :func:`srl_gym.evaluate.open_run`,
so a mode-``conditioned`` score equals ``python -m srl_gym.evaluate RUN --design ... --seed eval_seed``.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from design_loop.tasks import get_score, get_task

#: Per-process caches (a worker keeps its envs and loaded policies between jobs).
_RUNS: dict[str, tuple] = {}
_SCRIPTED: dict[str, object] = {}


def design_string(x) -> str:
    """A design vector as the exact 'l1,l2,l3,l4,c' string of ``--design`` (repr round-trips floats)."""
    return ",".join(repr(float(v)) for v in x)


def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@dataclass(frozen=True)
class InnerJob:
    """One evaluation: design ``x`` on ``task`` in ``mode``; ``key`` identifies its result in the store."""

    task: str
    score: str
    mode: str
    x: tuple[float, ...]
    algo: str
    train_seed: int
    eval_seed: int
    episodes: int
    budget: tuple[tuple[str, int], ...]
    policy: str | None = None  # run folder of the pretrained policy (conditioned / finetune)
    policy_hash: str | None = None  # sha256 of its model.zip (part of the key)
    out_dir: str | None = None  # where finetune / scratch runs are written
    n_envs: int | None = None

    @property
    def key(self) -> str:
        """sha256 over (task, score, mode, exact design, seeds, episodes, budgets, policy hash)."""
        ident = {"task": self.task, "score": self.score, "mode": self.mode, "x": [float(v).hex() for v in self.x],
                 "algo": self.algo if self.mode != "scripted" else None,
                 "train_seed": self.train_seed if self.mode != "scripted" else None,
                 "eval_seed": self.eval_seed, "episodes": self.episodes, "budget": list(self.budget),
                 "policy_hash": self.policy_hash}
        return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:32]

    def to_dict(self) -> dict:
        return asdict(self)


# ------------------------------------------------------------------------------------------ training
def _train_config(env: str, env_kwargs: dict, algo: str, seed: int, timesteps: int, n_envs: int | None,
                  entry_env: str, episodes: int):
    """A ``srl_gym.train.TrainConfig`` with the shipped hyperparameters of ``entry_env``."""
    from srl_gym.train import TrainConfig, load_train_config

    entry = load_train_config(algo, entry_env)
    hyper = dict(entry.get("hyperparameters") or {})
    n = int(n_envs or entry["n_envs"])
    if algo == "ppo":  # a budget smaller than one rollout still trains (one update on what was collected)
        hyper["n_steps"] = int(min(hyper.get("n_steps", 2048), max(timesteps // n, 8)))
        hyper["batch_size"] = int(min(hyper.get("batch_size", 64), hyper["n_steps"] * n))
    return TrainConfig(env=env, algo=algo, n_envs=n, n_timesteps=int(timesteps),
                       policy=entry.get("policy", "MlpPolicy"), normalize=bool(entry.get("normalize", True)),
                       policy_kwargs=dict(entry.get("policy_kwargs") or {}), hyperparameters=hyper,
                       env_kwargs=env_kwargs, seed=int(seed), eval_freq=max(int(timesteps) + 1, 10_000),
                       eval_episodes=int(episodes), checkpoint_freq=max(int(timesteps) + 1, 50_000))


def pretrain(task: str, out: str | os.PathLike, algo: str, seed: int, timesteps: int, n_envs: int | None = None,
             episodes: int = 3) -> dict:
    """Train the design-conditioned policy of ``task`` (uniform random design per episode, normalised design in
    the observation) into run folder ``out``; returns its provenance (path, model hash, versions)."""
    from srl_gym.train import package_versions, train
    from srl_gym.wrappers import WRAPPER_ID

    env_id = get_task(task).env_id
    cfg = _train_config(WRAPPER_ID, {"env_id": env_id, "randomize_design": True}, algo, seed, timesteps, n_envs,
                        env_id, episodes)
    t0 = time.perf_counter()
    train(cfg, Path(out), progress=False)
    return {"policy_path": str(out), "model_hash": file_sha256(Path(out) / "model.zip"), "algo": algo,
            "seed": int(seed), "timesteps": int(timesteps), "wall_time_s": time.perf_counter() - t0,
            "versions": package_versions()}


def _finetune(job: InnerJob, out: Path) -> None:
    """Continue the pretrained policy on design ``job.x`` for the finetune budget; save a run folder in ``out``."""
    import torch
    import yaml
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    from srl_gym.errors import ConfigError
    from srl_gym.runs import NORMALIZATION, load_model, load_normalization, save_normalization
    from srl_gym.train import make_vec

    src = Path(job.policy)
    base = yaml.safe_load((src / "config.yaml").read_text())
    budget = dict(job.budget)["finetune_timesteps"]
    env_kwargs = {**base["env_kwargs"], "randomize_design": False, "design": list(job.x)}
    cfg = _train_config(base["env"], env_kwargs, job.algo, job.train_seed, budget, job.n_envs,
                        get_task(job.task).env_id, job.episodes)
    torch.set_num_threads(1)
    set_random_seed(cfg.seed)
    out.mkdir(parents=True, exist_ok=True)
    venv = make_vec(cfg, cfg.n_envs, cfg.seed)
    if (src / NORMALIZATION).exists():  # arrays only: nothing of the source folder is unpickled
        venv = load_normalization(src / NORMALIZATION, venv)
        venv.training, venv.norm_reward = True, True
    elif (src / "vecnormalize.pkl").exists():
        raise ConfigError(f"{src / 'vecnormalize.pkl'} is a pickle (loading it can run code) and {src} has no "
                          f"{NORMALIZATION}; re-save the run with srl_gym.train")
    model = load_model(base, src / "model.zip", venv, env=venv, device="cpu", seed=cfg.seed)
    model.learn(total_timesteps=budget, progress_bar=False, reset_num_timesteps=True)
    model.save(out / "model.zip")
    if isinstance(venv, VecNormalize):
        save_normalization(venv, out / NORMALIZATION)
        venv.save(str(out / "vecnormalize.pkl"))
    venv.close()
    from dataclasses import asdict as dc_asdict

    (out / "config.yaml").write_text(yaml.safe_dump({**dc_asdict(cfg), "finetuned_from": str(src)}, sort_keys=False))


def _scratch(job: InnerJob, out: Path) -> None:
    from srl_gym.train import train

    env_id = get_task(job.task).env_id
    cfg = _train_config(env_id, {"design": list(job.x)}, job.algo, job.train_seed, dict(job.budget)[
        "scratch_timesteps"], job.n_envs, env_id, job.episodes)
    train(cfg, out, progress=False)


# ------------------------------------------------------------------------------------------ evaluation
def _opened(run_dir: str, x) -> tuple:
    """The cached (cfg, env, vec, policy) of a run folder with design ``x`` installed."""
    from srl_gym.evaluate import open_run

    if run_dir not in _RUNS:
        _RUNS[run_dir] = open_run(run_dir, design_string(x))
    cfg, env, vec, policy = _RUNS[run_dir]
    if not np.array_equal(env.unwrapped.design.to_vector(), np.asarray(x, float)):  # the task env's or the wrapper's
        _set_design(env, x)
    return cfg, env, vec, policy


def _set_design(env, x) -> None:
    from srl_gym.design import SRLDesign

    design = SRLDesign.from_vector(list(x))
    try:
        env.get_wrapper_attr("set_design")(design)  # DesignConditioned (rebuilds or recreates the task env)
    except AttributeError:
        env.unwrapped.set_design(design)


def evaluate_policy_on_design(job: InnerJob, run_dir: str) -> dict:
    """``run_episodes`` of the saved policy in ``run_dir`` on design ``job.x`` (seeds eval_seed + e); ``run_dir`` =
    ``shipped:<name>``: the package's pretrained design-conditioned agent (`srl_gym.pretrained`)."""
    from srl_gym.evaluate import run_episodes

    if run_dir.startswith("shipped:"):
        return evaluate_shipped_on_design(job, run_dir.removeprefix("shipped:"))
    _, env, vec, policy = _opened(run_dir, job.x)
    return run_episodes(env, policy, job.episodes, job.eval_seed, vec=vec)


def evaluate_shipped_on_design(job: InnerJob, name: str) -> dict:
    """The shipped design-conditioned agent ``name`` on design ``job.x`` (its DesignConditioned env, fixed design)."""
    from srl_gym.design import SRLDesign
    from srl_gym.evaluate import ControllerPolicy, run_episodes
    from srl_gym.pretrained import PretrainedAgent, load_agent
    from srl_gym.wrappers import DesignConditioned

    key = "shipped:" + name
    if key not in _RUNS:
        m = PretrainedAgent(name).manifest
        kw = {k: v for k, v in m["env_kwargs"].items() if k not in ("env_id", "randomize_design")}
        env = DesignConditioned(m["env_kwargs"]["env_id"], design=SRLDesign.from_vector(list(job.x)), **kw)
        _RUNS[key] = (env, load_agent(env, name))
    env, agent = _RUNS[key]
    env.set_design(SRLDesign.from_vector(list(job.x)))
    return run_episodes(env, ControllerPolicy(agent), job.episodes, job.eval_seed)


def evaluate_scripted_on_design(job: InnerJob) -> dict:
    """``run_episodes`` of the task's scripted controller on design ``job.x``."""
    from srl_gym.design import SRLDesign
    from srl_gym.evaluate import ControllerPolicy as _ControllerPolicy
    from srl_gym.evaluate import run_episodes, scripted_controller
    from srl_gym.wrappers import DesignConditioned

    env_id = get_task(job.task).env_id
    design = SRLDesign.from_vector(list(job.x))
    if env_id not in _SCRIPTED:
        _SCRIPTED[env_id] = DesignConditioned(env_id, design=design)
    env = _SCRIPTED[env_id]
    env.set_design(design)
    ctrl = _ControllerPolicy(scripted_controller(env.env))  # the task env (its spec names the controller)
    return run_episodes(env, ctrl, job.episodes, job.eval_seed)


def _compact(rep: dict) -> dict:
    """The numbers of a ``run_episodes`` report worth storing (floats, dicts of floats)."""
    keep = ("episodes", "success_rate", "return_mean", "return_std", "returns", "diverged_episodes",
            "emg_change_pct", "distance_mean", "tau_h_sq_mean", "grf_peak")
    return {k: rep[k] for k in keep if k in rep}


def run_inner_job(job: InnerJob) -> dict:
    """Run one evaluation; never raises: failures come back with status ``failed`` and the reason."""
    import torch

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    prov: dict = {"mode": job.mode, "budget": dict(job.budget), "pid": os.getpid()}
    try:
        if job.mode == "scripted":
            rep = evaluate_scripted_on_design(job)
        elif job.mode == "conditioned":
            rep = evaluate_policy_on_design(job, job.policy)
            prov.update(policy_path=job.policy, model_hash=job.policy_hash)
        elif job.mode in ("finetune", "scratch"):
            out = Path(job.out_dir) / job.mode / job.key
            (_finetune if job.mode == "finetune" else _scratch)(job, out)
            rep = evaluate_policy_on_design(job, str(out))
            _RUNS.pop(str(out), None)
            prov.update(policy_path=str(out), model_hash=file_sha256(out / "model.zip"),
                        pretrained_from=job.policy, pretrained_hash=job.policy_hash)
        else:
            raise ValueError(f"unknown inner mode {job.mode!r}")
        score = get_score(job.task, job.score).fn(rep)
        if not np.isfinite(score):
            raise FloatingPointError(f"score {job.score} is {score}")
        n_div = int(rep.get("diverged_episodes", 0))
        status, reason = ("diverged", f"{n_div} of {job.episodes} episodes diverged") if n_div else ("ok", "")
        return {"key": job.key, "status": status, "reason": reason, "score": float(score), "metrics": _compact(rep),
                "provenance": prov, "wall_time": time.perf_counter() - t0}
    except Exception as exc:  # noqa: BLE001 - recorded with its reason; the study goes on with a penalty
        tb = traceback.format_exc(limit=3)
        return {"key": job.key, "status": "failed", "reason": f"{type(exc).__name__}: {exc}"[:500],
                "score": None, "metrics": {"traceback": tb[-2000:]}, "provenance": prov,
                "wall_time": time.perf_counter() - t0}
