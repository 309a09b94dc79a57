"""Assistance reports (Huo §IV-D): the device against the same human without it, beside the paper's numbers.

Two comparisons are reported, each under its own name (DESIGN.md decision 12):
- ``emg_change_pct`` ("% vs unassisted"): the EMG proxy with the device against the unassisted reference of the
  same episodes (the torques the same human needs for the same motion without the device, by inverse dynamics);
- ``emg_change_vs_no_device_pct`` ("% vs no device"): against a separate rollout of the env's no-device variant
  (``NO_DEVICE_KWARGS``, zero actions), where the human moves on its own.
Both leave a muscle's EMG change undefined (None) where its reference activity is below
``srl_gym.envs.base.MIN_REFERENCE_ACTIVATION`` (0.5 % MVC); reports then print the two levels.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from srl_gym.envs.base import percent_change
from srl_gym.errors import ConfigError
from srl_gym.rollout import run_episodes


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
        out["emg_change_vs_no_device_pct"] = {k: percent_change(v, base["emg_mean"][k])
                                              for k, v in rep["emg_mean"].items() if k in base["emg_mean"]}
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
        from srl_gym.evaluate import evaluate_controller

        rep = evaluate_controller(env_id, n_episodes, name, env_kwargs=env_kwargs, seed=seed)
        out["designs"][name] = {k: rep[k] for k in ("success_rate", "emg_mean", "grf_peak", "no_device",
                                                     "emg_change_vs_no_device_pct", "grf_peak_change_vs_no_device_pct",
                                                     "cop_metrics", "cop_change_vs_no_device_pct", "stance_overlap")
                                if k in rep}
    names = list(out["designs"])
    if len(names) >= 2:  # the paper's walking numbers compare the optimised design with the pre-optimisation one
        first, last = out["designs"][names[0]], out["designs"][names[-1]]
        cmp = {"designs": [names[-1], names[0]], "emg_mean": [last["emg_mean"], first["emg_mean"]],
               "emg_change_pct": {k: percent_change(v, first["emg_mean"][k]) for k, v in last["emg_mean"].items()}}
        if "cop_metrics" in last and "cop_metrics" in first:
            cmp["cop_change_pct"] = _change(last["cop_metrics"], first["cop_metrics"])
        out["last_vs_first_design"] = cmp
    return out


def format_rate(rate: float | None) -> str:
    """A success rate for printing; ``n/a`` for envs that define no success criterion."""
    return "n/a" if rate is None else f"{rate:.2f}"



def format_change(pct: float | None, level: float | None = None, reference: float | None = None,
                  against: str = "reference") -> str:
    """An EMG % change for printing. Where it is undefined (reference activity below 0.5 % MVC) the two activation
    levels in % MVC when given (``level``, ``reference``: fractions of MVC; ``against`` names the reference), else
    ``n/a``."""
    if pct is not None:
        return f"{pct:+.1f}%"
    if level is None or reference is None:
        return "n/a"
    return f"{100 * level:.1f}% MVC ({against} {100 * reference:.1f}%)"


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
        row += [format_change(d["emg_change_vs_no_device_pct"][m], d["emg_mean"][m], base["emg_mean"][m], "no SRL")
                for m in muscles]
        row += [f"{d['grf_peak_change_vs_no_device_pct'][g]:+.1f}%" for g in legs]  # as format_change's EMG cells
        row += [f"{d['cop_change_vs_no_device_pct'][c]:+.1f}%" for c in cop]
        if "stance_overlap" in d:
            row.append(f"{d['stance_overlap']:.3f}")
        lines.append("| " + " | ".join(row) + " |")
    out = [f"{rep['env']}: scripted controller, {rep['episodes']} episodes per design; % change vs no SRL", ""] + lines
    if "last_vs_first_design" in rep:
        c = rep["last_vs_first_design"]
        out += ["", f"{c['designs'][0]} vs {c['designs'][1]}: EMG "
                + ", ".join(f"{k} {format_change(v, c['emg_mean'][0][k], c['emg_mean'][1][k], c['designs'][1])}"
                            for k, v in c["emg_change_pct"].items())
                + ("; CoP " + ", ".join(f"{k} {v:+.1f}%" for k, v in c["cop_change_pct"].items())
                   if "cop_change_pct" in c else "")]
    if rep.get("paper"):
        out += ["", "paper (Huo 2025): " + ", ".join(f"{k} {v}" for k, v in rep["paper"].items())]
    return "\n".join(out)


