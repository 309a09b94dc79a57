"""PPO with the shipped config on GraspReach-v0: steps and wall time to 90 % evaluation success, and
training steps/s vs Reacher-v5 with the same algorithm and settings, measured in the same run.

Run: ``.venv/bin/python bench/train_grasp.py`` (3 seeds x the config's 500k steps: about an hour on
2 CPUs), or ``--seeds 1 --steps 100000`` for a quick look. Results go to ``OUT/results.json``; copy
them into docs/baselines.md.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from srl_gym.train import build_config, build_parser, train

ENV_ID = "srl_gym/GraspReach-v0"


def first_success(run: Path, threshold: float) -> tuple[int | None, list]:
    """First evaluation step with success rate >= threshold (SB3 EvalCallback's evaluations.npz)."""
    data = np.load(run / "eval" / "evaluations.npz")
    steps = data["timesteps"]
    succ = data["successes"].mean(axis=1) if "successes" in data and data["successes"].size else np.zeros(len(steps))
    curve = [(int(s), float(r)) for s, r in zip(steps, succ)]
    hit = np.flatnonzero(succ >= threshold)
    return (int(steps[hit[0]]) if hit.size else None), curve


def training_rate(env_id: str, steps: int, config_env: str) -> float:
    """Training steps/s of PPO with ``config_env``'s shipped settings on ``env_id``."""
    import stable_baselines3 as sb3
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    from srl_gym.train import load_train_config

    cfg = load_train_config("ppo", config_env)
    venv = VecNormalize(make_vec_env(env_id, n_envs=cfg["n_envs"], seed=0))
    model = sb3.PPO(cfg.get("policy", "MlpPolicy"), venv, seed=0, device="cpu", verbose=0,
                    policy_kwargs=cfg.get("policy_kwargs") or {}, **(cfg.get("hyperparameters") or {}))
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=None, help="training steps per seed (default: the config's)")
    ap.add_argument("--threshold", type=float, default=0.9)
    ap.add_argument("--rate-steps", type=int, default=20_000, help="steps of the side-by-side rate measurement")
    ap.add_argument("--out", default="runs/bench_train_grasp")
    args = ap.parse_args(argv)
    out = Path(args.out)
    results = []
    for seed in range(args.seeds):
        argv_t = ["--env", ENV_ID, "--algo", "ppo", "--seed", str(seed), "--eval-episodes", "20"]
        if args.steps:
            argv_t += ["--total-timesteps", str(args.steps)]
        cfg = build_config(build_parser().parse_args(argv_t))
        cfg.eval_freq = 20_000
        run = out / f"seed{seed}"
        m = train(cfg, run, progress=False)
        hit, curve = first_success(run, args.threshold)
        per_step = m["train_wall_time_s"] / cfg.n_timesteps
        results.append({"seed": seed, "steps": cfg.n_timesteps, "wall_time_s": m["train_wall_time_s"],
                        "final_success_rate": m["success_rate"], "steps_to_threshold": hit,
                        "wall_time_to_threshold_s": None if hit is None else hit * per_step, "eval_curve": curve})
        print(f"seed {seed}: final success {m['success_rate']:.2f}, steps to {args.threshold:.0%}: {hit}, "
              f"wall {m['train_wall_time_s']:.0f} s")
    ours = training_rate("srl_gym:" + ENV_ID, args.rate_steps, ENV_ID)
    reacher = training_rate("Reacher-v5", args.rate_steps, ENV_ID)
    summary = {
        "env": ENV_ID, "threshold": args.threshold, "seeds": results,
        "final_success_mean": float(np.mean([r["final_success_rate"] for r in results])),
        "final_success_std": float(np.std([r["final_success_rate"] for r in results])),
        "train_steps_per_s": ours, "reacher_train_steps_per_s": reacher, "ratio_to_reacher": ours / reacher,
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(summary, indent=2))
    print(f"final success {summary['final_success_mean']:.2f} ± {summary['final_success_std']:.2f} over "
          f"{args.seeds} seeds; PPO training {ours:.0f} steps/s vs Reacher-v5 {reacher:.0f} steps/s "
          f"(ratio {ours / reacher:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
