"""Cost of each scripted controller's ``predict()`` beside its env's step, measured in the same episodes.

Run: ``.venv/bin/python bench/scripted_controllers.py [--steps 1000]`` (or ``make bench``). Per single-agent id:
the scripted controller (`srl_gym.policy.scripted_controller`) drives the env; the CPU time of its ``predict()``
calls and of the ``env.step()`` calls are summed separately over the same steps. The controller runs under every
residual agent (`srl_gym.wrappers.Residual`) and every behaviour-cloning demonstration, so its cost adds to the
env's in those trainings; the ratio ``controller / env step`` says by how much.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402

import srl_gym  # noqa: E402,F401
from srl_gym.policy import scripted_controller  # noqa: E402

IDS = ("srl_gym/GraspReach-v0", "srl_gym/Bracing-v0", "srl_gym/SitToStand-v0", "srl_gym/GaitFollow-v0",
       "srl_gym/WELiBotAssist-v0")


def controller_cost(env_id: str, steps: int) -> tuple[float, float]:
    """(mean CPU us per predict(), per env.step()) over ``steps`` steps of the scripted controller from seed 0."""
    env = gym.make(env_id)
    agent = scripted_controller(env)
    obs, _ = env.reset(seed=0)
    t_agent = t_env = 0.0
    clock = time.process_time
    for _ in range(steps):
        t0 = clock()
        action, _ = agent.predict(obs, deterministic=True)
        t1 = clock()
        obs, _, term, trunc, _ = env.step(action)
        t_env += clock() - t1
        t_agent += t1 - t0
        if term or trunc:
            obs, _ = env.reset()
            agent.reset()
    env.close()
    return 1e6 * t_agent / steps, 1e6 * t_env / steps


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1000)
    args = ap.parse_args(argv)
    for env_id in IDS:
        agent, step = controller_cost(env_id, args.steps)
        print(f"{env_id:26s}: controller {agent:7.0f} us | env step {step:7.0f} us | controller / env step "
              f"{agent / step:5.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
