"""``python -m design_loop.figures``: the static-metric figures of Huo et al. for any designs.

    python -m design_loop.figures workspace --design huo2025_baseline huo2025_optimal --out runs/workspace.png
    python -m design_loop.figures indicators --design huo2025_baseline huo2025_optimal --out runs/indicators.png
    python -m design_loop.figures force --design huo2025_optimal --out runs/force.png

``workspace``: SRL vs human-hand point clouds with their ellipsoids in the frontal (y-z) and horizontal
(x-y) views, and the lower-limb reduced workspace vs the cane workspace in the sagittal (x-z) plane
(Huo Figs. 8-9). ``indicators``: the 11 normalised distances d_i (Fig. 7). ``force``: F_H when one link
length varies and the others stay (Fig. 10).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from design_loop.metrics import parse_design  # noqa: E402
from design_loop.problems.srl_huo2025 import OBJECTIVE_NAMES, SRLDesignProblem  # noqa: E402
from srl_gym.ellipsoid import Ellipsoid  # noqa: E402
from srl_gym.errors import SRLGymError  # noqa: E402
from srl_gym.workspace import sagittal  # noqa: E402


def ellipse_outline(e: Ellipsoid, dims: tuple[int, ...], n: int = 200) -> np.ndarray:
    """Outline of the projection of ``e`` onto coordinates ``dims`` (shadow of the ellipsoid), (n, 2)."""
    cov = np.linalg.inv(e.shape)[np.ix_(dims, dims)]  # projection of {x: x^T A x <= 1} has shape (P A^-1 P^T)^-1
    w, V = np.linalg.eigh(cov)
    t = np.linspace(0, 2 * np.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)], axis=-1)
    return e.center[list(dims)] + (circle * np.sqrt(w)) @ V.T


def _thin(points: np.ndarray, n: int = 2500) -> np.ndarray:
    step = max(1, len(points) // n)
    return points[::step]


def plot_workspace(problem: SRLDesignProblem, designs, out: Path) -> None:
    X = np.stack([d.to_vector() for d in designs])
    ev = problem.evaluate(X)
    up_pts, up_ok = problem.workspace(X, "upper")
    lo_pts, lo_ok = problem.workspace(X, "lower")
    fig = plt.figure(figsize=(15, 5.2 * len(designs)), layout="constrained")
    subfigs = np.atleast_1d(fig.subfigures(len(designs), 1))
    axes = np.stack([sf.subplots(1, 3) for sf in subfigs])
    hand = _thin(problem.hand_points)
    cane = _thin(sagittal(problem.cane_points))
    for r, design in enumerate(designs):
        pts = _thin(up_pts[r][up_ok[r]])
        title = f"l = {np.round(design.link_lengths, 2).tolist()}, c = {design.c:.2f} m, Phi = {ev.phi[r]:.3f}"
        views = (((1, 2), ("y [m]", "z [m]")), ((0, 1), ("x [m]", "y [m]")))
        for c, (dims, lab) in enumerate(views):
            ax = axes[r, c]
            ax.scatter(pts[:, dims[0]], pts[:, dims[1]], s=1, c="tab:blue", alpha=0.25, label="SRL upper-limb W")
            ax.scatter(hand[:, dims[0]], hand[:, dims[1]], s=1, c="tab:red", alpha=0.25, label="human hand W_h")
            for e, col in ((ev.upper[r], "navy"), (problem.ref_upper, "darkred")):
                o = ellipse_outline(e, dims)
                ax.plot(o[:, 0], o[:, 1], c=col, lw=2)
                ax.plot(*e.center[list(dims)], "+", c=col, ms=12, mew=2)
            ax.set_xlabel(lab[0])
            ax.set_ylabel(lab[1])
            ax.set_aspect("equal")
            ax.set_title(("frontal (y-z) view  " if c == 0 else "horizontal (x-y) view  ") + f"[{chr(97 + r)}]")
            if r == 0 and c == 0:
                ax.legend(loc="lower left", markerscale=8, fontsize=8)
        ax = axes[r, 2]
        every = sagittal(lo_pts[r])
        ok = lo_ok[r]
        ax.scatter(*_thin(every[~ok]).T, s=1, c="0.75", label="SRL lower: unreachable (floor)")
        ax.scatter(*_thin(every[ok]).T, s=1, c="tab:blue", alpha=0.3, label="SRL lower-limb reduced W")
        ax.scatter(*cane.T, s=1, c="tab:red", alpha=0.3, label="cane tip W_c")
        for e, col in ((ev.lower[r], "navy"), (problem.ref_lower, "darkred")):
            o = ellipse_outline(e, (0, 1))
            ax.plot(o[:, 0], o[:, 1], c=col, lw=2)
        ax.axhline(-problem.human.pelvis_height, c="k", lw=1)
        ax.set_xlabel("x [m] (forward)")
        ax.set_ylabel("z [m]")
        ax.set_aspect("equal")
        ax.set_title("sagittal (x-z) plane, lower-limb mode")
        if r == 0:
            ax.legend(loc="upper left", markerscale=8, fontsize=8)
        subfigs[r].suptitle(title, fontsize=11, weight="bold")
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_indicators(problem: SRLDesignProblem, designs, out: Path) -> None:
    X = np.stack([d.to_vector() for d in designs])
    ev = problem.evaluate(X)
    D = problem.distances(ev.F)
    fig, ax = plt.subplots(figsize=(12, 4.5))
    width = 0.8 / len(designs)
    x = np.arange(len(OBJECTIVE_NAMES))
    for i, d in enumerate(designs):
        ax.bar(x + (i - (len(designs) - 1) / 2) * width, D[i], width,
               label=f"{np.round(d.to_vector(), 2).tolist()}  Phi = {ev.phi[i]:.3f}")
    ax.set_xticks(x, OBJECTIVE_NAMES)
    ax.set_ylabel("d_i = (f_i - PF_i) / scale_i")
    ax.set_title(f"Huo et al. 2025 indicators (eq. 4), reading {problem.config.name!r}")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def force_sweep(problem: SRLDesignProblem, design, n: int = 51) -> tuple[np.ndarray, np.ndarray]:
    """F_H [N] with link i in linspace(LB, UB, n) and the others as in ``design``: (values (n,), F (4, n))."""
    values = np.linspace(problem.xl[0], problem.xu[0], n)
    F = np.empty((4, n))
    for i in range(4):
        X = np.repeat(design.to_vector()[None], n, axis=0)
        X[:, i] = values
        F[i] = problem.braced_force(X)
    return values, F


def plot_force(problem: SRLDesignProblem, designs, out: Path) -> None:
    fig, axes = plt.subplots(1, len(designs), figsize=(6.5 * len(designs), 4.5), squeeze=False)
    for ax, d in zip(axes[0], designs):
        values, F = force_sweep(problem, d)
        for i in range(4):
            ax.plot(values, F[i], lw=2, label=f"vary l{i + 1}")
            ax.axvline(d.link_lengths[i], c=f"C{i}", ls=":", lw=1)
        ax.set_xlabel("link length [m]")
        ax.set_ylabel("F_H [N]")
        ax.set_title(f"STS braced force, others at {np.round(d.to_vector(), 2).tolist()}", fontsize=10)
        ax.legend()
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


PLOTS = {"workspace": plot_workspace, "indicators": plot_indicators, "force": plot_force}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m design_loop.figures", description=__doc__.splitlines()[0])
    ap.add_argument("figure", choices=list(PLOTS))
    ap.add_argument("--design", nargs="+", default=["huo2025_baseline", "huo2025_optimal"],
                    help="presets or 'l1,l2,l3,l4,c' vectors (one or more)")
    ap.add_argument("--config", default="huo2025", help="design config name or YAML path")
    ap.add_argument("--out", default=None, help="PNG path (default runs/<figure>.png)")
    args = ap.parse_args(argv)
    out = Path(args.out or f"runs/{args.figure}.png")
    try:
        designs = [parse_design(d) for d in args.design]
        problem = SRLDesignProblem(args.config)
    except SRLGymError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out.parent.mkdir(parents=True, exist_ok=True)
    PLOTS[args.figure](problem, designs, out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
