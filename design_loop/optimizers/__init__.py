"""Optimisers with one ask/tell API: MSCFA, SCA-HHO, HHO, WOA, AOA and random search (ours); NSGA-II
and PSO (pymoo) and the firefly algorithm (niapy) through thin adapters."""

from __future__ import annotations

import difflib

import numpy as np

from design_loop.optimizers.adapters import NiapyFirefly, PymooNSGA2, PymooPSO
from design_loop.optimizers.base import Optimizer, OptimResult
from design_loop.optimizers.budget import EvaluationBudget
from design_loop.optimizers.mscfa import MSCFA
from design_loop.optimizers.random_search import RandomSearch
from design_loop.optimizers.scahho import HHO, SCAHHO
from design_loop.optimizers.swarm import AOA, WOA

OPTIMIZERS: dict[str, type[Optimizer]] = {
    "mscfa": MSCFA, "scahho": SCAHHO, "hho": HHO, "woa": WOA, "aoa": AOA, "random": RandomSearch,
    "nsga2": PymooNSGA2, "pso": PymooPSO, "firefly": NiapyFirefly,
}
#: Which implementation each name refers to (printed in tables and stored with results).
SOURCES = {
    "mscfa": "srl-gym (Huo et al. 2025, Alg. 1)", "scahho": "srl-gym (Liu et al. 2024)",
    "hho": "srl-gym (Heidari et al. 2019 / Liu eqs. 21-33)", "woa": "srl-gym (Mirjalili & Lewis 2016)",
    "aoa": "srl-gym (Abualigah et al. 2021)", "random": "srl-gym", "nsga2": "pymoo NSGA2",
    "pso": "pymoo PSO", "firefly": "niapy FireflyAlgorithm",
}


def make_optimizer(name: str, n_var: int, xl, xu, pop_size: int, rng: np.random.Generator, max_iter: int = 300,
                   max_evals: int | None = None, **params) -> Optimizer:
    """Build optimiser ``name`` (see :data:`OPTIMIZERS`) with extra keyword parameters; with ``max_evals`` it stops
    after exactly that many evaluations (:class:`~design_loop.optimizers.budget.EvaluationBudget`)."""
    if name not in OPTIMIZERS:
        hint = difflib.get_close_matches(name, list(OPTIMIZERS), n=1)
        extra = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ValueError(f"unknown optimiser {name!r}{extra} (available: {', '.join(OPTIMIZERS)})")
    opt = OPTIMIZERS[name](n_var, xl, xu, pop_size=pop_size, rng=rng, max_iter=max_iter, **params)
    return opt if max_evals is None else EvaluationBudget(opt, max_evals)


__all__ = ["OPTIMIZERS", "SOURCES", "EvaluationBudget", "Optimizer", "OptimResult", "make_optimizer"]
