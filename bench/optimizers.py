"""Optimiser cost on the Huo problem at Pop = 81: MSCFA vs pymoo NSGA-II side by side.

Run: ``.venv/bin/python bench/optimizers.py`` (or ``make bench``). Prints, measured in this run:
  - time per iteration (evaluation + optimiser) of MSCFA and NSGA-II, and their ratio;
  - optimiser overhead per iteration excluding evaluations (on a free objective, 300 iterations);
  - the projected wall time of the full default Table I study (81 x 300, 10 seeds, every algorithm
    of configs/design/huo2025_table1.yaml, equal budgets of 24,300 evaluations each) on 2 worker processes, from the
    measured evaluation rate and optimiser overheads.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from design_loop.compare import CompareConfig  # noqa: E402
from design_loop.optimizers import make_optimizer  # noqa: E402
from design_loop.problems.objectives import huo2025, sphere  # noqa: E402


def _time_iterations(name: str, objective, iters: int, pop: int = 81) -> tuple[float, float, int]:
    kw = {"n_obj": objective.n_obj} if name == "nsga2" else {}
    opt = make_optimizer(name, objective.n_var, objective.xl, objective.xu, pop, np.random.default_rng(0), 300, **kw)
    t_eval = 0.0
    t0 = time.perf_counter()
    while opt.iteration < iters:
        X = opt.ask()
        t1 = time.perf_counter()
        cost, F, _ = objective(X)
        t_eval += time.perf_counter() - t1
        opt.tell(X, cost, F)
    if hasattr(opt, "close"):
        opt.close()
    total = time.perf_counter() - t0
    return total / iters, (total - t_eval) / iters, opt.n_evals


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=4, help="Huo iterations timed per algorithm")
    args = ap.parse_args(argv)
    huo = huo2025()
    free = sphere(5)
    print(f"Huo problem, Pop = 81, {args.iterations} iterations each (single process):")
    rows = {}
    for name in ("mscfa", "nsga2"):
        per_iter, overhead, n = _time_iterations(name, huo, args.iterations)
        rows[name] = per_iter
        print(f"  {name:6s}: {per_iter:6.2f} s per iteration ({n / args.iterations:.0f} evaluations), "
              f"optimiser share {overhead * 1e3:7.1f} ms")
    print(f"  ratio MSCFA / NSGA-II time per iteration = {rows['mscfa'] / rows['nsga2']:.2f}")
    print("optimiser overhead per iteration without evaluations (free objective, Pop = 81, 300 iterations):")
    cfg = CompareConfig.load("huo2025_table1")
    per_eval = {}
    for name in cfg.algorithms:
        per_iter, overhead, n = _time_iterations(name, free, 300 if name != "firefly" else 30)
        per_eval[name] = n / (300 if name != "firefly" else 30)
        print(f"  {name:8s}: {overhead * 1e3:8.2f} ms per iteration ({per_eval[name]:.0f} evaluations)")
    t_eval = rows["mscfa"] / 81  # seconds per design of the batched Huo evaluation
    budget = cfg.pop * cfg.iterations  # equal evaluation budget per run (compare's default)
    total = sum(cfg.seeds * budget * t_eval * (3.0 if a == "firefly" else 1.0) for a in cfg.algorithms) / cfg.workers
    mscfa_only = cfg.seeds * budget * t_eval / cfg.workers
    print(f"projected full Table I study ({len(cfg.algorithms)} algorithms x {cfg.seeds} seeds x {budget:,} "
          f"evaluations) on {cfg.workers} workers: {total / 3600:.1f} h; MSCFA alone: {mscfa_only / 60:.0f} min "
          f"(firefly evaluates one design per call, counted at 3x the batched cost per design)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
