"""Env step throughput against its own physics, measured side by side in one run (issue 17's speed targets).

Run: ``.venv/bin/python bench/env_throughput.py`` (or ``make bench``). Prints
  - per registered id, one env: env steps/s with random actions after a warm-up, the time spent inside
    ``mujoco.mj_step`` during those very steps (a timing wrapper), and env time / physics time (target <= 3 for
    every id, <= 2 for GraspReach-v0), plus Gymnasium's Reacher-v5 in the same run for scale;
  - per task id, the vector path (`srl_gym.vector.SRLVectorEnv`, ``--copies`` copies, through the SB3 adapter):
    env-step time / physics time (target <= 2) and its steps/s against SB3's ``SubprocVecEnv`` with 2 workers and
    ``DummyVecEnv`` with the same copies (target: >= 2x SubprocVecEnv); the vector path steps the copies' physics
    in 2 threads where its physics is heavy (``physics_threads``, auto; MuJoCo releases the GIL), the one-thread
    rate is printed beside it; the same copies split over 2 worker processes (``workers=2``,
    `srl_gym.vector.SB3ProcessVecEnv`) are printed beside it too, and the faster of the two is the one compared
    with ``SubprocVecEnv``. The env/physics ratio is the one-process path's (the process path's physics runs in
    the workers, outside this process's timer).
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import srl_gym  # noqa: E402,F401
from srl_gym.registration import ENVS  # noqa: E402

_PHYS = [0.0]
_MJ_STEP = mujoco.mj_step
VECTOR_IDS = ("srl_gym/GraspReach-v0", "srl_gym/Bracing-v0", "srl_gym/SitToStand-v0", "srl_gym/GaitFollow-v0",
              "srl_gym/WELiBotAssist-v0")


def _timed_mj_step(*args, **kwargs):
    t0 = time.perf_counter()
    out = _MJ_STEP(*args, **kwargs)
    _PHYS[0] += time.perf_counter() - t0
    return out


def env_rate(env_id: str, steps: int, **kwargs) -> tuple[float, float]:
    """(env steps/s, physics steps/s) measured on the same random-action rollout, after a 100-step warm-up."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(100):  # warm up: first-call imports and caches are not the steady state
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
    env.reset(seed=0)
    actions = [env.action_space.sample() for _ in range(steps)]
    mujoco.mj_step = _timed_mj_step
    _PHYS[0] = 0.0
    try:
        t0 = time.perf_counter()
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        total = time.perf_counter() - t0
    finally:
        mujoco.mj_step = _MJ_STEP
    return steps / total, steps / max(_PHYS[0], 1e-12)


def vec_rate(vec, steps: int, timed: bool = False) -> tuple[float, float]:
    """(env steps/s, physics env-steps/s) of an SB3 VecEnv with random actions, after a warm-up."""
    n = vec.num_envs
    rng = np.random.default_rng(0)
    shape = (n,) + vec.action_space.shape
    vec.reset()
    for _ in range(20):
        vec.step(rng.uniform(-1, 1, shape).astype(np.float32))
    actions = rng.uniform(-1, 1, (steps,) + shape).astype(np.float32)
    if timed:
        mujoco.mj_step = _timed_mj_step
    _PHYS[0] = 0.0
    try:
        t0 = time.perf_counter()
        for a in actions:
            vec.step(a)
        total = time.perf_counter() - t0
    finally:
        mujoco.mj_step = _MJ_STEP
    vec.close()
    return n * steps / total, (n * steps / _PHYS[0]) if timed else float("nan")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--copies", type=int, default=8)
    ap.add_argument("--vector-steps", type=int, default=300)
    ap.add_argument("--no-vector", action="store_true", help="only the single-env rows")
    ap.add_argument("--only-vector", action="store_true", help="only the vector-path rows")
    args = ap.parse_args(argv)
    reacher, reacher_phys = env_rate("Reacher-v5", args.steps)
    print(f"Gymnasium Reacher-v5: {reacher:9.0f} steps/s (inside mj_step: {reacher_phys:9.0f} steps/s, "
          f"ratio {reacher_phys / reacher:4.2f})")
    for env_id in [] if args.only_vector else ENVS:
        rate, phys = env_rate(env_id, args.steps)
        target = 2 if env_id == "srl_gym/GraspReach-v0" else 3
        ratio = phys / rate
        print(f"{env_id:31s}: {rate:7.0f} steps/s | inside mj_step {phys:7.0f} steps/s | env/physics {ratio:5.2f} "
              f"(target <= {target}: {'met' if ratio <= target else 'MISSED'}) | vs Reacher-v5 {rate / reacher:4.2f}")
    if args.no_vector:
        return 0
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from srl_gym.vector import make_sb3_vec_env

    n = args.copies
    for env_id in VECTOR_IDS:
        rate, phys = vec_rate(make_sb3_vec_env(env_id, n, seed=0), args.vector_steps, timed=True)
        serial, _ = vec_rate(make_sb3_vec_env(env_id, n, seed=0, physics_threads=1), args.vector_steps)
        sub, _ = vec_rate(make_vec_env("srl_gym:" + env_id, n_envs=2, seed=0, vec_env_cls=SubprocVecEnv,
                                       vec_env_kwargs={"start_method": "spawn"}), args.vector_steps)
        dummy, _ = vec_rate(make_vec_env(env_id, n_envs=n, seed=0, vec_env_cls=DummyVecEnv), args.vector_steps)
        procs, _ = vec_rate(make_sb3_vec_env(env_id, n, seed=0, workers=2), args.vector_steps)
        ratio = phys / rate
        best = max(rate, procs)
        print(f"{env_id:31s} vector x{n}: {rate:7.0f} steps/s | env/physics {ratio:5.2f} (target <= 2: "
              f"{'met' if ratio <= 2 else 'MISSED'}) | in 2 processes of {n // 2} {procs:7.0f} steps/s | "
              f"SubprocVecEnv(2) {sub:7.0f} steps/s -> x{best / sub:4.2f} (target >= 2: "
              f"{'met' if best >= 2 * sub else 'MISSED'}) | DummyVecEnv(x{n}) {dummy:7.0f} steps/s | "
              f"physics in one thread {serial:7.0f} steps/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
