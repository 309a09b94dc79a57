"""Tasks of the bi-level design loop: which env a design is scored on and how (one dict entry per task).

A *learned-performance score* is computed from the output of :func:`srl_gym.evaluate.run_episodes` over a
few deterministic episodes of one design; higher is better. Each score declares the value a failed or
diverged evaluation gets (its penalty) when one is natural; scores without one need ``penalty`` in the
study config. Adding a task is one entry of :data:`TASKS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from srl_gym.errors import ConfigError


def success_rate(rep: dict) -> float:
    """Fraction of episodes ending with ``info["is_success"]``."""
    return float(rep["success_rate"])


def return_mean(rep: dict) -> float:
    """Mean undiscounted episode return."""
    return float(rep["return_mean"])


def emg_reduction(prefix: str | tuple[str, ...]) -> Callable[[dict], float]:
    """% reduction of the EMG proxy of the muscle groups named ``prefix*`` (one prefix or several; mean over
    both sides) against the unassisted reference of the same episodes (the human alone at the same states)."""
    prefixes = (prefix,) if isinstance(prefix, str) else tuple(prefix)

    def score(rep: dict) -> float:
        ch = [v for k, v in rep.get("emg_change_pct", {}).items() if k.startswith(prefixes) and v is not None]
        if not ch:
            raise ValueError(f"the evaluation has no EMG proxy for muscle groups {'*, '.join(prefixes)}*")
        return -float(np.mean(ch))

    score.__name__ = "emg_reduction_" + "_".join(prefixes)
    return score


def stance_overlap(rep: dict) -> float:
    """Mean fraction of steps whose SRL foot contact matches the followed leg's (GaitFollow-v0)."""
    return float(rep["stance_overlap"])


@dataclass(frozen=True)
class Score:
    fn: Callable[[dict], float]
    penalty: float | None  # value of a failed / diverged evaluation; None: the study config must give one
    unit: str


@dataclass(frozen=True)
class Task:
    env_id: str
    scores: MappingProxyType  # name -> Score
    default_score: str
    description: str


TASKS: MappingProxyType[str, Task] = MappingProxyType({
    "grasp_reach": Task("srl_gym/GraspReach-v0", MappingProxyType({
        "success_rate": Score(success_rate, 0.0, "fraction"),
        "return_mean": Score(return_mean, None, "reward"),
    }), "success_rate", "GraspReach success rate"),
    "sit_to_stand": Task("srl_gym/SitToStand-v0", MappingProxyType({
        "emg_reduction_pct": Score(emg_reduction("vastus_lateralis"), 0.0, "%"),
        "success_rate": Score(success_rate, 0.0, "fraction"),
        "return_mean": Score(return_mean, None, "reward"),
    }), "emg_reduction_pct", "sit-to-stand vastus lateralis EMG-proxy reduction vs unassisted"),
    "gait": Task("srl_gym/GaitFollow-v0", MappingProxyType({
        "calf_emg_reduction_pct": Score(emg_reduction(("soleus", "medial_gastrocnemius")), 0.0, "%"),
        "stance_overlap": Score(stance_overlap, 0.0, "fraction"),
        "success_rate": Score(success_rate, 0.0, "fraction"),
        "return_mean": Score(return_mean, None, "reward"),
    }), "calf_emg_reduction_pct", "treadmill gait: calf (soleus, medial gastrocnemius) EMG-proxy reduction"),
})


def get_task(name: str) -> Task:
    if name not in TASKS:
        import difflib

        hint = difflib.get_close_matches(name, list(TASKS), n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ConfigError(f"unknown task {name!r}{extra} (available: {', '.join(TASKS)})")
    return TASKS[name]


def get_score(task: str, score: str | None) -> Score:
    t = get_task(task)
    name = score or t.default_score
    if name not in t.scores:
        raise ConfigError(f"task {task!r} has no score {name!r} (available: {', '.join(t.scores)})")
    return t.scores[name]


def score_label(mode: str) -> str:
    """What a study's score is called in its output: a scripted controller's score is not a learned one."""
    return "scripted-controller score" if mode == "scripted" else "learned score"
