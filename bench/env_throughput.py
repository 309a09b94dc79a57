"""Env step throughput vs its own physics and vs Gymnasium's Reacher-v5, measured side by side.

Run: ``.venv/bin/python bench/env_throughput.py`` (or ``make bench``). For each srl-gym env id prints
  - env steps/s with random actions,
  - the time spent inside ``mujoco.mj_step`` during those very steps (a timing wrapper), as physics
    steps/s, and the ratio env time / physics time (target <= 2: Python overhead no larger than the
    physics),
and Reacher-v5's steps/s in the same run (target: ours >= Reacher's, reported as a ratio).
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402

import srl_gym  # noqa: E402,F401
from srl_gym.registration import ENVS  # noqa: E402

_PHYS = [0.0]
_MJ_STEP = mujoco.mj_step


def _timed_mj_step(*args, **kwargs):
    t0 = time.perf_counter()
    out = _MJ_STEP(*args, **kwargs)
    _PHYS[0] += time.perf_counter() - t0
    return out


def env_rate(env_id: str, steps: int, **kwargs) -> tuple[float, float]:
    """(env steps/s, physics steps/s) measured on the same random-action rollout."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args(argv)
    reacher, reacher_phys = env_rate("Reacher-v5", args.steps)
    print(f"Gymnasium Reacher-v5: {reacher:9.0f} steps/s (inside mj_step: {reacher_phys:9.0f} steps/s)")
    for env_id in ENVS:
        rate, phys = env_rate(env_id, args.steps)
        print(f"{env_id:24s}: {rate:9.0f} steps/s | inside mj_step: {phys:9.0f} steps/s | "
              f"env/physics time ratio {phys / rate:5.2f} (target <= 2) | vs Reacher-v5 {rate / reacher:5.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
