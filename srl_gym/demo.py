"""``python -m srl_gym.demo``: the README's main job (``make demo``).

1. builds the default SRL + human scene, prints its summary and renders it (``scene_<task>.png``);
2. evaluates the shipped pretrained GraspReach-v0 agent (`srl_gym.pretrained`) beside the scripted IK controller on
   the same seeded episodes and prints a results table; ``--train-steps N`` also trains a fresh PPO policy for N
   steps with the shipped config and adds it to the table (off by default: plain PPO does not learn the task within
   a demo's minutes, docs/baselines.md);
3. writes a video and an EMG plot of the pretrained agent (``grasp_pretrained.mp4`` / ``.png``).
Everything lands in ``--out`` (default ``runs/demo``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from srl_gym.rendering import ensure_headless_gl

ensure_headless_gl()

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from srl_gym.design import PRESETS, SRLDesign  # noqa: E402
from srl_gym.errors import run_cli  # noqa: E402
from srl_gym.models import TASKS, make_scene  # noqa: E402
from srl_gym.rendering import render_cameras  # noqa: E402


def _parse_design(text: str | None) -> SRLDesign:
    if text is None:
        return SRLDesign.coerce(None)
    if text in PRESETS:
        return PRESETS[text]
    try:
        values = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        return SRLDesign.preset(text)  # raises with the list of presets
    return SRLDesign.from_vector(values)


def _demo_posture(scene, data: mujoco.MjData) -> None:
    """A representative posture: in upper-limb mode the SRL reaches forward over the table."""
    m = scene.model
    data.qpos[:] = m.key_qpos[0]
    if scene.mode == "upper":
        for name, deg in (("q1", 80.0), ("q2", 70.0), ("q3", 30.0), ("q4", -20.0)):
            data.qpos[m.joint("srl/" + name).qposadr[0]] = np.deg2rad(deg)
        data.qpos[m.joint("human/shoulder_flex_l").qposadr[0]] = np.deg2rad(40.0)
        data.qpos[m.joint("human/elbow_flex_l").qposadr[0]] = np.deg2rad(60.0)
    mujoco.mj_forward(m, data)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m srl_gym.demo", description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="grasp_reach", choices=list(TASKS), help="scene to build")
    parser.add_argument("--design", default=None,
                        help=f"preset ({', '.join(PRESETS)}) or 5 numbers 'l1 l2 l3 l4 c' [m]")
    parser.add_argument("--human", default="healthy_male", help="human config name or YAML path")
    parser.add_argument("--out", default="runs/demo", help="output folder for the PNG and summary JSON")
    parser.add_argument("--width", type=int, default=480, help="width of each camera view [px]")
    parser.add_argument("--train-steps", type=int, default=0,
                        help="also train a fresh PPO policy for this many steps (default 0: none)")
    parser.add_argument("--episodes", type=int, default=10, help="evaluation episodes per controller")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    args = parser.parse_args(argv)
    return run_cli(lambda: _run(args), args.debug)


def _run(args) -> int:
    design = _parse_design(args.design)
    scene = make_scene(design, args.human, args.task)
    summary = scene.summary()
    _print_summary(summary)

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    data = mujoco.MjData(scene.model)
    _demo_posture(scene, data)
    cams = ("side", "front", "track")
    images = render_cameras(scene.model, data, cams, width=args.width, height=args.width)
    png = out / f"scene_{args.task}.png"
    _save_png(np.concatenate(images, axis=1), png)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"rendered {', '.join(cams)} views -> {png}")
    print(f"summary -> {out / 'summary.json'}")
    if args.task == "grasp_reach":
        _train_and_evaluate(args, design, out)
    return 0


def _train_and_evaluate(args, design: SRLDesign, out: Path) -> None:
    """Steps 2-3: the pretrained agent beside the scripted controller (and an optional fresh PPO run), video, plot."""
    from rich.console import Console
    from rich.table import Table

    from srl_gym.evaluate import evaluate_controller, evaluate_run, format_rate
    from srl_gym.pretrained import PretrainedAgent, agent_for

    env_id = "srl_gym/GraspReach-v0"
    vec = ",".join(f"{v:g}" for v in design.to_vector())
    rows = []
    name = agent_for(env_id)
    m = PretrainedAgent(name).manifest
    method = f"residual PPO x{m['residual']:g} over the IK controller" if m.get("residual") is not None else (
        "BC + PPO" if m.get("pretrain") else "PPO")
    ck = str(m.get("checkpoint", "final"))
    steps = f"{m['n_timesteps']:,} training steps" + (f", {ck}" if ck.startswith("checkpoint") else "")
    print(f"evaluating the pretrained agent {name!r} ({method}, {steps}) and the scripted IK controller on "
          f"{args.episodes} episodes ...")
    rep = evaluate_controller(env_id, args.episodes, vec, controller="pretrained", video=out / "grasp_pretrained.mp4",
                              plot=out / "grasp_pretrained_emg.png")
    rows.append((f"pretrained agent ({method})", rep))
    rows.append(("scripted IK controller", evaluate_controller(env_id, args.episodes, vec)))
    if args.train_steps > 0:
        from srl_gym.train import build_config, build_parser, train

        targs = build_parser().parse_args(["--env", env_id, "--algo", "ppo", "--total-timesteps", str(args.train_steps),
                                           "--design", vec, "--seed", "0"])
        cfg = build_config(targs)
        print(f"training PPO on {env_id} for {args.train_steps} steps (shipped config configs/train/ppo.yaml) ...")
        mt = train(cfg, out / "ppo", progress=True)
        rows.append((f"fresh PPO, {mt['train_steps']} steps ({mt['train_wall_time_s']:.0f} s)",
                     evaluate_run(out / "ppo", episodes=args.episodes, design=vec)))
    table = Table(title=f"{env_id}, design {vec}, {args.episodes} evaluation episodes (seeds from 1,000,000)")
    for col in ("controller", "success rate", "return", "mean tip-object distance [m]"):
        table.add_column(col)
    for label, r in rows:
        table.add_row(label, format_rate(r["success_rate"]), f"{r['return_mean']:.1f} ± {r['return_std']:.1f}",
                      f"{r.get('distance_mean', float('nan')):.3f}")
    Console().print(table)
    (out / "results.json").write_text(json.dumps([{"controller": n, **r} for n, r in rows], indent=2, default=str))
    print(f"video -> {out / 'grasp_pretrained.mp4'}, EMG plot -> {out / 'grasp_pretrained_emg.png'}, "
          f"results -> {out / 'results.json'}")


def _print_summary(summary: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"srl-gym scene: {summary['task']} (SRL {summary['srl_mode']}-limb mode)")
    table.add_column("item")
    table.add_column("value")
    d = summary["design"]
    table.add_row("design", f"l = [{d['l1']:.3f}, {d['l2']:.3f}, {d['l3']:.3f}, {d['l4']:.3f}] m, c = {d['c']:.3f} m")
    for key in ("bodies", "joints", "dofs", "actuators", "human_actuators"):
        table.add_row(key, str(summary[key]))
    table.add_row("srl actuators", ", ".join(summary["srl_actuators"]))
    table.add_row("cameras", ", ".join(summary["cameras"]))
    table.add_row("total SRL mass", f"{summary['srl_mass_kg']:.3f} kg")
    table.add_row("human mass", f"{summary['human_mass_kg']:.1f} kg")
    table.add_row("model hash", summary["model_hash"])
    Console().print(table)


def _save_png(image: np.ndarray, path: Path) -> None:
    from PIL import Image

    Image.fromarray(image).save(path)


if __name__ == "__main__":
    raise SystemExit(main())
