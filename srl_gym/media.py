"""Videos and time-series plots of an evaluated episode (`srl_gym.evaluate --video/--plot`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_video(path: str | Path, frames: list, fps: int) -> str:
    import imageio

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(str(path), frames, fps=fps, macro_block_size=1)
    return str(path)


def plot_episode(path: str | Path, env, record, n_muscles: int = 6) -> str:
    """EMG proxy with the device (solid) and unassisted (dashed, same colour) of the ``n_muscles`` groups that
    differ most between the two (then the most active), and the human's joint torques, over one episode."""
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
        diff = np.abs(A - U).mean(axis=0)
        order = np.lexsort((-A.mean(axis=0), -np.round(diff, 4)))[:n_muscles]
        tt = t[: len(A)]
        for c, j in enumerate(order):
            pct = m["emg_change_pct"][names[j]]
            ax.plot(tt, A[:, j], c=f"C{c}", lw=1.6, label=f"{names[j]} ({'n/a' if pct is None else f'{pct:+.0f} %'})")
            ax.plot(tt, U[:, j], c=f"C{c}", lw=1.2, ls="--")
        ax.set_ylabel("activation (fraction of MVC)")
        ax.set_ylim(bottom=0.0)
        ax.set_title("EMG proxy: solid = with the device, dashed = unassisted (same motion, no device)\n"
                     "% = change vs unassisted (n/a: unassisted activity below 0.5 % MVC)", fontsize=9, loc="left")
        ax.legend(fontsize=8, ncol=2, loc="upper left", bbox_to_anchor=(1.01, 1.0))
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
