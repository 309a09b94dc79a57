"""Throughput of the bi-level design loop's inner evaluations, measured side by side in one run.

    python bench/bilevel.py                          # GraspReach, 12 designs per measurement, 3 episodes each
    python bench/bilevel.py --task sit_to_stand --designs 16 --no-ray

For mode ``conditioned`` (a tiny pre-trained design-conditioned policy: the evaluation cost does not depend on
how well it was trained, full-length episodes) and mode ``scripted``: designs evaluated per minute in the
driver process (serial), on the process pool with 1 and 2 workers and on Ray with 1 and 2 CPUs, and the
2-over-1-worker speed-up of each backend. Every backend is warmed up first (worker start, policy and env
loading are excluded: a study pays them once). Targets of issue #9: >= 1,000 designs/min in mode conditioned
with 3 episodes per design on 2 CPUs, speed-up >= 1.7x.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from design_loop.executor import ProcessExecutor, RayExecutor, SerialExecutor  # noqa: E402
from design_loop.inner import InnerJob, file_sha256, pretrain, run_inner_job  # noqa: E402
from design_loop.tasks import get_task  # noqa: E402
from srl_gym.design import DESIGN_LB, DESIGN_UB  # noqa: E402


def jobs(task, mode, X, episodes, policy=None, h=None):
    score = get_task(task).default_score
    budget = (("pretrain_timesteps", 2048),) if mode == "conditioned" else ()
    return [InnerJob(task, score, mode, tuple(map(float, x)), "ppo", 0, 1_000_000, episodes, budget, policy, h)
            for x in X]


def measure(executor, js, warm) -> tuple[float, list]:
    """Designs per minute of ``executor`` on ``js`` after running ``warm`` (excluded)."""
    executor.map(run_inner_job, warm, lambda *a: None)
    out = []
    t0 = time.perf_counter()
    executor.map(run_inner_job, js, lambda i, r, a: out.append(r))
    dt = time.perf_counter() - t0
    bad = [r for r in out if r["status"] != "ok"]
    if bad:
        raise RuntimeError(f"{len(bad)} evaluations failed: {bad[0]['reason']}")
    return 60.0 * len(js) / dt, out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="grasp_reach")
    ap.add_argument("--designs", type=int, default=12, help="designs per measurement")
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--no-ray", action="store_true")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    X = rng.uniform(DESIGN_LB, DESIGN_UB, size=(args.designs, 5))
    W = rng.uniform(DESIGN_LB, DESIGN_UB, size=(2, 5))  # warm-up designs
    tmp = Path(tempfile.mkdtemp(prefix="bench_bilevel_"))
    t0 = time.perf_counter()
    pol = tmp / "policy"
    pretrain(args.task, pol, "ppo", 0, 2048, 2, 1)
    h = file_sha256(pol / "model.zip")
    print(f"task {args.task}, {args.designs} designs x {args.episodes} episodes per measurement "
          f"(pre-training 2,048 steps took {time.perf_counter() - t0:.1f} s)")
    steps = {"grasp_reach": 300, "sit_to_stand": 350}.get(args.task)
    rows = []
    for mode in ("conditioned", "scripted"):
        js = jobs(args.task, mode, X, args.episodes, str(pol), h)
        warm = jobs(args.task, mode, W, 1, str(pol), h)
        rate = {}
        rate["serial"], ref = measure(SerialExecutor(), js, warm)
        for w in (1, 2):
            ex = ProcessExecutor(w)
            rate[f"process x{w}"], got = measure(ex, js, warm)
            ex.close()
            assert [r["score"] for r in got] == [r["score"] for r in ref], "process pool differs from serial"
        if not args.no_ray:
            import ray

            for w in (1, 2):
                ex = RayExecutor(w)
                rate[f"ray x{w}"], got = measure(ex, js, warm)
                ex.close()
                assert [r["score"] for r in got] == [r["score"] for r in ref], "ray differs from serial"
                ray.shutdown()
        rows.append((mode, rate))
    print("\n| mode | backend | designs/min | vs serial | 2-worker speed-up | target |")
    print("|---|---|---|---|---|---|")
    for mode, rate in rows:
        for k, v in rate.items():
            sp = ""
            if k.endswith("x2"):
                sp = f"{v / rate[k[:-1] + '1']:.2f}x (target 1.7x)"
            tgt = f"{v / 1000:.2f} of 1,000/min" if mode == "conditioned" and k.endswith("x2") else ""
            print(f"| {mode} | {k} | {v:.1f} | {v / rate['serial']:.2f} | {sp} | {tgt} |")
    if steps:
        print(f"\nEach design = {args.episodes} full episodes of up to {steps} steps; 1,000 designs/min would need "
              f"{1000 * args.episodes * steps / 60:,.0f} env steps/s on 2 CPUs.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
