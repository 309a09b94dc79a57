"""Learned vs scripted controllers per env (issue #15), measured in one run.

For every env and method (plain PPO in torque mode, plain PPO in the ``joint_pd`` action mode, residual PPO over the
scripted controller, BC + PPO) and training seed: train with ``python -m srl_gym.train``'s machinery (plain and
joint_pd: the ``configs/train/ppo.yaml`` entry; residual and BC: the configs of the shipped recipes,
``ppo_residual.yaml`` and ``ppo_finetune.yaml``; the budget below), then evaluate on 20 seeded episodes (seeds
1,000,000 + e, the scripted controller's). Printed and written to ``--out`` (JSON + a Markdown table for
``docs/baselines.md``): the task score (`srl_gym.rollout.task_score`, mean ± std over seeds), the return, the steps
and wall time until the periodic evaluation first reached the scripted controller's return (its EvalCallback; "-" if
never), and training steps/s beside Gymnasium's Reacher-v5 trained with the same PPO settings in the same run.

    .venv/bin/python bench/learned_vs_scripted.py                        # everything (hours on 2 cores)
    .venv/bin/python bench/learned_vs_scripted.py --envs srl_gym/SitToStand-v0 --methods residual bc --seeds 1
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from srl_gym.rollout import TASK_SCORES, task_score  # noqa: E402

#: env -> training budget; the task score is `srl_gym.rollout.task_score` (TASK_SCORES: label, higher is better)
ENVS = {
    "srl_gym/GraspReach-v0": 300_000,
    "srl_gym/Bracing-v0": 30_000,
    "srl_gym/SitToStand-v0": 50_000,
    "srl_gym/GaitFollow-v0": 100_000,
    "srl_gym/WELiBotAssist-v0": 60_000,
}
_CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "train"
#: the methods as the shipped recipes use them (configs/train/pretrained.yaml)
METHODS = {
    "plain": [],
    "joint_pd": ["--env-kwargs", "action_mode=joint_pd"],
    "residual": ["--config", str(_CONFIGS / "ppo_residual.yaml"), "--residual", "0.1"],
    "bc": ["--config", str(_CONFIGS / "ppo_finetune.yaml"), "--pretrain", "bc", "--demos", "30"],
}
EPISODES = 20


def scripted_reference(env_id: str) -> dict:
    from srl_gym.evaluate import evaluate_controller

    return evaluate_controller(env_id, EPISODES)


def random_reference(env_id: str) -> dict:
    """Uniform random actions on the same episodes (and the no-device comparison where the env has one)."""
    import gymnasium as gym

    import srl_gym  # noqa: F401
    from srl_gym.assistance import compare_without_device, env_kwargs_no_device
    from srl_gym.rollout import run_episodes

    env = gym.make(env_id)
    rng = np.random.default_rng(0)
    rep = run_episodes(env, lambda o: rng.uniform(-1, 1, env.action_space.shape).astype(np.float32), EPISODES,
                       1_000_000)
    if env_kwargs_no_device(env_id):
        rep.update(compare_without_device(env_id, rep, EPISODES, 1_000_000))
    return rep


def run_one(env_id: str, method: str, seed: int, out: str, budget: int | None = None) -> dict:
    import srl_gym  # noqa: F401
    from srl_gym.evaluate import evaluate_run
    from srl_gym.train import build_config, build_parser, train

    done = Path(out) / "bench_result.json"
    if done.is_file():  # a rerun reads the runs that finished (the bench resumes)
        return json.loads(done.read_text())
    budget = budget or ENVS[env_id]
    args = ["--env", env_id, "--seed", str(seed), "--total-timesteps", str(budget), "--out", out, "--no-progress",
            "--eval-freq", str(max(budget // 10, 2_000)), "--eval-episodes", "5", *METHODS[method]]
    cfg = build_config(build_parser().parse_args(args))
    t0 = time.perf_counter()
    m = train(cfg, Path(out), progress=False)
    wall = time.perf_counter() - t0
    rep = evaluate_run(out, episodes=EPISODES)
    ev = np.load(Path(out) / "eval" / "evaluations.npz")
    result = {"env": env_id, "method": method, "seed": seed,
              "report": {k: v for k, v in rep.items() if k != "files"},
              "train_steps_per_s": m["train_steps_per_s"], "wall_s": wall,
              "eval_timesteps": ev["timesteps"].tolist(), "eval_returns": ev["results"].mean(axis=1).tolist()}
    done.write_text(json.dumps(result, default=float))
    return result


def supports(env_id: str, method: str) -> bool:
    """The env offers the method's action mode (Bracing has only ``torque``)."""
    if method != "joint_pd":
        return True
    import gymnasium as gym

    import srl_gym  # noqa: F401
    from srl_gym.policy import load_entry_point

    cls = load_entry_point(gym.spec(env_id).entry_point)
    return "joint_pd" in getattr(cls, "ACTION_MODES", ())


def reacher_rate(steps: int = 20_000) -> float:
    """PPO training steps/s on Reacher-v5 with the default PPO settings of configs/train/ppo.yaml."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    import srl_gym  # noqa: F401
    from srl_gym.train import load_train_config

    entry = load_train_config("ppo", "Reacher-v5")
    venv = make_vec_env("Reacher-v5", n_envs=entry["n_envs"], seed=0)
    model = PPO("MlpPolicy", venv, seed=0, device="cpu", policy_kwargs=entry.get("policy_kwargs"),
                **entry["hyperparameters"])
    t0 = time.perf_counter()
    model.learn(steps)
    del gym
    return steps / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", nargs="*", default=list(ENVS))
    ap.add_argument("--methods", nargs="*", default=list(METHODS), choices=list(METHODS))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/bench/learned_vs_scripted")
    ap.add_argument("--report-only", action="store_true",
                    help="train nothing: the table from the runs that finished (the missing ones are listed)")
    ap.add_argument("--budget", nargs="*", default=[], metavar="ENV=STEPS",
                    help="training steps per run for an env instead of ENVS' (its runs go to a folder named by it)")
    args = ap.parse_args(argv)
    budgets = {}
    for item in args.budget:
        env_id, _, steps = item.partition("=")
        if env_id not in ENVS or not steps.isdigit() or int(steps) < 1:
            ap.error(f"--budget {item!r}: expected ENV=STEPS with ENV one of {', '.join(ENVS)} and STEPS >= 1")
        budgets[env_id] = int(steps)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    import torch

    torch.set_num_threads(1)
    skipped = [(e, m) for e in args.envs for m in args.methods if not supports(e, m)]
    for e, m in skipped:
        print(f"{e}: method {m} skipped (the env has no {m} action mode)")
    def folder(e):  # a run trained with another budget never resumes from these
        return out / (e.split("/")[-1] + (f"_{budgets[e]}" if e in budgets and budgets[e] != ENVS[e] else ""))

    jobs = [(e, m, s, str(folder(e) / f"{m}_s{s}"), budgets.get(e)) for e in args.envs for m in args.methods
            if (e, m) not in skipped for s in range(args.seeds)]
    refs = {e: scripted_reference(e) for e in args.envs}
    rand = {e: random_reference(e) for e in args.envs}
    if args.report_only:
        results, missing = [], []
        for j in jobs:
            done = Path(j[3]) / "bench_result.json"
            (results.append(json.loads(done.read_text())) if done.is_file() else missing.append(j[3]))
        for m in missing:
            print(f"not finished (left out of the table): {m}")
        reacher = reacher_rate()
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            futures = [pool.submit(run_one, *j) for j in jobs]
            reacher = reacher_rate()
            results = [f.result() for f in futures]
    rows = []
    for e in args.envs:
        label = TASK_SCORES[e][0]
        ref = refs[e]
        ref_score, ref_return = task_score(e, ref), ref["return_mean"]
        rows.append({"env": e, "method": "scripted", "score": [ref_score], "return": [ref_return], "label": label})
        rows.append({"env": e, "method": "random", "score": [task_score(e, rand[e])],
                     "return": [rand[e]["return_mean"]], "label": label})
        for m in args.methods:
            rs = [r for r in results if r["env"] == e and r["method"] == m]
            if not rs:
                continue
            reach = []
            for r in rs:
                hit = [t for t, v in zip(r["eval_timesteps"], r["eval_returns"]) if v >= ref_return]
                reach.append(hit[0] if hit else None)
            name = m if len(rs) == args.seeds else f"{m} ({len(rs)} of {args.seeds} seeds)"
            rows.append({"env": e, "method": name, "label": label, "score": [task_score(e, r["report"]) for r in rs],
                         "return": [r["report"]["return_mean"] for r in rs], "reach_steps": reach,
                         "wall_s": [r["wall_s"] for r in rs], "steps_per_s": [r["train_steps_per_s"] for r in rs]})
    (out / "results.json").write_text(json.dumps({"rows": rows, "reacher_ppo_steps_per_s": reacher,
                                                  "runs": results}, indent=2, default=float))
    lines = ["| env | method | steps | task score (mean ± std over seeds) | return | steps to the scripted return | "
             "wall [s] | train steps/s (vs Reacher-v5) |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        s, ret = np.array(r["score"]), np.array(r["return"])
        reach = r.get("reach_steps")
        reach_s = "" if reach is None else ", ".join("-" if v is None else f"{v:,}" for v in reach)
        sps = r.get("steps_per_s")
        speed = "" if not sps else f"{np.mean(sps):.0f} ({np.mean(sps) / reacher:.2f})"
        wall = "" if not r.get("wall_s") else f"{np.mean(r['wall_s']):.0f}"
        steps = "" if r["method"] in ("scripted", "random") else f"{budgets.get(r['env'], ENVS[r['env']]):,}"
        lines.append(f"| {r['env']} | {r['method']} | {steps} | {r['label']} {s.mean():.3f} ± {s.std():.3f} | "
                     f"{ret.mean():.1f} ± {ret.std():.1f} | {reach_s} | {wall} | {speed} |")
    table = "\n".join(lines)
    (out / "results.md").write_text(table + f"\n\nReacher-v5 PPO: {reacher:.0f} steps/s in the same run.\n")
    print(table)
    print(f"Reacher-v5 PPO (same settings): {reacher:.0f} training steps/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
