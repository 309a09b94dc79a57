"""``python -m srl_gym.evaluate``: evaluate a trained run or a scripted controller, deterministically.

    python -m srl_gym.evaluate runs/grasp_ppo --episodes 20 --design huo2025_baseline --json
    python -m srl_gym.evaluate runs/grasp_ppo --video runs/grasp.mp4 --plot runs/grasp_emg.png
    python -m srl_gym.evaluate --controller scripted --env srl_gym/Bracing-v0 --episodes 5

Prints the success rate, returns, the EMG proxy's % change per muscle group versus the unassisted reference of the
same episodes ("% vs unassisted": the torques the same human needs for the same motion without the device; negative
= less activity), for envs with a no-device variant the comparison with a separate rollout of the same human
without the device ("% vs no device"), and the env's task metrics. Videos are rendered offscreen: set
``MUJOCO_GL=egl`` (Mesa) or ``osmesa`` on a machine without a display.

Errors are one line on stderr naming the file or option and what is wrong: exit code 2 for a usage error (a bad
option, a path that is not a run folder, a pickle that needs ``--trust``), 1 for a failure (an empty or damaged
``model.zip`` or normalisation file, a broken ``config.yaml``, a config whose ``algo`` is not the model's); Ctrl-C
stops with one line and exit code 130. ``--debug`` shows the traceback instead.

The pieces: rollouts and per-episode metrics (`srl_gym.rollout`), the assistance report (`srl_gym.assistance`),
run folders (`srl_gym.runs`), media (`srl_gym.media`); this module is the command line on top.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from srl_gym.rendering import ensure_headless_gl

ensure_headless_gl()

import gymnasium as gym  # noqa: E402

import srl_gym  # noqa: E402,F401
from srl_gym.assistance import (  # noqa: E402
    PAPER_ASSISTANCE,
    assistance_report,
    compare_without_device,
    env_kwargs_no_device,
    format_assistance_table,
    format_change,
    format_rate,
)
from srl_gym.errors import ConfigError, SRLGymError  # noqa: E402
from srl_gym.policy import scripted_controller  # noqa: E402
from srl_gym.rollout import EpisodeRecord, run_episodes  # noqa: E402
from srl_gym.runs import RunFileError, check_env_id, design_kwargs, open_run, run_env_kwargs  # noqa: E402

__all__ = ["ConfigError", "RunFileError", "assistance_report", "evaluate_controller", "evaluate_run", "format_rate",
           "main", "open_run", "run_episodes", "scripted_controller", "ControllerPolicy"]


def _env_design(env) -> list | None:
    d = getattr(env.unwrapped, "design", None)
    return None if d is None else d.to_vector().tolist()


class ControllerPolicy:
    """A controller with SB3's ``predict()`` as the ``policy(obs) -> action`` of :func:`run_episodes`."""

    def __init__(self, ctrl, deterministic: bool = True):
        self.ctrl = ctrl
        self.deterministic = deterministic

    def __call__(self, obs):
        return self.ctrl.predict(obs, deterministic=self.deterministic)[0]

    def reset(self):
        self.ctrl.reset()


def _seed_sampling(seed: int) -> None:
    """Stochastic actions drawn reproducibly: torch's generator (SB3's policies sample with it) seeded."""
    import torch

    torch.manual_seed(seed)


def evaluate_run(run_dir: str | Path, episodes: int = 10, design: str | None = None, seed: int = 1_000_000,
                 video: str | Path | None = None, plot: str | Path | None = None, trust: bool = False,
                 deterministic: bool = True) -> dict:
    """Evaluate a run folder of ``srl_gym.train`` (nothing unpickled unless ``trust``): the policy's deterministic
    action, or with ``deterministic=False`` actions sampled from it (reproducibly: sampling is seeded with
    ``seed``)."""
    from srl_gym.media import write_media

    cfg, env, vec, policy = open_run(run_dir, design, "rgb_array" if video else None, trust=trust,
                                     deterministic=deterministic)
    frames = [] if video else None
    rec = EpisodeRecord() if plot else None
    if not deterministic:
        _seed_sampling(seed)
    out = run_episodes(env, policy, episodes, seed, frames, rec, vec=vec)
    out = {"env": cfg["env"], "algo": cfg["algo"], "design": _env_design(env), "deterministic": deterministic,
           **out}
    out["files"] = write_media(env, frames, rec, video, plot)
    if env_kwargs_no_device(cfg["env"]):
        out.update(compare_without_device(cfg["env"], out, episodes, seed, run_env_kwargs(cfg, design)))
    return out


def is_multiagent_run(run_dir: str | Path) -> bool:
    """A folder of ``srl_gym.train --multiagent`` (config.yaml with the task, srl.zip and human.zip)."""
    run = Path(run_dir)
    return (run / "srl.zip").is_file() and (run / "human.zip").is_file() and (run / "config.yaml").is_file()


def evaluate_multiagent_run(run_dir: str | Path, episodes: int = 10, seed: int = 1_000_000) -> dict:
    """Both policies of a ``--multiagent`` run together in `srl_gym.multiagent.human_srl_v0`
    (`srl_gym.multiagent.joint_train.evaluate_pair`: returns per agent, success rate, EMG proxy with and without the
    SRL), loaded without unpickling anything (`srl_gym.runs.load_model`)."""
    import types

    import yaml

    from srl_gym.multiagent.human_srl_v0 import parallel_env
    from srl_gym.multiagent.joint_train import evaluate_pair
    from srl_gym.runs import RunFileError, load_model

    run = Path(run_dir)
    try:
        cfg = yaml.safe_load((run / "config.yaml").read_text())
    except yaml.YAMLError as exc:
        raise RunFileError(f"{run / 'config.yaml'}: not valid YAML ({' '.join(str(exc).split())[:160]})") from exc
    if not isinstance(cfg, dict) or not isinstance(cfg.get("task"), str):
        raise RunFileError(f"{run / 'config.yaml'}: a multi-agent run's config needs its task "
                           f"(e.g. task: sit_to_stand)")
    env_kwargs = dict(cfg.get("env_kwargs") or {})
    env = parallel_env(task=cfg["task"], **env_kwargs)
    model_cfg = {"algo": "ppo", "policy": "MlpPolicy", "hyperparameters": dict(cfg.get("ppo") or {})}
    models = {}
    for agent in ("srl", "human"):
        spaces = types.SimpleNamespace(observation_space=env.observation_space(agent),
                                       action_space=env.action_space(agent))
        models[agent] = load_model(model_cfg, run / f"{agent}.zip", spaces, device="cpu")
    env.close()
    rep = evaluate_pair(cfg["task"], models["srl"], models["human"], episodes, seed, env_kwargs)
    return {"run": str(run), "multiagent": True, "task": cfg["task"], "seed": seed, **rep, "files": {}}


def make_controller(env, controller: str = "scripted", agent: str | None = None):
    """``"scripted"``: the id's scripted controller; ``"pretrained"``: the shipped pretrained agent (``agent`` names
    one, default the id's)."""
    if controller == "scripted":
        return scripted_controller(env)
    if controller == "pretrained":
        from srl_gym.pretrained import load_agent

        return load_agent(env, agent)
    raise ConfigError(f"--controller must be 'scripted' or 'pretrained', got {controller!r}")


def evaluate_controller(env_id: str, episodes: int = 10, design: str | None = None, env_kwargs: dict | None = None,
                        seed: int = 1_000_000, video=None, plot=None, controller: str = "scripted",
                        agent: str | None = None, deterministic: bool = True) -> dict:
    """Evaluate the env's scripted controller (or its shipped pretrained agent) through the same loop as trained
    policies; ``deterministic=False`` samples the pretrained agent's actions (a scripted controller has none to
    sample)."""
    from srl_gym.media import write_media

    check_env_id(env_id)
    if not deterministic and controller == "scripted":
        raise ConfigError("--stochastic: the scripted controller's actions are deterministic (stochastic actions are "
                          "for a run folder or --controller pretrained)")
    if not deterministic:
        _seed_sampling(seed)
    render = {"render_mode": "rgb_array"} if video else {}
    env_kwargs = dict(env_kwargs or {})
    if controller == "pretrained" and not env_kwargs:
        from srl_gym.pretrained import PretrainedAgent, agent_for

        # the agent's own training env kwargs (e.g. its action mode), unless the caller gives some
        name = agent or agent_for(env_id)
        env_kwargs = dict(PretrainedAgent(name).manifest.get("env_kwargs") or {})
        agent = name
    env = gym.make(env_id, **env_kwargs, **design_kwargs(design), **render)
    frames = [] if video else None
    rec = EpisodeRecord() if plot else None
    ctrl = make_controller(env, controller, agent)
    out = {"env": env_id, "algo": controller if controller == "scripted" else f"pretrained:{ctrl.name}",
           "design": _env_design(env), "deterministic": deterministic,
           **run_episodes(env, ControllerPolicy(ctrl, deterministic), episodes, seed, frames, rec)}
    out["files"] = write_media(env, frames, rec, video, plot)
    if env_kwargs_no_device(env_id):  # e.g. SitToStand-v0: the same human without the SRL
        out.update(compare_without_device(env_id, out, episodes, seed,
                                          {k: v for k, v in env_kwargs.items() if k != "action_mode"}))
    variants = getattr(env.unwrapped, "EVAL_VARIANTS", {})
    for key, values in variants.items():  # e.g. WELiBot: one report per motion type
        if key in env_kwargs:
            continue
        out["variants"] = {}
        for v in values:
            venv = gym.make(env_id, **{**env_kwargs, key: v}, **design_kwargs(design))
            vctrl = ControllerPolicy(make_controller(venv, controller, agent), deterministic)
            out["variants"][f"{key}={v}"] = run_episodes(venv, vctrl, episodes, seed)
            venv.close()
    return out


def _print(rep: dict) -> None:
    actions = "" if rep.get("deterministic", True) else ", stochastic actions"
    print(f"{rep['env']} ({rep['algo']}{actions}), design {rep.get('design')}: {rep['episodes']} episodes")
    print(f"  success rate {format_rate(rep['success_rate'])}, "
          f"return {rep['return_mean']:.2f} ± {rep['return_std']:.2f}")
    for k in ("tau_h_sq_mean", "distance_final", "object_to_hand_final"):
        if k in rep:
            print(f"  {k} = {rep[k]:.4g}")
    if "emg_change_pct" in rep:
        active = sorted(rep["emg_mean"], key=lambda k: -rep["emg_mean"][k])[:8]
        ref = rep.get("emg_unassisted_mean", {})
        changes = [format_change(rep["emg_change_pct"][k], rep["emg_mean"][k], ref.get(k), "unassisted")
                   for k in active]
        print("  EMG proxy, % vs unassisted (the same motion without the device, inverse dynamics; most active "
              "groups): " + ", ".join(f"{k} {c}" for k, c in zip(active, changes)))
    _print_final(rep, "  ")
    _print_assistance(rep)
    for name, sub in rep.get("variants", {}).items():
        print(f"  {name}: success {format_rate(sub['success_rate'])}, return {sub['return_mean']:.1f}")
        _print_final(sub, "    ")


def _print_assistance(rep: dict) -> None:
    if "emg_change_vs_no_device_pct" not in rep:
        return
    paper = PAPER_ASSISTANCE.get(rep["env"], {})
    ch = rep["emg_change_vs_no_device_pct"]
    print(f"  % vs no device (a separate rollout of the same human without the device; its success "
          f"{format_rate(rep['no_device']['success_rate'])}):")
    base = rep["no_device"].get("emg_mean", {})
    print("    EMG proxy: " + ", ".join(f"{k} {format_change(v, rep['emg_mean'].get(k), base.get(k), 'no device')}"
                                      for k, v in ch.items()))
    if "grf_peak_change_vs_no_device_pct" in rep:
        grf = rep["grf_peak_change_vs_no_device_pct"]
        print("    peak GRF: " + ", ".join(f"{k} {v:+.1f}%" for k, v in grf.items()))
    if "cop_change_vs_no_device_pct" in rep:
        cop = rep["cop_change_vs_no_device_pct"]
        print("    CoP sway: " + ", ".join(f"{k} {v:+.1f}%" for k, v in cop.items()))
    if paper:
        print("    paper (Huo 2025): " + ", ".join(f"{k} {v}" for k, v in paper.items()))


def _print_final(rep: dict, pad: str) -> None:
    if "tracking_rms_mm" in rep:
        print(f"{pad}tracking RMS {rep['tracking_rms_mm']:.2f} mm")
    if "emg_mav_change_pct" in rep:
        print(f"{pad}EMG MAV (eq. 45, 300 ms RMS), % vs unassisted: "
              + ", ".join(f"{k} {v:+.1f}%" for k, v in rep["emg_mav_change_pct"].items()))
    if "cop_metrics" in rep:
        c = rep["cop_metrics"]
        print(f"{pad}CoP: 95% ellipse {c['ellipse_area_cm2']:.1f} cm^2, ML SD {c['ml_sd_mm']:.1f} mm, "
              f"AP SD {c['ap_sd_mm']:.1f} mm")
    if rep.get("stance_overlap") is not None:
        print(f"{pad}SRL stance overlap with the followed leg {rep['stance_overlap']:.3f}")
    if "repeatability_mm" in rep:
        dx = ", ".join(f"{v:+.2f}" for v in rep["displacement_mean_mm"])
        print(f"{pad}mean displacement ({dx}) mm, repeatability R = {rep['repeatability_mm']:.3f} mm (eq. 46)")


class _ArgumentParser(argparse.ArgumentParser):
    """``argparse`` whose usage errors are one line (exit code 2)."""

    def error(self, message: str):
        print(f"error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    ap = _ArgumentParser(prog="python -m srl_gym.evaluate", description=__doc__.splitlines()[0])
    ap.add_argument("run", nargs="?", help="run folder of srl_gym.train")
    ap.add_argument("--model", default=None, help="same as RUN (a run folder)")
    ap.add_argument("--controller", choices=["scripted", "pretrained"], default=None,
                    help="evaluate the env's scripted controller or its shipped pretrained agent")
    ap.add_argument("--agent", default=None, help="with --controller pretrained: the agent's name "
                                                  "(python -m srl_gym.pretrained list; default the env's)")
    ap.add_argument("--env", default=None, help="env id for --controller (a run folder is evaluated on its own env)")
    ap.add_argument("--design", default=None, help="SRL design: preset or 'l1,l2,l3,l4,c'")
    ap.add_argument("--episodes", type=int, default=10, metavar="N",
                    help="number of evaluation episodes, seeds SEED .. SEED+N-1 (default 10)")
    ap.add_argument("--seed", type=int, default=1_000_000, help="first evaluation seed (episode e uses seed + e)")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--deterministic", dest="deterministic", action="store_true", default=True,
                      help="the policy's most likely action (the default, as rl_zoo3's enjoy)")
    mode.add_argument("--stochastic", dest="deterministic", action="store_false",
                      help="actions sampled from the policy (seeded with --seed: reproducible)")
    ap.add_argument("--video", default=None, metavar="PATH", help="MP4 path for the first episode")
    ap.add_argument("--plot", default=None, metavar="PATH", help="PNG path for the first episode's EMG / torque "
                                                                 "time series")
    ap.add_argument("--json", action="store_true", help="print one JSON object (the paths of written files then go "
                                                        "to stderr)")
    ap.add_argument("--json-file", default=None, metavar="PATH", help="also write the report as JSON to PATH")
    ap.add_argument("--assistance", default=None, metavar="DESIGNS",
                    help="with --controller scripted: assistance_report over these comma-separated designs "
                         "(e.g. huo2025_baseline,huo2025_optimal), printed as a table beside the paper's numbers")
    ap.add_argument("--trust", action="store_true",
                    help="load pickled objects of the run folder (an old vecnormalize.pkl, unknown objects in "
                         "model.zip); they can run code: only for files you made")
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error")
    return ap


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _check_output(flag: str, path: str | None) -> None:
    """A usage error before any rollout for an output path that cannot be written."""
    if path is None:
        return
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{flag} {path}: is a folder, give a file path")
    parent = next((a for a in p.absolute().parents if a.exists()), None)
    if parent is None or not parent.is_dir():
        raise ConfigError(f"{flag} {path}: {parent} is not a folder")
    import os

    if not os.access(parent, os.W_OK):
        raise ConfigError(f"{flag} {path}: {parent} is not writable")


def _evaluate(args) -> int:
    if args.episodes < 1:
        raise ConfigError(f"--episodes must be >= 1, got {args.episodes}")
    for flag in ("video", "plot", "json_file"):
        _check_output(f"--{flag.replace('_', '-')}", getattr(args, flag))
    if args.assistance is not None:
        if not (args.controller and args.env):
            raise ConfigError("--assistance needs --controller scripted --env ID")
        if not args.deterministic:
            raise ConfigError("--stochastic does not apply to --assistance (scripted controllers)")
        designs = tuple(d.strip() for d in args.assistance.split(",") if d.strip())
        if not designs:
            raise ConfigError(f"--assistance needs at least one design, got {args.assistance!r}")
        rep = assistance_report(args.env, args.controller, designs, args.episodes, args.seed)
        _write_json(rep, args)
        print(json.dumps(rep) if args.json else format_assistance_table(rep))
        if args.json_file:
            print(f"wrote json: {args.json_file}", file=sys.stderr if args.json else sys.stdout)
        return 0
    if args.controller:
        if not args.env:
            raise ConfigError(f"--controller {args.controller} needs --env ID")
        rep = evaluate_controller(args.env, args.episodes, args.design, seed=args.seed, video=args.video,
                                  plot=args.plot, controller=args.controller, agent=args.agent,
                                  deterministic=args.deterministic)
    else:
        run = args.run or args.model
        if not run:
            raise ConfigError("give a run folder (or --controller scripted --env ID)")
        if args.env:
            raise ConfigError(f"--env {args.env} with a run folder: the run is evaluated on its own env (its "
                              f"config.yaml); --env is for --controller")
        if is_multiagent_run(run):
            for flag in ("design", "video", "plot"):
                if getattr(args, flag):
                    raise ConfigError(f"--{flag} does not apply to a multi-agent run ({run}: human and SRL policies)")
            rep = evaluate_multiagent_run(run, args.episodes, args.seed)
            _write_json(rep, args)
            if args.json:
                print(json.dumps(rep))
            else:
                print(f"{run}: human_srl_v0[{rep['task']}], {rep['episodes']} episodes (seeds {args.seed}+e): success "
                      f"{rep['success_rate']:.0%}, return human {rep['return_human']:.2f}, SRL {rep['return_srl']:.2f}"
                      + (f"; EMG proxy {rep['emg_mean']:.4f} with the SRL, {rep['emg_unassisted_mean']:.4f} "
                         f"unassisted" if rep.get("emg_mean") is not None else ""))
            if args.json_file:
                print(f"wrote json: {args.json_file}", file=sys.stderr if args.json else sys.stdout)
            return 0
        rep = evaluate_run(run, args.episodes, args.design, args.seed, args.video, args.plot, trust=args.trust,
                           deterministic=args.deterministic)
    for kind, flag in (("video", args.video), ("plot", args.plot)):
        if flag and kind not in rep["files"]:
            print(f"warning: no {kind} written to {flag} (the episode produced no "
                  f"{'frames' if kind == 'video' else 'per-step infos'})", file=sys.stderr)
    _write_json(rep, args)
    if args.json:
        print(json.dumps(rep))
    else:
        rep.pop("returns", None)
        _print(rep)
    # every written file, on stderr when stdout is one JSON object
    for kind, path in rep["files"].items():
        print(f"wrote {kind}: {path}", file=sys.stderr if args.json else sys.stdout)
    return 0


def _write_json(rep: dict, args) -> None:
    if not args.json_file:
        return
    path = Path(args.json_file)
    path.parent.mkdir(parents=True, exist_ok=True)
    rep.setdefault("files", {})["json"] = str(path)
    path.write_text(json.dumps(rep, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit code (0 ok, 1 failure, 2 usage error, 130 Ctrl-C)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error, already printed on one line (2)
        return int(exc.code or 0)
    try:
        return _evaluate(args)
    except KeyboardInterrupt:
        if args.debug:
            raise
        print("evaluation interrupted (Ctrl-C); nothing more written", file=sys.stderr)
        return 130
    except SRLGymError as exc:
        if args.debug:
            raise
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 2 if isinstance(exc, ConfigError) else 1
    except Exception as exc:  # noqa: BLE001 - one line unless --debug
        if args.debug:
            raise
        print(f"error: {type(exc).__name__}: {_one_line(exc)} (rerun with --debug for the traceback)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
