"""Static-metric throughput: the full Phi (10,000 points per workspace, both modes, F_H) on one core.

Run: ``.venv/bin/python bench/static_metrics.py`` (or ``make bench``). Prints, measured in this run:
  - designs/s of SRLDesignProblem.evaluate (default reading) over populations of 81 (one MSCFA iteration);
    target >= 270 designs/s, so Huo Table I (8 algorithms x 10 seeds x 300 iterations x 81 designs = 1.94 M
    evaluations) takes <= 1 h on 2 cores;
  - the share of time per stage: FK (affine workspaces of both modes), floor rule, MVEE (core sets + batched
    interior point, both modes), F_H, the rest (similarity indices, f6, f7, Phi); joint sampling and the reference
    workspaces happen once per problem and are reported separately;
  - the issue-3 pipeline on the same designs (per-design product-of-exponentials, Qhull hull + Todd-Yildirim + polish
    per set) and the ratio of the two.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # single process, single core
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from design_loop.problems import SRLDesignProblem  # noqa: E402
from design_loop.problems.fast_workspace import mvee_population  # noqa: E402
from srl_gym.ellipsoid import mvee_batch  # noqa: E402
from srl_gym.workspace import sagittal, srl_workspace  # noqa: E402

TABLE1_EVALS = 8 * 10 * 300 * 81


def _stages(problem: SRLDesignProblem, X: np.ndarray) -> dict[str, float]:
    L = X[:, :4]
    tol = problem.config.workspace.mvee_tol
    t = {}
    t0 = time.perf_counter()
    pu, pl = problem.ws_upper.points(L), problem.ws_lower.points(L)
    t["FK"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    vu, vl = problem.ws_upper.reachable(L), problem.ws_lower.reachable(L)
    t["floor rule"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    mvee_population(pu, vu, tol)
    mvee_population(pl, vl, tol)
    t["MVEE (core sets + interior point)"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    problem.braced_force(X)
    t["F_H"] = time.perf_counter() - t0
    return t


def _issue3_pipeline(problem: SRLDesignProblem, X: np.ndarray) -> float:
    """Workspaces and ellipsoids as issue #3 computed them (srl_gym.workspace + srl_gym.ellipsoid)."""
    ws = problem.config.workspace
    t0 = time.perf_counter()
    up = srl_workspace(X, problem.structure, problem.human, "upper", ws.n_samples, ws.seed, ws.floor)
    lo = srl_workspace(X, problem.structure, problem.human, "lower", ws.n_samples, ws.seed, ws.floor)
    mvee_batch([up.design_points(d) for d in range(len(X))], tol=ws.mvee_tol)
    mvee_batch([sagittal(lo.design_points(d)) for d in range(len(X))], tol=ws.mvee_tol)
    problem.braced_force(X)
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=5, help="81-design populations to time")
    ap.add_argument("--config", default="huo2025", help="reading (configs/design/)")
    args = ap.parse_args(argv)
    if args.iterations < 1:
        raise SystemExit(f"--iterations must be >= 1, got {args.iterations}")

    t0 = time.perf_counter()
    problem = SRLDesignProblem(args.config)
    t_setup = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    problem.evaluate(rng.uniform(problem.xl, problem.xu, (81, 5)))  # warm-up
    pops = [rng.uniform(problem.xl, problem.xu, (81, 5)) for _ in range(args.iterations)]
    total, stages, old = [], {}, []
    for X in pops:
        t0 = time.perf_counter()
        problem.evaluate(X)
        total.append(time.perf_counter() - t0)
        for k, v in _stages(problem, X).items():
            stages.setdefault(k, []).append(v)
        old.append(_issue3_pipeline(problem, X))
    t_iter = float(np.median(total))
    rate = 81 / t_iter
    print(f"full Phi, reading {problem.config.name!r} (num(W) = {problem.config.workspace.n_samples}, both modes, "
          f"F_H along {problem.force_model.postures}), one core:")
    print(f"  one 81-design population: {t_iter:6.3f} s (median of {args.iterations})")
    print(f"  throughput              : {rate:6.1f} designs/s    target >= 270")
    print(f"  Huo Table I ({TABLE1_EVALS / 1e6:.2f} M evaluations) on 2 cores: {TABLE1_EVALS / rate / 2 / 3600:.2f} h "
          f"(target <= 1 h)")
    print(f"  once per problem (joint samples, affine terms, W_h, W_c and their MVEE): {t_setup:.2f} s")
    print("  share of the evaluation time per stage:")
    shown = 0.0
    for k, v in stages.items():
        s = float(np.median(v))
        shown += s
        print(f"    {k:36s} {1e3 * s:7.1f} ms  {100 * s / t_iter:5.1f} %")
    rest = max(t_iter - shown, 0.0)
    print(f"    {'rest (f1-f4 indices, f6, f7, Phi)':36s} {1e3 * rest:7.1f} ms  {100 * rest / t_iter:5.1f} %")
    t_old = float(np.median(old))
    print(f"issue-3 pipeline on the same designs (per-design FK, Qhull + Todd-Yildirim + polish): {81 / t_old:6.1f} "
          f"designs/s; ratio new / old = {t_old / t_iter:5.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
