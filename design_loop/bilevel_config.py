"""Configuration of a bi-level design study (``configs/design/bilevel_<task>.yaml``) as frozen dataclasses.

Unknown keys get a "did you mean", strings where numbers belong are rejected (``srl_gym.config``), and every
value outside its allowed range raises :class:`~srl_gym.errors.ConfigError` naming the key, the value and
the range, before anything is trained or written.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

from design_loop.optimizers import OPTIMIZERS
from design_loop.tasks import get_score, get_task
from srl_gym.config import from_mapping, load_yaml, resolve_config_path
from srl_gym.errors import ConfigError

MODES = ("conditioned", "finetune", "scratch", "scripted")
#: Optimisers that use the objective vectors F (needed when ``objective: both``).
MULTI_OBJECTIVE = ("nsga2", "mscfa")


#: Seeds go to ``np.random.seed`` / ``env.reset(seed=...)`` (SB3 and Gymnasium): 0 .. 2**32 - 1.
SEED_MAX = 2**32 - 1


def _at_least(where: str, value, low) -> None:
    if value < low:
        raise ConfigError(f"{where} = {value!r} must be >= {low}")


def _in_range(where: str, value, low, high) -> None:
    if not low <= value <= high:
        raise ConfigError(f"{where} = {value!r} must be in [{low}, {high}]")


@dataclass(frozen=True)
class TaskEntry:
    """One task of the learned score: ``score`` (default: the task's own) times ``weight``."""

    task: str
    weight: float = 1.0
    score: str | None = None
    penalty: float | None = None  # score of a failed / diverged evaluation (default: the score's own)

    def __post_init__(self) -> None:
        get_task(self.task)
        sc = get_score(self.task, self.score)
        if self.weight <= 0:
            raise ConfigError(f"tasks: weight of {self.task} = {self.weight} must be > 0")
        if self.penalty is None and sc.penalty is None:
            raise ConfigError(f"tasks: score {self.score!r} of {self.task} has no natural failure value; give "
                              f"'penalty:' (the score a failed or diverged evaluation gets)")

    @property
    def score_name(self) -> str:
        return self.score or get_task(self.task).default_score

    @property
    def penalty_value(self) -> float:
        return float(self.penalty if self.penalty is not None else get_score(self.task, self.score).penalty)


@dataclass(frozen=True)
class OptimizerConfig:
    name: str = "mscfa"
    pop: int = 8
    iterations: int = 10
    seed: int = 0
    params: MappingProxyType[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        if self.name not in OPTIMIZERS:
            raise ConfigError(f"optimizer.name = {self.name!r} is not one of {list(OPTIMIZERS)}")
        _at_least("optimizer.pop", self.pop, 2)
        _at_least("optimizer.iterations", self.iterations, 1)
        _in_range("optimizer.seed", self.seed, 0, SEED_MAX)
        for k, v in self.params.items():
            if isinstance(v, float) and not math.isfinite(v):
                raise ConfigError(f"optimizer.params.{k} = {v!r} must be a finite number")
        import numpy as np

        from design_loop.optimizers import make_optimizer
        from srl_gym.design import DESIGN_LB, DESIGN_UB

        try:  # unknown or out-of-range optimiser parameters, before anything is written
            opt = make_optimizer(self.name, 5, DESIGN_LB.copy(), DESIGN_UB.copy(), self.pop,
                                 np.random.default_rng(0), self.iterations, **dict(self.params))
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"optimizer {self.name} with params {dict(self.params)}: {exc}") from exc
        if hasattr(opt, "close"):
            opt.close()


@dataclass(frozen=True)
class InnerConfig:
    """How a design gets its learned score (docs/bilevel.md, "inner modes")."""

    mode: Literal["conditioned", "finetune", "scratch", "scripted"] = "conditioned"
    algo: Literal["ppo", "sac", "td3"] = "ppo"
    train_seed: int = 0
    eval_seed: int = 1_000_000  # episode e of every design uses seed eval_seed + e (common random numbers)
    episodes: int = 3
    pretrain_timesteps: int = 200_000  # conditioned / finetune: one policy over randomised designs
    finetune_timesteps: int = 10_000  # finetune: per design, from the pretrained policy
    scratch_timesteps: int = 100_000  # scratch (and the shortlist): per design, shipped SB3 config
    n_envs: int | None = None  # parallel envs of training (default: configs/train/<algo>.yaml)
    pretrained: str | None = None  # a run folder of a design-conditioned policy, or "shipped" (skips pretraining)

    def __post_init__(self) -> None:
        _at_least("inner.episodes", self.episodes, 1)
        _in_range("inner.train_seed", self.train_seed, 0, SEED_MAX)
        _in_range("inner.eval_seed", self.eval_seed, 0, SEED_MAX - self.episodes + 1)  # episode e: eval_seed + e
        if self.pretrained == "shipped":
            if self.mode != "conditioned":
                raise ConfigError(f"inner.pretrained = 'shipped' (the package's design-conditioned agents) serves mode "
                                  f"conditioned only, got mode {self.mode!r}")
        elif self.pretrained is not None and not (Path(self.pretrained) / "model.zip").is_file():
            raise ConfigError(f"inner.pretrained = {self.pretrained!r} is not a run folder (no model.zip in it)")
        for k in ("pretrain_timesteps", "finetune_timesteps", "scratch_timesteps"):
            _at_least(f"inner.{k}", getattr(self, k), 1)
        if self.n_envs is not None:
            _at_least("inner.n_envs", self.n_envs, 1)

    def budget(self, mode: str | None = None) -> dict:
        """The training budgets a result of ``mode`` depends on (part of its key)."""
        mode = mode or self.mode
        return {"conditioned": {"pretrain_timesteps": self.pretrain_timesteps},
                "finetune": {"pretrain_timesteps": self.pretrain_timesteps,
                             "finetune_timesteps": self.finetune_timesteps},
                "scratch": {"scratch_timesteps": self.scratch_timesteps},
                "scripted": {}}[mode]


@dataclass(frozen=True)
class ShortlistConfig:
    """Train from scratch (mode ``scratch``) only the ``top_k`` designs of the cheaper main mode."""

    top_k: int = 0

    def __post_init__(self) -> None:
        _at_least("shortlist.top_k", self.top_k, 0)


@dataclass(frozen=True)
class ExecutionConfig:
    executor: Literal["process", "ray", "serial"] = "process"
    workers: int = 2
    ray_address: str | None = None  # None: a local Ray with ``workers`` CPUs; "auto" or "ray://..." for a cluster
    max_retries: int = 2  # re-runs of an evaluation whose worker died

    def __post_init__(self) -> None:
        _at_least("execution.workers", self.workers, 1)
        _at_least("execution.max_retries", self.max_retries, 0)
        if self.executor == "ray":  # before any folder or store is created
            import importlib.util

            if importlib.util.find_spec("ray") is None:
                raise ConfigError("execution.executor = 'ray' needs Ray, which is not installed: "
                                  "pip install 'srl-gym[ray]'")


@dataclass(frozen=True)
class BilevelConfig:
    study: str
    tasks: tuple[TaskEntry, ...]
    objective: Literal["learned", "static", "both"] = "learned"
    optimizer: OptimizerConfig = field(default_factory=OptimizerConfig)
    inner: InnerConfig = field(default_factory=InnerConfig)
    shortlist: ShortlistConfig = field(default_factory=ShortlistConfig)
    execution: ExecutionConfig = field(default_factory=ExecutionConfig)
    static: str = "huo2025"  # configs/design/<static>.yaml: the Huo Phi the learned score is compared with
    reference_designs: tuple[str, ...] = ("huo2025_optimal", "huo2025_baseline")  # also scored after the loop

    def __post_init__(self) -> None:
        if not self.tasks:
            raise ConfigError("tasks: give at least one task (e.g. [{task: grasp_reach}])")
        names = [t.task for t in self.tasks]
        if len(set(names)) != len(names):
            raise ConfigError(f"tasks: each task at most once, got {names}")
        if self.objective == "both" and self.optimizer.name not in MULTI_OBJECTIVE:
            raise ConfigError(f"objective 'both' needs an optimiser that uses objective vectors "
                              f"({', '.join(MULTI_OBJECTIVE)}), got optimizer.name = {self.optimizer.name!r}")
        if self.inner.pretrained not in (None, "shipped") and len(self.tasks) > 1:
            raise ConfigError(f"inner.pretrained names one run folder; it cannot serve the {len(self.tasks)} tasks "
                              f"{names}")
        from srl_gym.design import SRLDesign

        for d in self.reference_designs:
            SRLDesign.preset(d)
        try:  # an existing configs/design/<static>.yaml, checked before any folder or store is created
            resolve_config_path(self.static, "design")
        except ConfigError as exc:
            raise ConfigError(f"static = {self.static!r}: {exc}") from None

    @classmethod
    def load(cls, name_or_path: str | os.PathLike, overrides: dict | None = None) -> BilevelConfig:
        path = resolve_config_path(name_or_path, "design")
        data = load_yaml(path)
        if "problem" in data and "tasks" not in data:
            raise ConfigError(f"{path} is a static-metrics comparison config (it has 'problem', no 'tasks'): run it "
                              f"with python -m design_loop.compare --config {name_or_path}; design_loop.run takes a "
                              f"bi-level study config (configs/design/bilevel_*.yaml)")
        for k, v in (overrides or {}).items():  # "inner.mode": "scripted" style overrides
            node = data
            parts = k.split(".")
            for p in parts[:-1]:
                node = node.setdefault(p, {})
                if not isinstance(node, dict):
                    raise ConfigError(f"override {k}: {p} is not a mapping in {path}")
            node[parts[-1]] = v
        return from_mapping(cls, data, where=str(path))

    def as_dict(self) -> dict:
        """JSON-ready resolved configuration (saved with the study)."""
        return _plain(self)


def _plain(v):
    if is_dataclass(v):
        return {f.name: _plain(getattr(v, f.name)) for f in fields(v)}
    if isinstance(v, MappingProxyType | dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    return v
