"""Roll out a policy for seeded episodes and collect what `srl_gym.evaluate` and the design loop report.

Every step's ``info`` of an episode is kept until the episode ends; the env's ``episode_metrics(infos)`` hook
(`srl_gym.envs.base.SRLEnv.episode_metrics`) turns them into the episode's metrics (success, EMG-proxy means with and
without the device, the task's end-of-episode numbers). :func:`run_episodes` aggregates them over the episodes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from srl_gym.envs.base import percent_change

#: end-of-episode metrics averaged over the episodes (dicts key by key)
_MEAN_KEYS = ("grf_peak", "cop_metrics", "stance_overlap", "tracking_rms", "tau_h_sq_mean", "eta", "distance_final",
              "distance_mean", "object_to_hand_final", "object_to_hand_mean")


@dataclass
class EpisodeRecord:
    """One episode's per-step series (for plots): time, EMG with the device and unassisted, human torques."""

    t: list = field(default_factory=list)
    infos: list = field(default_factory=list)
    metrics: dict = field(default_factory=dict)


def episode_metrics(env, infos: list[dict]) -> dict:
    """The env's ``episode_metrics`` hook on an episode's infos ({} for envs without one)."""
    hook = getattr(env.unwrapped, "episode_metrics", None)
    return hook(infos) if callable(hook) else {}


def run_episodes(env, policy, episodes: int, seed: int, frames: list | None = None,
                 record: EpisodeRecord | None = None, vec=None) -> dict:
    """Roll out ``episodes`` (seeds ``seed + e``) with ``policy(obs) -> action`` (with a ``reset()`` if it keeps
    state); ``vec``: a 1-env VecEnv over ``env`` (a trained run's normalisation). ``frames`` collects the first
    episode's renders, ``record`` its per-step infos."""
    returns, successes, diverged, per_episode = [], [], 0, []
    for ep in range(episodes):
        if vec is not None:
            vec.seed(seed + ep)
            obs = vec.reset()
        else:
            obs, _ = env.reset(seed=seed + ep)
        if hasattr(policy, "reset"):
            policy.reset()
        total, infos, t = 0.0, [], 0.0
        dt = env.unwrapped.dt
        while True:
            action = policy(obs)
            if vec is not None:
                obs, r, done, step_infos = vec.step(action)
                info, total, end = step_infos[0], total + float(r[0]), bool(done[0])
            else:
                obs, r, term, trunc, info = env.step(action)
                total, end = total + float(r), term or trunc
            t += dt
            infos.append(info)
            diverged += bool(info.get("physics_diverged", False))
            if frames is not None and ep == 0:
                frames.append(env.unwrapped.render())
            if record is not None and ep == 0:
                record.t.append(t)
            if end:
                break
        m = episode_metrics(env, infos)
        if record is not None and ep == 0:
            record.infos, record.metrics = infos, m
        returns.append(total)
        per_episode.append(m)
        if "is_success" in m:  # envs without a success criterion (Bracing-v0) report None, not 0
            successes.append(bool(m["is_success"]))
    out = {"episodes": episodes, "success_rate": float(np.mean(successes)) if successes else None,
           "return_mean": float(np.mean(returns)), "return_std": float(np.std(returns)),
           "returns": [float(r) for r in returns], "diverged_episodes": diverged}
    out.update(aggregate(per_episode))
    return out


def _mean_of(values: list):
    if isinstance(values[0], dict):
        return {k: float(np.nanmean([v[k] for v in values])) for k in values[0]}
    return float(np.mean(values))


def aggregate(per_episode: list[dict]) -> dict:
    """Metrics over the episodes: step-weighted EMG-proxy means and their % change vs unassisted; the means of the
    end-of-episode metrics; the repeatability R (Jiang eq. 46) of the end-point displacements; the EMG MAV change
    (Jiang eq. 45)."""
    out: dict = {}
    emg = [m for m in per_episode if "emg_mean" in m]
    if emg:
        steps = np.array([m["emg_steps"] for m in emg], float)
        names = list(emg[0]["emg_mean"])
        a = {k: float(np.dot(steps, [m["emg_mean"][k] for m in emg]) / steps.sum()) for k in names}
        u = {k: float(np.dot(steps, [m["emg_unassisted_mean"][k] for m in emg]) / steps.sum()) for k in names}
        out["emg_mean"], out["emg_unassisted_mean"] = a, u
        out["emg_change_pct"] = {k: percent_change(a[k], u[k]) for k in names}
    for k in _MEAN_KEYS:
        vals = [m[k] for m in per_episode if m.get(k) is not None]
        if vals:
            out[k if k != "tracking_rms" else "tracking_rms_mm"] = (
                1000.0 * float(np.mean(vals)) if k == "tracking_rms" else _mean_of(vals))
    disp = [m["displacement"] for m in per_episode if "displacement" in m]
    if len(disp) >= 2:
        from srl_gym.envs.welibot import repeatability

        D = np.asarray(disp)
        out["displacement_mean_mm"] = (1000 * D.mean(axis=0)).tolist()
        out["repeatability_mm"] = 1000 * repeatability(D)
    mav = [m for m in per_episode if "emg_mav" in m]
    if mav:
        out["emg_mav"] = _mean_of([m["emg_mav"] for m in mav])
        out["emg_mav_unassisted"] = _mean_of([m["emg_mav_unassisted"] for m in mav])
        out["emg_mav_change_pct"] = {k: 100.0 * (v - out["emg_mav_unassisted"][k]) / out["emg_mav_unassisted"][k]
                                     if out["emg_mav_unassisted"][k] > 0 else 0.0 for k, v in out["emg_mav"].items()}
    return out


#: the task's score of an evaluation report, per env id: (label, higher is better)
TASK_SCORES = {
    "srl_gym/GraspReach-v0": ("success rate", True),
    "srl_gym/HumanSRL-Handover-v0": ("success rate", True),
    "srl_gym/SitToStand-v0": ("vastus lateralis reduction [%]", True),
    "srl_gym/HumanSRL-SitToStand-v0": ("vastus lateralis reduction [%]", True),
    "srl_gym/GaitFollow-v0": ("stance overlap", True),
    "srl_gym/HumanSRL-Gait-v0": ("stance overlap", True),
    "srl_gym/Bracing-v0": ("mean squared human joint torque [N^2 m^2]", False),
    "srl_gym/WELiBotAssist-v0": ("tracking RMS [mm]", False),
}


def task_env_id(env_id: str, env_kwargs: dict | None = None) -> str:
    """The task id whose score (`TASK_SCORES`) judges ``env_id`` built with ``env_kwargs``: for a wrapper id
    (`srl_gym.registration.WRAPPER_ENVS`: DesignConditioned-v0, Residual-v0) the task it wraps (its ``env_id``
    keyword, else the wrapper factory's default), otherwise ``env_id`` itself."""
    from srl_gym.registration import WRAPPER_ENVS

    if env_id not in WRAPPER_ENVS:
        return env_id
    inner = (env_kwargs or {}).get("env_id")
    if inner is None:
        import inspect

        from srl_gym.policy import load_entry_point

        inner = inspect.signature(load_entry_point(WRAPPER_ENVS[env_id])).parameters["env_id"].default
    return task_env_id(str(inner), {k: v for k, v in (env_kwargs or {}).items() if k != "env_id"})


def task_score(env_id: str, report: dict) -> float | None:
    """The number the task is judged by (issue #15; `TASK_SCORES`) from a report of :func:`run_episodes` /
    `srl_gym.evaluate`: success rate; the vastus lateralis reduction vs no device (vs the unassisted reference where
    the env has no device-free twin); stance overlap; mean tau_h^2 (Parietti's objective); tracking RMS. None when
    the report lacks it or the id has no task score."""
    label = TASK_SCORES.get(env_id, ("", True))[0]
    if label == "success rate":
        return report.get("success_rate")
    if label.startswith("vastus"):
        ch = report.get("emg_change_vs_no_device_pct") or report.get("emg_change_pct") or {}
        v = [x for k, x in ch.items() if k.startswith("vastus") and x is not None]
        return -float(np.mean(v)) if v else None
    key = {"stance overlap": "stance_overlap", "tracking RMS [mm]": "tracking_rms_mm",
           "mean squared human joint torque [N^2 m^2]": "tau_h_sq_mean"}.get(label)
    return None if key is None or report.get(key) is None else float(report[key])
