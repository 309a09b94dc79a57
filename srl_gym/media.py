"""Videos and time-series plots of an evaluated episode (`srl_gym.evaluate --video/--plot`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: an activation at or above this counts as at MVC in the plots (the static optimisation reaches 1 to ~1e-6)
SATURATED = 0.999


def write_video(path: str | Path, frames: list, fps: int) -> str:
    import imageio

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(str(path), frames, fps=fps, macro_block_size=1)
    return str(path)


def plot_muscles(env, metrics: dict, n_muscles: int = 6) -> list[tuple[str, int]]:
    """The EMG-proxy traces a plot shows, as (label, column of ``metrics["emg_series"]``): the env's
    ``PLOT_MUSCLES`` (the muscles its task's paper measures or discusses) that are active (above 1e-4 of MVC at
    some step), then up to ``n_muscles`` in all the groups that differ most between with the device and unassisted
    (then the most active). A right / left pair with the same series (the symmetric sagittal models) is one trace,
    labelled so."""
    names = list(metrics["emg_mean"])
    A, U = metrics["emg_series"], metrics["emg_unassisted_series"]
    active = np.maximum(A.max(axis=0), U.max(axis=0)) >= 1e-4  # a trace that is not flat at 0
    wanted = [m for m in getattr(env.unwrapped, "PLOT_MUSCLES", ()) if m in names and active[names.index(m)]]
    diff = np.abs(A - U).mean(axis=0)
    by_difference = [int(j) for j in np.lexsort((-A.mean(axis=0), -np.round(diff, 4)))]
    order = [names.index(m) for m in wanted]  # the task's muscles first, then the largest differences
    order += [j for j in by_difference if j not in order][: max(n_muscles - len(order), 0)]
    out, used = [], set()
    for j in order:
        if j in used:
            continue
        name = names[j]
        label = name
        if name.endswith("_r") and name[:-2] + "_l" in names:
            k = names.index(name[:-2] + "_l")
            if np.allclose(A[:, j], A[:, k]) and np.allclose(U[:, j], U[:, k]):
                label, used = f"{name[:-2]} (right and left identical)", used | {k}
        used.add(j)
        out.append((label, int(j)))
    return out


def plot_episode(path: str | Path, env, record, n_muscles: int = 6) -> str:
    """EMG proxy with the device (solid) and unassisted (dashed, same colour) of `plot_muscles`, a dotted line at
    1 = MVC where the proxy saturates (with the share of saturated steps in the legend), and the human's joint
    torques, over one episode."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = record.metrics
    t = np.asarray(record.t[: len(record.infos)])
    tau = [np.asarray(i["tau_h"]) for i in record.infos if "tau_h" in i]
    n = 2 if tau else 1
    fig, axes = plt.subplots(n, 1, figsize=(10, 3.8 * n), squeeze=False)
    ax = axes[0, 0]
    if "emg_series" in m:
        A, U = m["emg_series"], m["emg_unassisted_series"]
        names = list(m["emg_mean"])
        tt = t[: len(A)]
        saturated = False
        for c, (label, j) in enumerate(plot_muscles(env, m, n_muscles)):
            pct = m["emg_change_pct"][names[j]]
            change = (f"{pct:+.0f} %" if pct is not None else  # undefined %: the two mean levels in % MVC
                      f"{100 * A[:, j].mean():.1f} vs {100 * U[:, j].mean():.1f} % MVC")
            sat = float(np.mean(A[:, j] >= SATURATED))
            saturated |= sat > 0 or bool(np.any(U[:, j] >= SATURATED))
            extra = f", at MVC {100 * sat:.0f} % of steps" if sat > 0 else ""
            ax.plot(tt, A[:, j], c=f"C{c}", lw=1.6, label=f"{label} ({change}{extra})")
            ax.plot(tt, U[:, j], c=f"C{c}", lw=1.2, ls="--")
        if saturated:
            ax.axhline(1.0, c="0.4", lw=1.0, ls=":", label="1 = MVC: the proxy saturates (clipped)")
        ax.set_ylabel("activation (fraction of MVC)")
        ax.set_ylim(0.0, 1.08 if saturated else None)
        ax.set_title("EMG proxy: solid = with the device, dashed = unassisted (same motion, no device)\n"
                     "% = change vs unassisted (below 0.5 % MVC unassisted: the two mean levels)", fontsize=9,
                     loc="left")
        ax.legend(fontsize=8, ncol=1, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if tau:
        T = np.array(tau)
        labels = getattr(env.unwrapped, "TAU_H_LABELS", None) or [f"tau_{j + 1}H" for j in range(T.shape[1])]
        for j in range(T.shape[1]):
            axes[1, 0].plot(t[: len(T)], T[:, j], label=labels[j] if j < len(labels) else f"tau_{j + 1}")
        axes[1, 0].set_ylabel("human joint torque [N m]")
        axes[1, 0].legend(fontsize=8, ncol=2, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return str(path)


def write_media(env, frames, record, video, plot) -> dict:
    """Write the requested files; returns ``{"video": path, "plot": path}`` for those written."""
    out = {}
    if video and frames:
        out["video"] = write_video(video, frames, int(round(1.0 / env.unwrapped.dt)))
    if plot and record is not None and record.infos:
        out["plot"] = plot_episode(plot, env, record)
    return out
