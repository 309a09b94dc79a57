"""``python -m srl_gym.pretrained {list,build,export,score}``: the shipped pretrained agents.

    python -m srl_gym.pretrained list                          # names, ids, methods, measured scores
    python -m srl_gym.pretrained build                         # retrain and export every recipe (hours on 2 cores)
    python -m srl_gym.pretrained build --name sit_to_stand     # one recipe of configs/train/pretrained.yaml
    python -m srl_gym.pretrained export RUN --name NAME        # a run folder of srl_gym.train -> an agent
    python -m srl_gym.pretrained score welibot_assist          # re-measure a shipped agent beside the scripted one
"""

from __future__ import annotations

import argparse
import datetime
import json
from pathlib import Path

import numpy as np
import yaml

from srl_gym.errors import ConfigError, run_cli
from srl_gym.pretrained import ROOT, available, export_policy
from srl_gym.runs import NORMALIZATION, code_revision

RECIPE_KEYS = {"env", "algo", "n_timesteps", "seed", "env_kwargs", "residual", "pretrain", "demos", "bc_epochs",
               "n_envs", "design_conditioned", "episodes", "note", "config"}


def load_recipes(path: Path | None = None) -> dict[str, dict]:
    from srl_gym.config import config_dir, load_yaml

    path = path or config_dir() / "train" / "pretrained.yaml"
    data = load_yaml(path)
    for name, r in data.items():
        unknown = set(r) - RECIPE_KEYS
        if unknown:
            raise ConfigError(f"{path}: {name}: unknown keys {sorted(unknown)} (allowed: {sorted(RECIPE_KEYS)})")
    return data


def train_args(recipe: dict, out: Path) -> list[str]:
    """The ``python -m srl_gym.train`` arguments of a recipe."""
    env = recipe["env"]
    args = ["--env", env, "--algo", recipe.get("algo", "ppo"), "--seed", str(recipe.get("seed", 0)),
            "--total-timesteps", str(recipe["n_timesteps"]), "--out", str(out), "--no-progress"]
    kwargs = dict(recipe.get("env_kwargs") or {})
    if recipe.get("n_envs"):
        args += ["--n-envs", str(recipe["n_envs"])]
    if recipe.get("config"):  # a file name of configs/train/ (the shipped configs) or a path
        from srl_gym.config import config_dir

        c = Path(recipe["config"])
        args += ["--config", str(c if c.suffix else config_dir() / "train" / f"{c}.yaml")]
    if recipe.get("residual") is not None:
        args += ["--residual", str(recipe["residual"])]
    if recipe.get("pretrain"):
        args += ["--pretrain", recipe["pretrain"], "--demos", str(recipe["demos"])]
        if recipe.get("bc_epochs"):
            args += ["--bc-epochs", str(recipe["bc_epochs"])]
    if kwargs:
        args += ["--env-kwargs", *[f"{k}={json.dumps(v) if not isinstance(v, str) else v}" for k, v in kwargs.items()]]
    return args


#: validation episodes of the checkpoint selection (seeds 20,000 + e: neither the training runs' EvalCallback seeds
#: 10,000 + seed nor the measured 1,000,000 + e)
VALIDATION_SEED, VALIDATION_EPISODES = 20_000, 20


def checkpoint_candidates(run: Path) -> list[tuple[str, Path, Path | None]]:
    """(label, model zip, normalisation file) of every saved policy of a run: the best periodic evaluation, the
    periodic checkpoints and the final model."""
    out = []
    best = run / "best"
    if (best / "best_model.zip").exists():
        out.append(("best periodic evaluation", best / "best_model.zip",
                    best / NORMALIZATION if (best / NORMALIZATION).exists() else None))
    for z in sorted((run / "checkpoints").glob("model_*_steps.zip"), key=lambda p: int(p.stem.split("_")[1])):
        n = z.stem.split("_")[1]
        pkl = run / "checkpoints" / f"model_vecnormalize_{n}_steps.pkl"
        out.append((f"checkpoint at {int(n):,} steps", z, pkl if pkl.exists() else None))
    if (run / "model.zip").exists():
        out.append(("final", run / "model.zip", run / NORMALIZATION if (run / NORMALIZATION).exists() else None))
    return out


def _load_candidate(cfg: dict, model_path: Path, norm_path: Path | None, venv):
    from srl_gym.runs import load_model, load_normalization

    model = load_model(cfg, model_path, venv, device="cpu")
    if norm_path is None:
        return model, None
    if norm_path.suffix == ".pkl":  # SB3's checkpoint statistics of this run (written by srl_gym.train here)
        from stable_baselines3.common.vec_env import VecNormalize

        vn = VecNormalize.load(str(norm_path), venv)
        vn.training, vn.norm_reward = False, False
        return model, vn
    return model, load_normalization(norm_path, venv)


def export_run(run: Path, name: str, command: str, recipe: dict, episodes: int = 20,
               validation_episodes: int = VALIDATION_EPISODES) -> dict:
    """Export a run folder's policy as the agent ``name`` and measure it beside the scripted controller on the same
    seeded episodes (seeds 1,000,000 + e). The policy is the saved one (best periodic evaluation, periodic
    checkpoints, final) with the best task score (`srl_gym.rollout.task_score`, then the return) on
    ``validation_episodes`` validation episodes (seeds 20,000 + e); 0 takes the best periodic evaluation."""
    import shutil
    import tempfile

    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    from srl_gym.evaluate import ControllerPolicy
    from srl_gym.pretrained import PretrainedAgent
    from srl_gym.rollout import TASK_SCORES, run_episodes, task_env_id, task_score
    from srl_gym.train import TrainConfig, make_env

    cfg = yaml.safe_load((run / "config.yaml").read_text())
    tc = TrainConfig(**{k: v for k, v in cfg.items() if k in TrainConfig.__dataclass_fields__})
    venv = DummyVecEnv([lambda: make_env(tc)])
    cands = checkpoint_candidates(run)
    if not cands:
        raise ConfigError(f"{run}: no saved policy (model.zip, best/, checkpoints/)")
    env_id = task_env_id(cfg["env"], cfg.get("env_kwargs"))  # a wrapper id's task (DesignConditioned-v0's env_id)
    pk = dict(cfg.get("policy_kwargs") or {})

    def manifest_for(model, label):
        return {
            "name": name, "env_id": env_id, "train_env_id": cfg["env"], "env_kwargs": cfg.get("env_kwargs") or {},
            "design_conditioned": bool(recipe.get("design_conditioned")), "residual": cfg.get("residual"),
            "pretrain": cfg.get("pretrain"), "demos": cfg.get("demos"), "algo": cfg["algo"], "policy_kwargs": pk,
            "obs_dim": int(model.observation_space.shape[0]), "act_dim": int(model.action_space.shape[0]),
            "command": command, "seed": cfg["seed"], "n_timesteps": cfg["n_timesteps"],
            "git_revision": code_revision(),
            "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "note": recipe.get("note", ""), "checkpoint": label,
        }

    chosen, selection = cands[0] if validation_episodes <= 0 else None, []
    if validation_episodes > 0:
        higher = TASK_SCORES.get(env_id, ("", True))[1]
        best_key = None
        with tempfile.TemporaryDirectory() as tmp:
            for label, zpath, npath in cands:
                model, vn = _load_candidate(cfg, zpath, npath, venv)
                d = Path(tmp) / "candidate"
                shutil.rmtree(d, ignore_errors=True)
                export_policy(model, vn, d, manifest_for(model, label))
                env = gym.make(cfg["env"], **(cfg.get("env_kwargs") or {}))
                rep = run_episodes(env, ControllerPolicy(PretrainedAgent(str(d), env)), validation_episodes,
                                   VALIDATION_SEED)
                env.close()
                ts = task_score(env_id, rep)
                key = (-np.inf if ts is None else (ts if higher else -ts), rep["return_mean"])
                selection.append({"checkpoint": label, "task_score": ts, "return_mean": rep["return_mean"]})
                print(f"[{name}] validation ({validation_episodes} episodes, seeds {VALIDATION_SEED:,} + e): {label}: "
                      f"task score {ts}, return {rep['return_mean']:.2f}", flush=True)
                if best_key is None or key > best_key:
                    best_key, chosen = key, (label, zpath, npath)
    label, zpath, npath = chosen
    model, vn = _load_candidate(cfg, zpath, npath, venv)
    manifest = manifest_for(model, label)
    if selection:
        manifest["selection"] = {"episodes": validation_episodes, "seeds": f"{VALIDATION_SEED:,} + e",
                                 "candidates": selection}
    export_policy(model, vn, ROOT / name, manifest)
    return score_agent(name, episodes)


def agent_and_scripted_reports(name: str, manifest: dict, episodes: int) -> tuple[dict, dict]:
    """`srl_gym.evaluate` reports of the shipped agent ``name`` and of its task's scripted controller on the same
    seeded episodes (seeds 1,000,000 + e) of the agent's env (design-conditioned: the same random designs)."""
    from srl_gym.evaluate import evaluate_controller

    kw = dict(manifest.get("env_kwargs") or {})
    rep = evaluate_controller(manifest["train_env_id"], episodes, env_kwargs=kw or None, controller="pretrained",
                              agent=name)
    ref_id = manifest["train_env_id"] if manifest.get("design_conditioned") else manifest["env_id"]
    ref_kw = {k: v for k, v in kw.items() if k != "action_mode"}  # the scripted controller in its own mode
    ref = evaluate_controller(ref_id, episodes, env_kwargs=ref_kw or None, controller="scripted")
    return rep, ref


def score_agent(name: str, episodes: int = 20) -> dict:
    """Measure the shipped agent ``name`` beside the scripted controller on ``episodes`` seeded episodes and write
    the scores into its manifest (``export`` does it; ``score`` redoes it, e.g. after a reward change)."""
    from srl_gym.pretrained import PretrainedAgent

    manifest = dict(PretrainedAgent(name).manifest)
    rep, ref = agent_and_scripted_reports(name, manifest, episodes)
    manifest["score"] = score_summary(rep)
    manifest["scripted_score"] = score_summary(ref)
    manifest["evaluation"] = f"{episodes} episodes, seeds 1,000,000 + e, deterministic"
    (ROOT / name / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest


def method_of(m: dict) -> str:
    if m.get("residual") is not None:
        return f"residual PPO x{m['residual']:g}"
    return f"BC ({m['demos']} demos) + PPO" if m.get("pretrain") else "PPO"


def markdown_table(agents: dict[str, dict]) -> str:
    """The shipped agents beside their scripted controllers (the manifests' measured scores)."""
    from srl_gym.rollout import TASK_SCORES, task_score

    rows = ["| agent | env | method | steps | task score: agent / scripted | return: agent / scripted | checkpoint |",
            "|---|---|---|---|---|---|---|"]
    for name, m in agents.items():
        sc, ref = m.get("score") or {}, m.get("scripted_score") or {}
        label, higher = TASK_SCORES.get(m["env_id"], ("", True))
        a, b = task_score(m["env_id"], sc), task_score(m["env_id"], ref)
        ts = "n/a" if a is None or b is None else f"{a:.4g} / {b:.4g} {label}{'' if higher else ' (lower is better)'}"
        ret = (f"{sc['return_mean']:.1f} / {ref['return_mean']:.1f}" if "return_mean" in sc and "return_mean" in ref
               else "n/a")
        env = m["env_id"] + (" (design-conditioned, random designs)" if m.get("design_conditioned") else "")
        ck = str(m.get("checkpoint", "final"))
        ck = "best periodic evaluation" if ck.startswith("best") else ck  # the old text names the eval seeds
        rows.append(f"| `{name}` | {env} | {method_of(m)} | {m['n_timesteps']:,} | {ts} | {ret} | {ck} |")
    return "\n".join(rows)


def score_summary(rep: dict) -> dict:
    keep = ("success_rate", "return_mean", "return_std", "tracking_rms_mm", "stance_overlap", "tau_h_sq_mean")
    out = {k: rep[k] for k in keep if rep.get(k) is not None}
    if rep.get("emg_change_vs_no_device_pct"):
        out["emg_change_vs_no_device_pct"] = rep["emg_change_vs_no_device_pct"]
    if rep.get("emg_change_pct"):
        out["emg_change_pct"] = rep["emg_change_pct"]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m srl_gym.pretrained", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    ls = sub.add_parser("list", help="the shipped agents and their measured scores")
    ls.add_argument("--markdown", action="store_true", help="a Markdown table (docs/baselines.md)")
    b = sub.add_parser("build", help="train and export recipes of configs/train/pretrained.yaml")
    b.add_argument("--name", action="append", default=None, help="recipe name (repeatable; default all)")
    b.add_argument("--runs", default="runs/pretrained", help="folder for the training runs")
    b.add_argument("--episodes", type=int, default=20, help="evaluation episodes for the manifest")
    e = sub.add_parser("export", help="export a run folder of srl_gym.train as an agent")
    e.add_argument("run")
    e.add_argument("--name", required=True)
    e.add_argument("--episodes", type=int, default=20)
    sc = sub.add_parser("score", help="re-measure shipped agents beside the scripted controller (manifest scores)")
    sc.add_argument("names", nargs="+")
    sc.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error")
    args = ap.parse_args(argv)
    return run_cli(lambda: _run(args), args.debug)


def _run(args) -> int:
    if args.cmd == "list" and args.markdown:
        print(markdown_table(available()))
        return 0
    if args.cmd == "list":
        for name, m in available().items():
            method = f"residual x{m['residual']:g}" if m.get("residual") is not None else (
                "BC + RL" if m.get("pretrain") else "RL")
            print(f"{name:28s} {m['env_id']:30s} {method:14s} {m['n_timesteps']:>8,} steps  "
                  f"score {json.dumps(m.get('score', {}).get('success_rate'))} / return "
                  f"{m.get('score', {}).get('return_mean', float('nan')):.2f} (scripted "
                  f"{m.get('scripted_score', {}).get('return_mean', float('nan')):.2f})")
        return 0
    if args.cmd == "score":
        known = available()
        for name in args.names:
            if name not in known:
                raise ConfigError(f"no shipped agent {name!r} (shipped: {', '.join(known)})")
        for name in args.names:
            m = score_agent(name, args.episodes)
            print(f"[{name}] {json.dumps(m['score'])} (scripted {json.dumps(m['scripted_score'])})", flush=True)
        return 0
    if args.cmd == "export":
        m = export_run(Path(args.run), args.name, f"python -m srl_gym.pretrained export {args.run} --name "
                       f"{args.name}", {}, args.episodes)
        print(json.dumps(m["score"]))
        return 0
    from srl_gym.train import build_config, build_parser, train

    recipes = load_recipes()
    names = args.name or list(recipes)
    for name in names:
        if name not in recipes:
            raise ConfigError(f"no recipe {name!r} (recipes: {', '.join(recipes)})")
    for name in names:
        r = recipes[name]
        out = Path(args.runs) / name
        targs = train_args(r, out)
        print(f"[{name}] python -m srl_gym.train {' '.join(targs)}", flush=True)
        cfg = build_config(build_parser().parse_args(targs))
        train(cfg, out, progress=False)
        m = export_run(out, name, "python -m srl_gym.pretrained build --name " + name, r,
                       r.get("episodes", args.episodes))
        print(f"[{name}] exported: {json.dumps(m['score'])} (scripted {json.dumps(m['scripted_score'])})",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
