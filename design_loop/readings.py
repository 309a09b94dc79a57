"""``python -m design_loop.readings``: score every reading of Huo et al.'s open choices against what the paper reports.

    python -m design_loop.readings                                   # every configs/design/huo2025*.yaml reading
    python -m design_loop.readings --readings huo2025 huo2025_issue3 --iterations 50 --out runs/readings_quick

A *reading* (``configs/design/huo2025*.yaml``, DESIGN.md decision 14) fixes every choice the paper leaves open. For
each one this computes, under that reading: Phi of the paper's baseline ([0.25] x 4, c = 0) and optimum
([0.10, 0.40, 0.29, 0.21], c = 0.19) and their ratio (paper 0.25 -> 0.19, 0.76); the fraction of ``--random``
seeded uniform designs that beat the paper's optimum; where MSCFA (Pop 81, the paper's parameters, ``--iterations``
iterations) ends and its distance to the paper's [0.10, 0.40, 0.30, 0.20, c 0.19]; F_H when one link varies around
the optimum (Fig. 10: where it peaks); the F_STS share of Phi. Writes ``OUT/readings.md``, ``OUT/readings.json`` and
``OUT/readings.png`` (Fig. 10-style sweeps per reading). ``--table1 READING=DIR`` adds the Table I ordering of a
``python -m design_loop.compare`` run on that reading.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from design_loop.problems.srl_huo2025 import OBJECTIVE_NAMES, SRLDesignProblem
from srl_gym.config import config_dir, load_yaml
from srl_gym.design import PRESETS
from srl_gym.errors import ConfigError, run_cli

#: What Huo et al. (2025) report, printed beside our numbers (never used as a result).
PAPER = {
    "phi_baseline": 0.25, "phi_optimum": 0.19, "ratio": 0.19 / 0.25,
    "mscfa_solution": [0.10, 0.40, 0.30, 0.20, 0.19],  # §II-C-2: "around [0.1, 0.4, 0.3, 0.2, 0.2]"; §III c = 0.19
    "fig10_peaks": {"l2": 0.40, "l3": 0.30, "l4": 0.20},
    "table1_best_cost_order": ["mscfa", "nsga2", "mefa_cd", "smea_pf", "boea", "mspso", "vmef"],
}
BASELINE = PRESETS["huo2025_baseline"].to_vector()
OPTIMUM = PRESETS["huo2025_optimal"].to_vector()
TARGET = np.array(PAPER["mscfa_solution"])


def available_readings() -> list[str]:
    """Every ``configs/design/huo2025*.yaml`` that is a reading (not a comparison study)."""
    names = []
    for f in sorted((config_dir() / "design").glob("huo2025*.yaml")):
        if "study" not in load_yaml(f):
            names.append(f.stem)
    return names


def peak_band(values: np.ndarray, force: np.ndarray, rel: float = 0.01) -> tuple[float, float, float]:
    """(first, last, argmax) of the values where F_H is within ``rel`` of its maximum (a flat top is a band)."""
    if not np.any(force > 0):
        return float("nan"), float("nan"), float("nan")
    top = values[force >= (1.0 - rel) * force.max()]
    return float(top.min()), float(top.max()), float(values[int(np.argmax(force))])


def fig10_sweeps(problem: SRLDesignProblem, design: np.ndarray, n: int = 51) -> dict:
    """F_H [N] with one of l1..l4 (or c) varied over its bounds and the others at ``design`` (Huo Fig. 10)."""
    out = {}
    for i, name in enumerate(("l1", "l2", "l3", "l4", "c")):
        values = np.linspace(problem.xl[i], problem.xu[i], n)
        X = np.repeat(np.asarray(design, float)[None], n, axis=0)
        X[:, i] = values
        f = problem.braced_force(X)
        lo, hi, arg = peak_band(values, f)
        out[name] = {"values": values.tolist(), "force": f.tolist(), "peak_band": [lo, hi], "argmax": arg,
                     "at_paper": float(f[int(np.argmin(np.abs(values - design[i])))])}
    return out


def run_mscfa(problem: SRLDesignProblem, iterations: int, pop: int = 81, seed: int = 0) -> dict:
    """MSCFA with the paper's parameters on this reading's Phi, with the 11 objectives for its dominance check."""
    from design_loop.optimizers import make_optimizer

    opt = make_optimizer("mscfa", 5, problem.xl, problem.xu, pop, np.random.default_rng(seed), iterations)
    t0 = time.perf_counter()
    while not opt.done(iterations):
        X = opt.ask()
        ev = problem.evaluate(X)
        opt.tell(X, ev.phi, ev.F)
    r = opt.result()
    return {"x_best": r.x_best.tolist(), "phi": r.f_best, "iterations": r.n_iter, "evaluations": r.n_evals,
            "pop": pop, "seed": seed, "wall_s": time.perf_counter() - t0,
            "max_link_distance": float(np.abs(r.x_best[:4] - TARGET[:4]).max()),
            "link_distances": (r.x_best[:4] - TARGET[:4]).tolist(), "c_distance": float(r.x_best[4] - TARGET[4]),
            "regenerated_per_iteration": float(np.mean(opt.regenerated_per_iteration))}


def score_reading(name: str, n_random: int = 1000, seed: int = 0, iterations: int = 300, pop: int = 81,
                  sweep_n: int = 51, mscfa_seed: int = 0) -> dict:
    """Every number of one reading (see the module docstring)."""
    if n_random < 1:
        raise ConfigError(f"--random must be >= 1, got {n_random}")
    problem = SRLDesignProblem(name)
    ev = problem.evaluate(np.stack([BASELINE, OPTIMUM]))
    rng = np.random.default_rng(seed)
    R = rng.uniform(problem.xl, problem.xu, (n_random, 5))
    er = problem.evaluate(R)
    d_opt = problem.distances(ev.F[1:2])[0]
    share = d_opt**2 / np.sum(d_opt**2)
    b = int(np.argmin(er.phi))
    rec = {
        "reading": name, "name": problem.config.name, "description": problem.config.description,
        "phi_baseline": float(ev.phi[0]), "phi_optimum": float(ev.phi[1]), "ratio": float(ev.phi[1] / ev.phi[0]),
        "braced_force_N": {"baseline": float(ev.braced_force[0]), "optimum": float(ev.braced_force[1])},
        "objectives": {"baseline": dict(zip(OBJECTIVE_NAMES, ev.F[0].tolist())),
                       "optimum": dict(zip(OBJECTIVE_NAMES, ev.F[1].tolist()))},
        "share_of_phi_squared_at_optimum": dict(zip(OBJECTIVE_NAMES, share.tolist())),
        "random": {"n": n_random, "seed": seed, "fraction_better_than_optimum": float(np.mean(er.phi < ev.phi[1])),
                   "best_x": R[b].tolist(), "best_phi": float(er.phi[b]),
                   "fraction_without_support": float(np.mean(er.braced_force < problem.config.sts.force_floor))},
        "fig10": fig10_sweeps(problem, OPTIMUM, sweep_n),
    }
    if iterations > 0:
        rec["mscfa"] = run_mscfa(problem, iterations, pop, mscfa_seed)
    return rec


def table1_ordering(results_json: Path) -> list[str]:
    """Algorithms of a compare run ordered by mean best cost (Huo Table I's Best Cost column)."""
    recs = json.loads(Path(results_json).read_text())
    return [r["algorithm"] for r in sorted(recs, key=lambda r: r["best_cost_mean"])]


def _fmt(v, f=".3f"):
    return "—" if v is None or (isinstance(v, float) and not np.isfinite(v)) else format(v, f)


def markdown(records: list[dict]) -> str:
    p = PAPER
    lines = [
        "### Readings of Huo et al. (2025) scored against the paper", "",
        f"Paper: Phi {p['phi_baseline']} -> {p['phi_optimum']} (ratio {p['ratio']:.2f}); MSCFA solution "
        f"{p['mscfa_solution']}; Fig. 10 peaks l2 {p['fig10_peaks']['l2']}, l3 {p['fig10_peaks']['l3']}, "
        f"l4 {p['fig10_peaks']['l4']}. Must hold for the default reading: ratio <= 0.85, <= 5 % of random designs "
        "better than the paper's optimum, MSCFA within 0.05 m of l1..l4.", "",
        "| reading | Phi(baseline) | Phi(optimum) | ratio | random better | F_H base / opt [N] | F_STS share | "
        "Fig. 10 peak band l1 / l2 / l3 / l4 / c | MSCFA optimum [l1, l2, l3, l4, c] (evals) | max abs dl | dc |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        f10 = r["fig10"]
        bands = " / ".join(f"{_fmt(f10[k]['peak_band'][0], '.2f')}–{_fmt(f10[k]['peak_band'][1], '.2f')}"
                           for k in ("l1", "l2", "l3", "l4", "c"))
        m = r.get("mscfa")
        ms = ("—", "—", "—") if m is None else (
            "[" + ", ".join(f"{v:.3f}" for v in m["x_best"]) + f"] ({m['evaluations']:,})",
            f"{m['max_link_distance']:.3f}", f"{m['c_distance']:+.3f}")
        rb = r["random"]
        lines.append(
            f"| {r['reading']} ({r['name']}) | {r['phi_baseline']:.4f} | {r['phi_optimum']:.4f} | {r['ratio']:.3f} | "
            f"{100 * rb['fraction_better_than_optimum']:.1f} % of {rb['n']} | {r['braced_force_N']['baseline']:.0f} / "
            f"{r['braced_force_N']['optimum']:.0f} | {100 * r['share_of_phi_squared_at_optimum']['F_STS']:.1f} % | "
            f"{bands} | {ms[0]} | {ms[1]} | {ms[2]} |")
    lines.append("")
    for r in records:
        if r.get("table1_order"):
            lines.append(f"Table I best-cost order under {r['reading']}: {' < '.join(r['table1_order'])} "
                         f"(paper: {' < '.join(PAPER['table1_best_cost_order'])})")
    return "\n".join(lines) + "\n"


def plot(records: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(records)
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 4.0), squeeze=False)
    for ax, r in zip(axes[0], records):
        for k, col in zip(("l1", "l2", "l3", "l4"), ("C0", "C1", "C2", "C3")):
            s = r["fig10"][k]
            ax.plot(s["values"], s["force"], c=col, lw=2, label=f"vary {k}")
        for k, v in PAPER["fig10_peaks"].items():
            ax.axvline(v, c={"l2": "C1", "l3": "C2", "l4": "C3"}[k], ls=":", lw=1)
        ax.set_title(f"{r['reading']}: ratio {r['ratio']:.2f}", fontsize=10)
        ax.set_xlabel("link length [m] (others at the paper's optimum)")
        ax.set_ylabel("F_H [N]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Huo Fig. 10 under each reading (dotted: the paper's peaks)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m design_loop.readings", description=__doc__.splitlines()[0])
    ap.add_argument("--readings", nargs="+", help="reading names or YAML paths (default: every huo2025*.yaml)")
    ap.add_argument("--random", type=int, default=1000, help="seeded uniform random designs (default 1000)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random designs")
    ap.add_argument("--iterations", type=int, default=300, help="MSCFA iterations (Pop 81; 0 skips MSCFA)")
    ap.add_argument("--pop", type=int, default=81, help="MSCFA population (Huo: 81)")
    ap.add_argument("--table1", action="append", default=[], metavar="READING=DIR",
                    help="add the best-cost order of a compare run (DIR/results.json) on READING")
    ap.add_argument("--out", default="runs/readings", help="output folder")
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error")
    args = ap.parse_args(argv)
    return run_cli(lambda: _run(args), args.debug)


def _run(args) -> int:
    if args.iterations < 0:
        raise ConfigError(f"--iterations must be >= 0, got {args.iterations}")
    if args.pop < 2:
        raise ConfigError(f"--pop must be >= 2, got {args.pop}")
    tables = {}
    for item in args.table1:
        if "=" not in item:
            raise ConfigError(f"--table1 wants READING=DIR, got {item!r}")
        k, v = item.split("=", 1)
        tables[k] = Path(v) / "results.json"
        if not tables[k].is_file():
            raise ConfigError(f"--table1 {item}: no {tables[k]}")
    names = args.readings or available_readings()
    records = []
    for name in names:
        rec = score_reading(name, args.random, args.seed, args.iterations, args.pop)
        if name in tables:
            rec["table1_order"] = table1_ordering(tables[name])
        records.append(rec)
        print(f"{name}: ratio {rec['ratio']:.3f}, {100 * rec['random']['fraction_better_than_optimum']:.1f} % "
              f"random better" + (f", MSCFA max |dl| {rec['mscfa']['max_link_distance']:.3f} m"
                                  if "mscfa" in rec else ""), file=sys.stderr)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "readings.json").write_text(json.dumps({"paper": PAPER, "readings": records}, indent=1))
    md = markdown(records)
    (out / "readings.md").write_text(md)
    plot(records, out / "readings.png")
    print(md)
    print(f"wrote {out / 'readings.md'}, {out / 'readings.json'}, {out / 'readings.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
