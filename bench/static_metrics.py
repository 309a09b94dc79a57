"""Static-metric throughput: full Phi (10,000 points per workspace, both modes, F_H) single-process.

Run: ``.venv/bin/python bench/static_metrics.py`` (or ``make bench``). Prints
  - designs/s of SRLDesignProblem.evaluate over populations of 81 (one MSCFA iteration, Pop = 81) and
    the time of one such iteration (target: >= 50 designs/s, i.e. < 2 s; Huo Table I: 634 s in MATLAB);
  - the ratio of our MVEE (hull + Todd-Yildirim with away steps + active-set polish, batched) to a plain
    Khachiyan iteration on all 10,000 points of one workspace, at the same tolerance, measured here.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # single process, single core
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from design_loop.problems import SRLDesignProblem  # noqa: E402
from srl_gym.ellipsoid import khachiyan_plain, mvee  # noqa: E402
from srl_gym.workspace import srl_workspace  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iterations", type=int, default=3, help="81-design populations to time")
    ap.add_argument("--tol", type=float, default=1e-3, help="tolerance of the MVEE comparison")
    args = ap.parse_args(argv)

    problem = SRLDesignProblem()
    rng = np.random.default_rng(0)
    problem.evaluate(rng.uniform(problem.xl, problem.xu, (8, 5)))  # warm-up
    times = []
    for _ in range(args.iterations):
        X = rng.uniform(problem.xl, problem.xu, (81, 5))
        t0 = time.perf_counter()
        problem.evaluate(X)
        times.append(time.perf_counter() - t0)
    t_iter = float(np.median(times))
    print(f"full Phi (num(W) = {problem.config.workspace.n_samples}, both modes, F_H), single process:")
    print(f"  one 81-design iteration: {t_iter:6.2f} s (median of {args.iterations})   target < 2 s")
    print(f"  throughput             : {81 / t_iter:6.1f} designs/s                target >= 50")
    print(f"  vs Huo Table I (MSCFA, 634.2 s per iteration in MATLAB): x{634.2 / t_iter:,.0f}")

    ws = problem.config.workspace
    pts = srl_workspace(X[:1], problem.structure, problem.human, "upper", ws.n_samples, ws.seed).design_points(0)
    t0 = time.perf_counter()
    ours = mvee(pts, tol=args.tol)
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    plain = khachiyan_plain(pts, tol=args.tol)
    t_plain = time.perf_counter() - t0
    print(f"MVEE of one upper-limb workspace ({len(pts)} points, tol {args.tol:g}):")
    print(f"  ours (hull + WA-TY + polish): {t_ours * 1e3:8.1f} ms, volume {ours.volume:.6f}")
    print(f"  plain Khachiyan, all points : {t_plain * 1e3:8.1f} ms, volume {plain.volume:.6f} "
          f"({plain.iterations} iterations)")
    print(f"  ratio plain / ours = {t_plain / t_ours:8.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
