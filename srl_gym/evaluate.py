"""``python -m srl_gym.evaluate``: evaluate a trained run or a scripted controller, deterministically.

    python -m srl_gym.evaluate runs/grasp_ppo --episodes 20 --design huo2025_baseline --json
    python -m srl_gym.evaluate runs/grasp_ppo --video runs/grasp.mp4 --plot runs/grasp_emg.png
    python -m srl_gym.evaluate --controller scripted --env srl_gym/Bracing-v0 --episodes 5

Prints the success rate, returns, the EMG proxy's % change per muscle group versus the unassisted
reference (negative = less activity) and the env's task metrics. Videos are rendered offscreen: set
``MUJOCO_GL=egl`` (Mesa) or ``osmesa`` on a machine without a display.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import yaml

from srl_gym.rendering import ensure_headless_gl

ensure_headless_gl()

import gymnasium as gym  # noqa: E402

import srl_gym  # noqa: E402,F401
from srl_gym.errors import ConfigError, SRLGymError  # noqa: E402


def scripted_controller(env):
    """The scripted controller of an env id (``agents.scripted``)."""
    from agents.scripted import AnalyticBracingAgent, GaitReplayAgent, IKGraspAgent, STSSupportAgent, WELiBotPDAgent

    spec_id = env.spec.id if env.spec is not None else ""
    if hasattr(env.unwrapped, "parallel") and getattr(env.unwrapped, "agent", None) == "srl":
        return env.unwrapped.parallel.scripted_srl()  # a HumanSRL-* view: the task's scripted SRL
    table = {"srl_gym/GraspReach-v0": IKGraspAgent, "srl_gym/Bracing-v0": AnalyticBracingAgent,
             "srl_gym/WELiBotAssist-v0": WELiBotPDAgent, "srl_gym/SitToStand-v0": STSSupportAgent,
             "srl_gym/GaitFollow-v0": GaitReplayAgent}
    if spec_id not in table:
        raise ConfigError(f"no scripted controller for {spec_id!r} (available: {', '.join(table)})")
    return table[spec_id](env)


class _Recorder:
    """Per-step series of one episode (EMG, human and SRL torques) for --plot."""

    def __init__(self):
        self.emg, self.emg_ref, self.tau_h, self.t = [], [], [], []

    def add(self, info: dict, t: float) -> None:
        if "emg" in info:
            self.emg.append(info["emg"])
            self.emg_ref.append(info["emg_unassisted"])
        if "tau_h" in info:
            self.tau_h.append(np.asarray(info["tau_h"]))
        self.t.append(t)


def run_episodes(env, policy, episodes: int, seed: int, frames: list | None = None, recorder: _Recorder | None = None,
                 vec=None) -> dict:
    """Roll out ``episodes`` with ``policy(obs) -> action`` (``vec``: a 1-env VecEnv for trained runs)."""
    returns, successes, emg_sum, ref_sum, steps, extra = [], [], {}, {}, 0, {"tau_h_sq": [], "distance": []}
    final: dict[str, list] = {}
    diverged = 0
    for ep in range(episodes):
        if vec is not None:
            vec.seed(seed + ep)
            obs = vec.reset()
        else:
            obs, _ = env.reset(seed=seed + ep)
            if hasattr(policy, "reset"):
                policy.reset()
        total, info, t = 0.0, {}, 0.0
        while True:
            action = policy(obs)
            if vec is not None:
                obs, r, done, infos = vec.step(action)
                info, total, end = infos[0], total + float(r[0]), bool(done[0])
            else:
                obs, r, term, trunc, info = env.step(action)
                total, end = total + r, term or trunc
            t += env.unwrapped.dt
            steps += 1
            for k, v in info.get("emg", {}).items():
                emg_sum[k] = emg_sum.get(k, 0.0) + v
                ref_sum[k] = ref_sum.get(k, 0.0) + info["emg_unassisted"][k]
            for k in extra:
                if info.get(k) is not None:
                    extra[k].append(float(info[k]))
            diverged += bool(info.get("physics_diverged", False))
            if frames is not None and ep == 0:
                frames.append(env.unwrapped.render())
            if recorder is not None and ep == 0:
                recorder.add(info, t)
            if end:
                break
        returns.append(total)
        for k in ("displacement", "emg_mav", "emg_mav_unassisted", "tracking_rms", "grf_peak", "cop_metrics",
                  "stance_overlap"):  # end of episode
            if k in info:
                final.setdefault(k, []).append(info[k])
        if "is_success" in info:  # envs without a success criterion (Bracing-v0) report None, not 0
            successes.append(bool(info["is_success"]))
    change = {k: (100.0 * (emg_sum[k] - ref_sum[k]) / ref_sum[k] if ref_sum[k] > 1e-9 * steps else 0.0)
              for k in emg_sum}
    out = {"episodes": episodes, "success_rate": float(np.mean(successes)) if successes else None,
           "return_mean": float(np.mean(returns)),
           "return_std": float(np.std(returns)), "returns": [float(r) for r in returns],
           "diverged_episodes": diverged}
    if emg_sum:
        out["emg_change_pct"] = change
        out["emg_mean"] = {k: v / steps for k, v in emg_sum.items()}
    for k, v in extra.items():
        if v:
            out[f"{k}_mean"] = float(np.mean(v))
    out.update(_final_metrics(final))
    return out


def _final_metrics(final: dict) -> dict:
    """Metrics of the episodes' last ``info``: repeatability R (Jiang eq. 46) of the end-point displacements,
    the % change of the EMG MAV over the motion (eq. 45 windows) and the tracking RMS."""
    out = {}
    if len(final.get("displacement", [])) >= 2:
        from srl_gym.envs.welibot import repeatability

        D = np.asarray(final["displacement"])
        out["displacement_mean_mm"] = (1000 * D.mean(axis=0)).tolist()
        out["repeatability_mm"] = 1000 * repeatability(D)
    if final.get("emg_mav"):
        mav = {k: float(np.mean([e[k] for e in final["emg_mav"]])) for k in final["emg_mav"][0]}
        ref = {k: float(np.mean([e[k] for e in final["emg_mav_unassisted"]])) for k in mav}
        out["emg_mav"], out["emg_mav_unassisted"] = mav, ref
        out["emg_mav_change_pct"] = {k: 100.0 * (mav[k] - ref[k]) / ref[k] if ref[k] > 0 else 0.0 for k in mav}
    if final.get("tracking_rms"):
        out["tracking_rms_mm"] = 1000 * float(np.mean(final["tracking_rms"]))
    if final.get("grf_peak"):
        out["grf_peak"] = {k: float(np.mean([g[k] for g in final["grf_peak"]])) for k in final["grf_peak"][0]}
    cop = [c for c in final.get("cop_metrics", []) if c is not None]
    if cop:  # CoP sway of the walking task (Huo Figs. 17-18)
        out["cop_metrics"] = {k: float(np.nanmean([c[k] for c in cop])) for k in cop[0]}
    overlap = [v for v in final.get("stance_overlap", []) if v is not None]
    if overlap:
        out["stance_overlap"] = float(np.mean(overlap))
    return out


def _change(a: dict, b: dict) -> dict:
    return {k: 100.0 * (a[k] - b[k]) / b[k] if abs(b[k]) > 1e-12 else 0.0 for k in a if k in b}


#: The paper's measured assistance (Huo et al. 2025, §IV-D and abstract), printed beside ours.
PAPER_ASSISTANCE = {
    "srl_gym/SitToStand-v0": {"thigh_emg_change_pct": -25.1, "peak_grf_change_pct": [-11.3, -18.5],
                              "patients_sts_emg_change_pct": -6.2},
    # walking: optimised vs pre-optimisation design (not vs no SRL): calf EMG of the leg opposite the SRL,
    # CoP mediolateral deviation; peak GRF and AP deviation not significantly changed
    "srl_gym/GaitFollow-v0": {"calf_emg_change_one_leg_optimal_vs_baseline_pct": -12.7,
                              "cop_ml_deviation_change_optimal_vs_baseline_pct": -16.6},
}


def compare_without_device(env_id: str, rep: dict, episodes: int, seed: int, env_kwargs: dict | None = None) -> dict:
    """The same episodes without the device (the env's ``NO_DEVICE_KWARGS``, zero actions): mean EMG-proxy
    activity per muscle and peak GRF per leg, and the % change of ``rep``'s values against them."""
    env = gym.make(env_id, **(env_kwargs or {}), **env_kwargs_no_device(env_id))
    zero = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
    base = run_episodes(env, lambda obs: zero, episodes, seed)
    out = {"no_device": {k: base[k] for k in ("success_rate", "emg_mean", "grf_peak", "cop_metrics") if k in base}}
    if "cop_metrics" in rep and "cop_metrics" in base:
        out["cop_change_vs_no_device_pct"] = _change(rep["cop_metrics"], base["cop_metrics"])
    if "emg_mean" in rep and "emg_mean" in base:
        out["emg_change_vs_no_device_pct"] = _change(rep["emg_mean"], base["emg_mean"])
    if "grf_peak" in rep and "grf_peak" in base:
        out["grf_peak_change_vs_no_device_pct"] = _change(rep["grf_peak"], base["grf_peak"])
    env.close()
    return out


def env_kwargs_no_device(env_id: str) -> dict:
    """The env class's ``NO_DEVICE_KWARGS`` (the same human without the device), ``{}`` if it has none."""
    from gymnasium.envs.registration import load_env_creator

    return dict(getattr(load_env_creator(gym.spec(env_id).entry_point), "NO_DEVICE_KWARGS", {}))


def assistance_report(env_id: str, controller: str = "scripted", designs=("huo2025_baseline", "huo2025_optimal"),
                      n_episodes: int = 3, seed: int = 1_000_000, env_kwargs: dict | None = None) -> dict:
    """The paper's assistance metrics per design with the scripted controller (EMG % change per muscle and leg,
    peak GRF per leg, success) against the same human without the SRL, beside the paper's measured numbers."""
    if controller != "scripted":
        raise ConfigError(f"assistance_report supports controller='scripted', got {controller!r}")
    if not env_kwargs_no_device(env_id):
        raise ConfigError(f"{env_id} has no no-device variant to compare with (NO_DEVICE_KWARGS)")
    out = {"env": env_id, "episodes": n_episodes, "paper": PAPER_ASSISTANCE.get(env_id, {}), "designs": {}}
    for name in designs:
        rep = evaluate_controller(env_id, n_episodes, name, env_kwargs=env_kwargs, seed=seed)
        out["designs"][name] = {k: rep[k] for k in ("success_rate", "emg_mean", "grf_peak", "no_device",
                                                     "emg_change_vs_no_device_pct", "grf_peak_change_vs_no_device_pct",
                                                     "cop_metrics", "cop_change_vs_no_device_pct", "stance_overlap")
                                if k in rep}
    names = list(out["designs"])
    if len(names) >= 2:  # the paper's walking numbers compare the optimised design with the pre-optimisation one
        first, last = out["designs"][names[0]], out["designs"][names[-1]]
        cmp = {"designs": [names[-1], names[0]], "emg_change_pct": _change(last["emg_mean"], first["emg_mean"])}
        if "cop_metrics" in last and "cop_metrics" in first:
            cmp["cop_change_pct"] = _change(last["cop_metrics"], first["cop_metrics"])
        out["last_vs_first_design"] = cmp
    return out


def format_assistance_table(rep: dict) -> str:
    """Markdown table of an :func:`assistance_report`: one row per design (and the no-SRL reference), % changes vs
    the same human without the SRL, then the paper's measured numbers."""
    names = list(rep["designs"])
    first = rep["designs"][names[0]]
    muscles = list(first.get("emg_change_vs_no_device_pct", {}))
    legs = list(first.get("grf_peak", {}))
    cop = list(first.get("cop_metrics", {}))
    head = (["design", "success"] + [f"EMG {m}" for m in muscles] + [f"peak GRF {g}" for g in legs]
            + [f"CoP {c}" for c in cop] + (["stance overlap"] if "stance_overlap" in first else []))
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    base = first["no_device"]
    row = ["no SRL", format_rate(base.get("success_rate"))] + [f"{base['emg_mean'][m]:.4f}" for m in muscles]
    row += [f"{base['grf_peak'][g]:.0f} N" for g in legs] + [f"{base['cop_metrics'][c]:.1f}" for c in cop]
    lines.append("| " + " | ".join(row + ([""] if "stance_overlap" in first else [])) + " |")
    for name in names:
        d = rep["designs"][name]
        row = [name, format_rate(d.get("success_rate"))]
        row += [f"{d['emg_change_vs_no_device_pct'][m]:+.1f} %" for m in muscles]
        row += [f"{d['grf_peak_change_vs_no_device_pct'][g]:+.1f} %" for g in legs]
        row += [f"{d['cop_change_vs_no_device_pct'][c]:+.1f} %" for c in cop]
        if "stance_overlap" in d:
            row.append(f"{d['stance_overlap']:.3f}")
        lines.append("| " + " | ".join(row) + " |")
    out = [f"{rep['env']}: scripted controller, {rep['episodes']} episodes per design; % change vs no SRL", ""] + lines
    if "last_vs_first_design" in rep:
        c = rep["last_vs_first_design"]
        out += ["", f"{c['designs'][0]} vs {c['designs'][1]}: EMG "
                + ", ".join(f"{k} {v:+.1f} %" for k, v in c["emg_change_pct"].items())
                + ("; CoP " + ", ".join(f"{k} {v:+.1f} %" for k, v in c["cop_change_pct"].items())
                   if "cop_change_pct" in c else "")]
    if rep.get("paper"):
        out += ["", "paper (Huo 2025): " + ", ".join(f"{k} {v}" for k, v in rep["paper"].items())]
    return "\n".join(out)


def _design_kwargs(design: str | None) -> dict:
    if design is None:
        return {}
    from srl_gym.design import SRLDesign

    parts = design.replace(",", " ").split()
    d = SRLDesign.preset(design) if len(parts) == 1 else SRLDesign.from_vector([float(p) for p in parts])
    return {"design": d.to_vector().tolist()}


def run_env_kwargs(cfg: dict, design: str | None = None) -> dict:
    """The env kwargs of a run's ``config.yaml`` with ``design`` applied: a run trained over randomised designs
    (``randomize_design: true``, e.g. the design-conditioned policies of the design loop) is evaluated on that
    one design, not on new random ones."""
    env_kwargs = {**cfg.get("env_kwargs", {}), **_design_kwargs(design)}
    if design is not None and env_kwargs.get("randomize_design"):
        env_kwargs["randomize_design"] = False
    return env_kwargs


def open_run(run_dir: str | Path, design: str | None = None, render_mode: str | None = None):
    """A run folder of ``srl_gym.train`` ready to roll out: ``(cfg, env, vec, policy)`` with ``vec`` the 1-env
    (normalised) VecEnv over ``env`` and ``policy(obs)`` the deterministic action of the saved model."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from srl_gym.train import algo_class

    run = Path(run_dir)
    cfg_path = run / "config.yaml"
    if not cfg_path.exists() or not (run / "model.zip").exists():
        raise ConfigError(f"{run} is not a run folder of srl_gym.train (needs config.yaml and model.zip)")
    cfg = yaml.safe_load(cfg_path.read_text())
    render = {"render_mode": render_mode} if render_mode else {}
    env = gym.make(cfg["env"], **run_env_kwargs(cfg, design), **render)
    vec = DummyVecEnv([lambda: env])
    if (run / "vecnormalize.pkl").exists():
        vec = VecNormalize.load(str(run / "vecnormalize.pkl"), vec)
        vec.training = False
        vec.norm_reward = False
    model = algo_class(cfg["algo"]).load(run / "model.zip", device="cpu")

    def policy(obs):
        return model.predict(obs, deterministic=True)[0]

    return cfg, env, vec, policy


def evaluate_run(run_dir: str | Path, episodes: int = 10, design: str | None = None, seed: int = 1_000_000,
                 video: str | Path | None = None, plot: str | Path | None = None) -> dict:
    """Evaluate a run folder of ``srl_gym.train`` deterministically."""
    cfg, env, vec, policy = open_run(run_dir, design, "rgb_array" if video else None)
    frames = [] if video else None
    rec = _Recorder() if plot else None
    out = run_episodes(env, policy, episodes, seed, frames, rec, vec=vec)
    out = {"env": cfg["env"], "algo": cfg["algo"], "design": _env_design(env), **out}
    _write_media(env, frames, rec, video, plot)
    if env_kwargs_no_device(cfg["env"]):
        out.update(compare_without_device(cfg["env"], out, episodes, seed, run_env_kwargs(cfg, design)))
    return out


def _env_design(env) -> list | None:
    d = getattr(env.unwrapped, "design", None)
    return None if d is None else d.to_vector().tolist()


class _ControllerPolicy:
    """A controller with SB3's ``predict()`` as the ``policy(obs) -> action`` of :func:`run_episodes`."""

    def __init__(self, ctrl):
        self.ctrl = ctrl

    def __call__(self, obs):
        return self.ctrl.predict(obs)[0]

    def reset(self):
        self.ctrl.reset()


def evaluate_controller(env_id: str, episodes: int = 10, design: str | None = None, env_kwargs: dict | None = None,
                        seed: int = 1_000_000, video=None, plot=None) -> dict:
    """Evaluate the env's scripted controller through the same loop as trained policies."""
    from srl_gym.train import check_env_id

    check_env_id(env_id)
    render = {"render_mode": "rgb_array"} if video else {}
    env = gym.make(env_id, **(env_kwargs or {}), **_design_kwargs(design), **render)
    frames = [] if video else None
    rec = _Recorder() if plot else None
    out = {"env": env_id, "algo": "scripted", "design": _env_design(env),
           **run_episodes(env, _ControllerPolicy(scripted_controller(env)), episodes, seed, frames, rec)}
    _write_media(env, frames, rec, video, plot)
    if env_kwargs_no_device(env_id):  # e.g. SitToStand-v0: the same human without the SRL
        out.update(compare_without_device(env_id, out, episodes, seed, env_kwargs))
    variants = getattr(env.unwrapped, "EVAL_VARIANTS", {})
    for key, values in variants.items():  # e.g. WELiBot: one report per motion type
        if key in (env_kwargs or {}):
            continue
        out["variants"] = {}
        for v in values:
            venv = gym.make(env_id, **{**(env_kwargs or {}), key: v}, **_design_kwargs(design))
            out["variants"][f"{key}={v}"] = run_episodes(venv, _ControllerPolicy(scripted_controller(venv)), episodes,
                                                         seed)
            venv.close()
    return out


def _write_media(env, frames, rec, video, plot) -> None:
    if video and frames:
        import imageio

        Path(video).parent.mkdir(parents=True, exist_ok=True)
        imageio.mimsave(str(video), frames, fps=int(round(1.0 / env.unwrapped.dt)), macro_block_size=1)
    if plot and rec is not None and rec.t:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        n = 2 if rec.tau_h else 1
        fig, axes = plt.subplots(n, 1, figsize=(10, 3.6 * n), squeeze=False)
        ax = axes[0, 0]
        if rec.emg:
            names = sorted(rec.emg[0], key=lambda k: -np.mean([e[k] for e in rec.emg]))[:6]
            for i, k in enumerate(names):
                ax.plot(rec.t[: len(rec.emg)], [e[k] for e in rec.emg], c=f"C{i}", label=k)
                ax.plot(rec.t[: len(rec.emg)], [e[k] for e in rec.emg_ref], c=f"C{i}", ls=":")
            ax.set_ylabel("activation (fraction of MVC)")
            ax.set_title("EMG proxy: solid = with the SRL, dotted = unassisted reference")
            ax.legend(fontsize=8, ncol=3)
        if rec.tau_h:
            T = np.array(rec.tau_h)
            labels = getattr(env.unwrapped, "TAU_H_LABELS", None) or [f"tau_{j + 1}H" for j in range(T.shape[1])]
            for j in range(T.shape[1]):
                axes[1, 0].plot(rec.t[: len(T)], T[:, j], label=labels[j])
            axes[1, 0].set_ylabel("human joint torque [N m]")
            axes[1, 0].legend()
        axes[-1, 0].set_xlabel("time [s]")
        fig.tight_layout()
        Path(plot).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(plot, dpi=100)
        plt.close(fig)


def format_rate(rate: float | None) -> str:
    """A success rate for printing; ``n/a`` for envs that define no success criterion."""
    return "n/a" if rate is None else f"{rate:.2f}"


def _print(rep: dict) -> None:
    print(f"{rep['env']} ({rep['algo']}), design {rep.get('design')}: {rep['episodes']} episodes")
    print(f"  success rate {format_rate(rep['success_rate'])}, "
          f"return {rep['return_mean']:.2f} ± {rep['return_std']:.2f}")
    for k in ("tau_h_sq_mean", "distance_mean"):
        if k in rep:
            print(f"  {k} = {rep[k]:.4g}")
    if "emg_change_pct" in rep:
        active = sorted(rep["emg_mean"], key=lambda k: -rep["emg_mean"][k])[:8]
        print("  EMG proxy, % change vs unassisted (most active groups): "
              + ", ".join(f"{k} {rep['emg_change_pct'][k]:+.1f}%" for k in active))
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
    print(f"  vs the same human without the SRL (no-device success {format_rate(rep['no_device']['success_rate'])}):")
    print("    EMG proxy % change: " + ", ".join(f"{k} {v:+.1f}%" for k, v in ch.items()))
    if "grf_peak_change_vs_no_device_pct" in rep:
        print("    peak GRF % change: " + ", ".join(f"{k} {v:+.1f}%" for k, v in
                                                   rep["grf_peak_change_vs_no_device_pct"].items()))
    if "cop_change_vs_no_device_pct" in rep:
        cop = rep["cop_change_vs_no_device_pct"]
        print("    CoP sway % change: " + ", ".join(f"{k} {v:+.1f}%" for k, v in cop.items()))
    if paper:
        print("    paper (Huo 2025): " + ", ".join(f"{k} {v}" for k, v in paper.items()))


def _print_final(rep: dict, pad: str) -> None:
    if "tracking_rms_mm" in rep:
        print(f"{pad}tracking RMS {rep['tracking_rms_mm']:.2f} mm")
    if "emg_mav_change_pct" in rep:
        print(f"{pad}EMG MAV (eq. 45, 300 ms RMS), % change vs unassisted: "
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m srl_gym.evaluate", description=__doc__.splitlines()[0])
    ap.add_argument("run", nargs="?", help="run folder of srl_gym.train")
    ap.add_argument("--model", default=None, help="same as RUN (a run folder)")
    ap.add_argument("--controller", choices=["scripted"], default=None, help="evaluate a scripted controller")
    ap.add_argument("--env", default=None, help="env id for --controller")
    ap.add_argument("--design", default=None, help="SRL design: preset or 'l1,l2,l3,l4,c'")
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1_000_000, help="first evaluation seed")
    ap.add_argument("--video", default=None, help="MP4 path for one episode")
    ap.add_argument("--plot", default=None, help="PNG path for the EMG / torque time series")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--assistance", default=None, metavar="DESIGNS",
                    help="with --controller scripted: assistance_report over these comma-separated designs "
                         "(e.g. huo2025_baseline,huo2025_optimal), printed as a table beside the paper's numbers")
    args = ap.parse_args(argv)
    try:
        if args.episodes < 1:
            raise ConfigError(f"--episodes must be >= 1, got {args.episodes}")
        if args.assistance is not None:
            if not (args.controller and args.env):
                raise ConfigError("--assistance needs --controller scripted --env ID")
            designs = tuple(d.strip() for d in args.assistance.split(",") if d.strip())
            if not designs:
                raise ConfigError(f"--assistance needs at least one design, got {args.assistance!r}")
            rep = assistance_report(args.env, args.controller, designs, args.episodes, args.seed)
            print(json.dumps(rep) if args.json else format_assistance_table(rep))
            return 0
        if args.controller:
            if not args.env:
                raise ConfigError("--controller scripted needs --env ID")
            rep = evaluate_controller(args.env, args.episodes, args.design, seed=args.seed, video=args.video,
                                      plot=args.plot)
        else:
            run = args.run or args.model
            if not run:
                raise ConfigError("give a run folder (or --controller scripted --env ID)")
            rep = evaluate_run(run, args.episodes, args.design, args.seed, args.video, args.plot)
    except SRLGymError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    rep.pop("returns", None) if not args.json else None
    if args.json:
        print(json.dumps(rep))
    else:
        _print(rep)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
