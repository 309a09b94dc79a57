"""``python -m design_loop.metrics``: every static sub-objective of Huo et al., the ellipsoids and Phi
for one design.

    python -m design_loop.metrics --design 0.10,0.40,0.29,0.21,0.19
    python -m design_loop.metrics --design huo2025_baseline --json
    python -m design_loop.metrics --design huo2025_optimal --config huo2025_issue3   # another reading
    python -m design_loop.metrics --calibrate 256      # per-objective median scales (the issue-3 reading's)
"""

from __future__ import annotations

import argparse
import json
import sys

from design_loop.problems.srl_huo2025 import OBJECTIVE_EQUATIONS, OBJECTIVE_NAMES, SRLDesignProblem
from srl_gym.design import PRESETS, SRLDesign
from srl_gym.errors import SRLGymError


def parse_design(text: str) -> SRLDesign:
    """A preset name or 5 numbers 'l1,l2,l3,l4,c' (commas or spaces)."""
    if text in PRESETS:
        return PRESETS[text]
    parts = text.replace(",", " ").split()
    try:
        values = [float(v) for v in parts]
    except ValueError:
        return SRLDesign.preset(text)  # raises with the list of presets
    return SRLDesign.from_vector(values)


def design_report(problem: SRLDesignProblem, design: SRLDesign) -> dict:
    """All numbers of one design as a JSON-ready dict."""
    ev = problem.evaluate(design.to_vector()[None])
    d = problem.distances(ev.F[:1])[0]
    return {
        "reading": problem.config.name,
        "design": design.as_dict(),
        "phi": float(ev.phi[0]),
        "objectives": dict(zip(OBJECTIVE_NAMES, ev.F[0].tolist())),
        "distances": dict(zip(OBJECTIVE_NAMES, d.tolist())),
        "braced_force_N": float(ev.braced_force[0]),
        "sts_phase": problem.sts_phase,
        "ellipsoids": {
            "srl_upper": ev.upper[0].as_dict(),
            "human_hand": problem.ref_upper.as_dict(),
            "srl_lower_sagittal": ev.lower[0].as_dict(),
            "cane_sagittal": problem.ref_lower.as_dict(),
        },
    }


def _print_report(rep: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console()
    d = rep["design"]
    con.print(f"[bold]design[/] l = [{d['l1']:.3f}, {d['l2']:.3f}, {d['l3']:.3f}, {d['l4']:.3f}] m, c = {d['c']:.3f} m")
    t = Table(title="Huo et al. 2025 sub-objectives (eq. 4)")
    for col in ("objective", "equation", "value", "d_i (reading's normalisation)"):
        t.add_column(col, justify="right" if col != "objective" else "left")
    for name, eq in zip(OBJECTIVE_NAMES, OBJECTIVE_EQUATIONS):
        t.add_row(name, eq, f"{rep['objectives'][name]:.4g}", f"{rep['distances'][name]:.3f}")
    con.print(t)
    e = Table(title="minimum-volume enclosing ellipsoids (eqs. 10-11), pelvis frame [m]")
    for col in ("set", "centre", "semi-axes r1>=r2>=r3", "major axis", "volume / area", "Obl"):
        e.add_column(col)
    for name, el in rep["ellipsoids"].items():
        fmt = lambda v: "[" + ", ".join(f"{x:.3f}" for x in v) + "]"  # noqa: E731
        e.add_row(name, fmt(el["center"]), fmt(el["semi_axes"]), fmt(el["axes"][0]), f"{el['volume']:.4f}",
                  f"{el['oblateness']:.4f}")
    con.print(e)
    con.print(f"STS braced force F_H = {rep['braced_force_N']:.1f} N at phase s = {rep['sts_phase']:.2f}")
    con.print(f"[bold]Phi = {rep['phi']:.4f}[/]")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m design_loop.metrics", description=__doc__.splitlines()[0])
    ap.add_argument("--design", default="huo2025_optimal",
                    help=f"preset ({', '.join(PRESETS)}) or 'l1,l2,l3,l4,c' in metres")
    ap.add_argument("--config", default="huo2025", help="design config name or YAML path (configs/design/)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--calibrate", type=int, metavar="N", default=None,
                    help="print the per-objective scales (median |f - PF| over N random designs) and exit")
    ap.add_argument("--seed", type=int, default=0, help="seed of --calibrate's random designs")
    args = ap.parse_args(argv)
    try:
        problem = SRLDesignProblem(args.config)
        if args.calibrate is not None:
            if args.calibrate < 8:
                raise SRLGymError(f"--calibrate needs at least 8 designs, got {args.calibrate}")
            sc = problem.calibrate_scales(args.calibrate, args.seed)
            print("scale: [" + ", ".join(f"{v:.4g}" for v in sc) + "]")
            return 0
        design = parse_design(args.design)
        rep = design_report(problem, design)
    except SRLGymError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(rep))
    else:
        _print_report(rep)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
