"""One optimisation run stored in a study file, resumable by deterministic replay.

:func:`run_stored` drives ``ask -> evaluate -> tell`` for one (algorithm, variant, seed). Rounds that
are already in the store are not evaluated again: the optimiser, rebuilt with the same seed, asks for
the same points and gets the stored costs (a mismatch means the optimiser or the problem changed and
raises :class:`~design_loop.store.StoreError`). New rounds are evaluated and written atomically.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from design_loop.optimizers import make_optimizer
from design_loop.problems.objectives import Objective
from design_loop.store import StoreError, StudyStore


@dataclass
class RunSummary:
    algorithm: str
    variant: str
    seed: int
    history: list[float]
    x_best: np.ndarray
    f_best: float
    F_best: np.ndarray | None
    n_evals: int
    iterations: int
    time_per_iter_s: float
    replayed_evals: int = 0
    new_evals: int = 0
    extra: dict = field(default_factory=dict)


def seed_sequence(seed: int, algorithm: str, variant: str) -> np.random.Generator:
    """The run's generator: independent streams per (algorithm, variant) for the same seed."""
    tag = [ord(c) for c in f"{algorithm}|{variant}"]
    return np.random.default_rng([int(seed), *tag])


def run_config(objective: Objective, algorithm: str, seed: int, pop: int, iterations: int, variant: str = "",
               params: dict | None = None, config: dict | None = None) -> dict:
    """The configuration stored with a run (a resume must match it; ``StudyStore.find_run`` checks it first)."""
    params = dict(params or {})
    if algorithm == "nsga2":
        params.setdefault("n_obj", objective.n_obj)
    return {"algorithm": algorithm, "variant": variant, "seed": int(seed), "pop": int(pop),
            "iterations": int(iterations), "params": params, "problem": objective.name, **(config or {})}


def run_stored(
    store: StudyStore, study: str, objective: Objective, algorithm: str, seed: int, pop: int, iterations: int,
    variant: str = "", params: dict | None = None, config: dict | None = None, on_iteration=None,
) -> RunSummary:
    """Run (or resume, or read back) one optimiser on ``objective`` and return its summary."""
    cfg = run_config(objective, algorithm, seed, pop, iterations, variant, params, config)
    params = cfg["params"]
    run_id = store.get_or_create_run(study, algorithm, variant, seed, cfg)
    rng = seed_sequence(seed, algorithm, variant)
    opt = make_optimizer(algorithm, objective.n_var, objective.xl, objective.xu, pop, rng, iterations, **params)
    stored = store.stored_evaluations(run_id)
    k, rnd = 0, 0
    replayed = new = 0
    iter_time = 0.0
    times: dict[int, float] = {it: wt for it, _, _, _, wt in store.iterations(run_id)}
    try:
        while not opt.done(iterations):
            t0 = time.perf_counter()
            X = opt.ask()
            n = len(X)
            it_before = opt.iteration
            if k < len(stored):
                block = stored[k : k + n]
                if len(block) != n or not np.array_equal(np.stack([b.x for b in block]), X):
                    raise StoreError(
                        f"replay of run {run_id} ({algorithm}, seed {seed}) diverged at evaluation {k}: the optimiser "
                        f"asked for other points than the stored run (changed code or non-deterministic optimiser)"
                    )
                cost = np.array([b.cost for b in block])
                F = None if block[0].objectives is None else np.stack([b.objectives for b in block])
                opt.tell(X, cost, F)
                replayed += n
            else:
                cost, F, status = objective(X)
                opt.tell(X, cost, F)
                iter_time += time.perf_counter() - t0
                done_it = None
                if opt.iteration > it_before:
                    done_it = (opt.iteration, opt.f_best, opt.x_best, opt.n_evals, iter_time)
                    times[opt.iteration] = iter_time
                store.write_round(run_id, k, it_before, rnd, X, cost, F, status, time.perf_counter() - t0, done_it)
                new += n
            k += n
            rnd = 0 if opt.iteration > it_before else rnd + 1
            if opt.iteration > it_before:
                iter_time = 0.0
                if on_iteration is not None:
                    on_iteration(opt.iteration, k, replayed)  # iteration, evaluations so far, of them replayed
    finally:
        if hasattr(opt, "close"):
            opt.close()
    if store.run_status(run_id) != "complete":
        store.finish_run(run_id)
    res = opt.result()
    t_iter = float(np.mean(list(times.values()))) if times else 0.0
    extra = objective.describe(res.x_best) if objective.describe is not None else {}
    return RunSummary(algorithm, variant, int(seed), res.history, res.x_best, res.f_best, res.F_best, res.n_evals,
                      res.n_iter, t_iter, replayed, new, extra)


def convergence_iteration(history: list[float], threshold: float | None = None, rel_tol: float = 0.01) -> int | None:
    """First iteration (1-based) whose best-so-far cost is <= ``threshold`` (Huo Table I: "stably below",
    and the best-so-far never rises), or, without a threshold, within ``rel_tol`` of the run's final best."""
    h = np.asarray(history, dtype=float)
    if h.size == 0:
        return None
    if threshold is None:
        final = h[-1]
        threshold = final + rel_tol * abs(final)
    hit = np.flatnonzero(h <= threshold)
    return int(hit[0]) + 1 if hit.size else None
