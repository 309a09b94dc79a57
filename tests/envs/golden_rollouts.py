"""Seeded reference rollouts of every env id, recorded before the env-layer refactor (issue 17) and replayed by
``test_golden.py``: the refactor must keep every trajectory except where a change is deliberate (listed there).

    python tests/envs/golden_rollouts.py          # re-record tests/envs/data/golden.npz (only for a deliberate change)

Two rollouts per id, ``STEPS`` steps each (an episode end resets with the next seed): seeded uniform actions
(``np.random.default_rng(SEED)``), and the id's scripted controller (``srl_gym.policy.scripted_controller``).
Recorded per step: the observation after the step, the reward and the termination flag.
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

DATA = Path(__file__).with_name("data") / "golden.npz"
STEPS = 120
SEED = 2024


def rollout(env_id: str, policy: str, steps: int = STEPS, seed: int = SEED) -> dict[str, np.ndarray]:
    """``obs`` (steps + 1, n), ``reward`` (steps,), ``terminated`` (steps,) of one seeded rollout."""
    import srl_gym  # noqa: F401
    from srl_gym.policy import scripted_controller

    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    ctrl = scripted_controller(env) if policy == "scripted" else None
    if ctrl is not None:
        ctrl.reset()
    out_obs, rew, term = [obs], [], []
    episode = 0
    for _ in range(steps):
        if ctrl is None:
            a = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(env.action_space.dtype)
        else:
            a = ctrl.predict(obs)[0]
        obs, r, terminated, truncated, _ = env.step(a)
        out_obs.append(obs)
        rew.append(r)
        term.append(terminated)
        if terminated or truncated:
            episode += 1
            obs, _ = env.reset(seed=seed + episode)
            if ctrl is not None:
                ctrl.reset()
    env.close()
    return {"obs": np.array(out_obs, dtype=np.float64), "reward": np.array(rew, dtype=np.float64),
            "terminated": np.array(term, dtype=bool)}


def record(path: Path = DATA) -> None:
    from srl_gym.registration import ENVS

    arrays = {}
    for env_id in ENVS:
        for policy in ("random", "scripted"):
            r = rollout(env_id, policy)
            for k, v in r.items():
                arrays[f"{env_id}|{policy}|{k}"] = v
            print(f"{env_id} {policy}: return {r['reward'].sum():.3f}", flush=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **arrays)


if __name__ == "__main__":
    record(Path(sys.argv[1]) if len(sys.argv) > 1 else DATA)
