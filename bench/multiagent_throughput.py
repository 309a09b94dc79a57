"""Steps/s of `human_srl_v0` (ParallelEnv) vs its single-agent env and the HumanSRL-* view, side by side.

Run: ``.venv/bin/python bench/multiagent_throughput.py [--steps 2000]``. Random actions for every agent; the
single-agent env (SitToStand-v0 / HandoverEnv) runs its built-in human, the ParallelEnv takes the human's torque as
an action, the view adds the scripted healthy human's ``predict()``. Prints steps/s and the ratio to the
single-agent env (the cost of the two-agent layer).
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import srl_gym  # noqa: E402,F401
from srl_gym.multiagent import human_srl_v0  # noqa: E402

SINGLE = {"sit_to_stand": lambda: gym.make("srl_gym/SitToStand-v0").unwrapped,
          "handover": lambda: __import__("srl_gym.envs.handover", fromlist=["HandoverEnv"]).HandoverEnv()}
VIEWS = {"sit_to_stand": "srl_gym/HumanSRL-SitToStand-v0", "handover": "srl_gym/HumanSRL-Handover-v0"}


def _gym_rate(env, steps: int) -> float:
    env.reset(seed=0)
    env.action_space.seed(0)
    acts = [env.action_space.sample() for _ in range(steps)]
    t0 = time.perf_counter()
    for a in acts:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def _parallel_rate(env, steps: int, tracking_human: bool) -> float:
    """Random SRL actions; the human's random too, or the tracking action (the built-in human's torque, as the
    single-agent env applies it; random human torques flail the body into many more contacts)."""
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    spaces = {a: env.action_space(a) for a in env.possible_agents}
    acts = [{a: rng.uniform(-1, 1, s.shape).astype(np.float32) for a, s in spaces.items()} for _ in range(steps)]
    t0 = time.perf_counter()
    for a in acts:
        if tracking_human:
            a["human"] = env.task.tracking_action()
        env.step(a)
        if not env.agents:
            env.reset()
    return steps / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args(argv)
    cols = ("single-agent env", "Parallel, tracking human", "Parallel, random human", "HumanSRL view")
    print(f"{'task':<14}" + "".join(f"{c:>26}" for c in cols) + "   (steps/s, ratio to the single-agent env)")
    for task in SINGLE:
        single = _gym_rate(SINGLE[task](), args.steps)
        rates = [single, _parallel_rate(human_srl_v0.parallel_env(task=task), args.steps, True),
                 _parallel_rate(human_srl_v0.parallel_env(task=task), args.steps, False),
                 _gym_rate(gym.make(VIEWS[task]), args.steps)]
        print(f"{task:<14}" + "".join(f"{r:>16.0f} ({r / single:4.2f}x)" for r in rates))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
