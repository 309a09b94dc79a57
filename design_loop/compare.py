"""``python -m design_loop.compare``: reproducible optimiser comparisons in the papers' table formats.

    python -m design_loop.compare --config configs/design/huo2025_table1.yaml
    python -m design_loop.compare --config liu2024_tables --seeds 3 --iterations 50 --out runs/liu_quick
    python -m design_loop.compare --config huo2025_table1 --budget iterations     # the papers' per-iteration budget

Budgets (``budget`` in the config or ``--budget``): ``evaluations`` (default) gives every algorithm exactly
``pop x iterations`` evaluations (``design_loop.optimizers.budget.EvaluationBudget``: Harris Hawks' dives, SCA-HHO's
sine-cosine rounds and niapy's firefly use more than ``pop`` evaluations per iteration, so equal iterations are not
equal cost); ``iterations`` runs ``iterations`` iterations of each algorithm, as the papers do. Tables report
evaluations beside iterations either way.

Every (variant, algorithm, seed) run is stored in ``OUT/study.sqlite``; rerunning the same command
resumes a killed study and reuses finished runs. Writes ``OUT/results.json``, ``OUT/results.md`` and
``OUT/convergence.png`` (Huo Fig. 6 / Liu Fig. 7).
"""

from __future__ import annotations

import json
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from design_loop.cli import ArgumentParser, check_int, run_main
from srl_gym.config import from_mapping, load_yaml, resolve_config_path
from srl_gym.errors import ConfigError


@dataclass(frozen=True)
class CompareConfig:
    """A comparison study (``configs/design/*_table*.yaml``)."""

    study: str
    problem: str
    algorithms: tuple[str, ...]
    pop: int
    iterations: int
    seeds: int
    problem_args: MappingProxyType[str, str | float] = field(default_factory=lambda: MappingProxyType({}))
    variants: MappingProxyType[str, tuple[float, float]] = field(default_factory=lambda: MappingProxyType({}))
    params: MappingProxyType[str, MappingProxyType[str, float]] = field(default_factory=lambda: MappingProxyType({}))
    enforce_length: bool = False
    threshold: float | None = None
    conv_rel_tol: float = 0.01
    workers: int = 2
    table: str = "huo"
    out: str = ""
    budget: str = "evaluations"

    def __post_init__(self) -> None:
        from design_loop.optimizers import OPTIMIZERS
        from design_loop.problems.objectives import PROBLEMS

        if self.problem not in PROBLEMS:
            raise ConfigError(f"unknown problem {self.problem!r} (available: {', '.join(PROBLEMS)})")
        for a in self.algorithms:
            if a not in OPTIMIZERS:
                import difflib

                hint = difflib.get_close_matches(a, list(OPTIMIZERS), n=1)
                extra = f"; did you mean {hint[0]!r}?" if hint else ""
                raise ConfigError(f"unknown algorithm {a!r}{extra} (available: {', '.join(OPTIMIZERS)})")
        for k, v in (("pop", self.pop), ("iterations", self.iterations), ("seeds", self.seeds),
                     ("workers", self.workers)):
            if v < 1:
                raise ConfigError(f"{k} must be >= 1, got {v}")
        if self.conv_rel_tol < 0:
            raise ConfigError(f"conv_rel_tol = {self.conv_rel_tol} must be >= 0")
        if self.table not in ("huo", "liu"):
            raise ConfigError(f"table must be 'huo' or 'liu', got {self.table!r}")
        if self.budget not in ("evaluations", "iterations"):
            raise ConfigError(f"budget must be 'evaluations' (pop x iterations for every algorithm) or 'iterations' "
                              f"(the papers' convention), got {self.budget!r}")

    @property
    def max_evals(self) -> int | None:
        """The evaluation budget of every run (None: ``iterations`` iterations each)."""
        return self.pop * self.iterations if self.budget == "evaluations" else None

    @classmethod
    def load(cls, name_or_path) -> CompareConfig:
        path = resolve_config_path(name_or_path, "design")
        return from_mapping(cls, load_yaml(path), where=str(path))


def _objective(cfg: CompareConfig, variant: str):
    from design_loop.problems.objectives import PROBLEMS

    kwargs = dict(cfg.problem_args)
    if cfg.problem == "exo_liu2024":
        kwargs["enforce_length"] = cfg.enforce_length
        if variant:
            kwargs["weights"] = tuple(cfg.variants[variant])
    return PROBLEMS[cfg.problem](**kwargs)


_CACHE: dict = {}
_PARENT: int | None = None  # in a pool worker: the pid of the comparison process, which holds the store's lock


def _init_worker(parent_pid: int) -> None:
    """Pool worker: die with the comparison process, write only while it lives, leave Ctrl-C to it."""
    global _PARENT
    from design_loop.executor import die_with_parent

    _PARENT = parent_pid
    die_with_parent(parent_pid)


def _run_task(cfg_dict: dict, store_path: str, variant: str, algorithm: str, seed: int) -> dict:
    """Worker: one stored run (a process keeps its problems between tasks). The config travels as a
    plain dict (mapping proxies do not pickle)."""
    from design_loop.store import StudyStore
    from design_loop.study import run_stored

    cfg = from_mapping(CompareConfig, cfg_dict, where="worker")
    key = (cfg.problem, variant)
    if key not in _CACHE:
        _CACHE[key] = _objective(cfg, variant)
    params = dict(cfg.params.get(algorithm, {}))
    if cfg.max_evals is not None:
        params["max_evals"] = cfg.max_evals
    with StudyStore(store_path, worker_of=_PARENT) as store:
        s = run_stored(store, cfg.study, _CACHE[key], algorithm, seed, cfg.pop, cfg.iterations, variant, params,
                       {"enforce_length": cfg.enforce_length, "problem_args": dict(cfg.problem_args)})
    return {"algorithm": s.algorithm, "variant": s.variant, "seed": s.seed, "history": s.history,
            "x_best": s.x_best.tolist(), "f_best": s.f_best, "n_evals": s.n_evals, "iterations": s.iterations,
            "time_per_iter_s": s.time_per_iter_s, "replayed": s.replayed_evals, "new": s.new_evals, "extra": s.extra}


def run_comparison(cfg: CompareConfig, out: Path, progress: bool = True) -> list[dict]:
    """Run every (variant, algorithm, seed) of ``cfg`` into ``out/study.sqlite``; returns the run summaries."""
    from design_loop.store import StudyStore

    store_path = str(out / "study.sqlite")
    # create (or check) the store and hold its writer lock for the whole comparison; the pool's workers write
    # under it (StudyStore(worker_of=this pid)) and die with this process
    lock = StudyStore(store_path)
    try:
        lock.conn.close()  # keep only the lock: forked workers must not inherit an open SQLite connection
        lock.conn = None
        results = _run_tasks(cfg, store_path, progress)
    finally:
        lock.close()
    return results


def _run_tasks(cfg: CompareConfig, store_path: str, progress: bool) -> list[dict]:
    variants = list(cfg.variants) or [""]
    tasks = [(v, a, s) for v in variants for a in cfg.algorithms for s in range(cfg.seeds)]
    results = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), desc=f"{cfg.study}", unit="run")
    if cfg.workers == 1:
        for t in tasks:
            results.append(_run_task(_as_dict(cfg), store_path, *t))
            bar and bar.update(1)
    else:
        from design_loop.executor import kill_pool, sigint_blocked

        env = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
        os.environ.update(env)
        pool = ProcessPoolExecutor(max_workers=cfg.workers, initializer=_init_worker, initargs=(os.getpid(),))
        try:
            with sigint_blocked():  # the first submit() forks the workers
                futs = [pool.submit(_run_task, _as_dict(cfg), store_path, *t) for t in tasks]
            for f in as_completed(futs):
                results.append(f.result())
                bar and bar.update(1)
        except BaseException:
            kill_pool(pool)  # Ctrl-C or a failed run: stop the other workers now
            raise
        pool.shutdown(wait=True)
    if bar:
        bar.close()
    order = {t: i for i, t in enumerate(tasks)}
    results.sort(key=lambda r: order[(r["variant"], r["algorithm"], r["seed"])])
    return results


def summarize(cfg: CompareConfig, results: list[dict]) -> list[dict]:
    """One record per (algorithm, variant): the numbers of Huo Table I / Liu Tables 2-7."""
    from design_loop.optimizers import SOURCES
    from design_loop.study import convergence_iteration

    records = []
    for variant in list(cfg.variants) or [""]:
        for alg in cfg.algorithms:
            runs = [r for r in results if r["algorithm"] == alg and r["variant"] == variant]
            if not runs:
                continue
            costs = np.array([r["f_best"] for r in runs])
            best = runs[int(np.argmin(costs))]
            conv = [convergence_iteration(r["history"], cfg.threshold, cfg.conv_rel_tol) for r in runs]
            conv_ok = [c for c in conv if c is not None]
            # evaluations at convergence: the run's mean evaluations per iteration times the iteration
            conv_ev = [c * r["n_evals"] / max(r["iterations"], 1) for c, r in zip(conv, runs) if c is not None]
            rec = {
                "algorithm": alg, "source": SOURCES.get(alg, alg), "variant": variant or None, "n_seeds": len(runs),
                "best_cost_mean": float(costs.mean()), "best_cost_std": float(costs.std()),
                "best_solution": best["x_best"], "conv_iter": float(np.mean(conv_ok)) if conv_ok else None,
                "conv_iter_std": float(np.std(conv_ok)) if conv_ok else None,
                "conv_reached": f"{len(conv_ok)}/{len(runs)}",
                "conv_evals": float(np.mean(conv_ev)) if conv_ev else None,
                "time_per_iter_s": float(np.mean([r["time_per_iter_s"] for r in runs])),
                "n_evals_mean": float(np.mean([r["n_evals"] for r in runs])),
                "n_evals_min": int(min(r["n_evals"] for r in runs)),
                "n_evals_max": int(max(r["n_evals"] for r in runs)),
                "iterations_mean": float(np.mean([r["iterations"] for r in runs])),
                "budget": cfg.budget,
                **best["extra"],
            }
            if cfg.table == "liu":
                rec["objective_value_mean"] = float(-costs.mean())
            records.append(rec)
    return records


def markdown_table(cfg: CompareConfig, records: list[dict]) -> str:
    lines = []
    if cfg.table == "huo":
        thr = f"cost <= {cfg.threshold}" if cfg.threshold is not None else f"within {cfg.conv_rel_tol:.0%} of final"
        lines += [f"### {cfg.study}: Huo Table I format (MaxDT = {cfg.iterations}, Pop = {cfg.pop}, "
                  f"{records[0]['n_seeds'] if records else 0} seeds; {_budget_text(cfg)}; conv. iter = first "
                  f"iteration with {thr})", "",
                  "| Algorithm | MaxDT | Pop | Evaluations | Iterations run | Best Cost | Best Solution | Total Length "
                  "| Conv Iter | Conv Evals | Time Cost (per iter) |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in records:
            conv = "—" if r["conv_iter"] is None else f"{r['conv_iter']:.0f} ± {r['conv_iter_std']:.0f}"
            conv_e = "—" if r.get("conv_evals") is None else f"{r['conv_evals']:,.0f}"
            sol = "[" + ", ".join(f"{v:.3f}" for v in r["best_solution"]) + "]"
            lines.append(f"| {r['algorithm']} ({r['source']}) | {cfg.iterations} | {cfg.pop} | {_evals_text(r)} | "
                         f"{r['iterations_mean']:.0f} | {r['best_cost_mean']:.4f} ± {r['best_cost_std']:.4f} | {sol} | "
                         f"{r.get('total_length', float('nan')):.3f} m | {conv} | {conv_e} | "
                         f"{r['time_per_iter_s']:.3f} s |")
        return "\n".join(lines) + "\n"
    for variant in list(cfg.variants) or [""]:
        rows = [r for r in records if r["variant"] == (variant or None)]
        lines += [f"### {cfg.study}, weight ratio {variant}: Liu Tables 2-4 (optimal solution) and 5-7 (metrics); "
                  f"{_budget_text(cfg)}", "",
                  "| Algorithm | Evaluations | Iterations run | H2 (mm) | L2 (mm) | L3 (mm) | Objective (best) | "
                  "Objective mean ± std | S(A1) mm² | S(A2) mm² | S(A3) mm² | Workspace area mm² | (20) holds | "
                  "Conv Iter |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            x = r["best_solution"]
            conv = "—" if r["conv_iter"] is None else f"{r['conv_iter']:.0f}"
            lines.append(
                f"| {r['algorithm']} | {_evals_text(r)} | {r['iterations_mean']:.0f} | {x[0]:.4f} | {x[1]:.4f} | "
                f"{x[2]:.4f} | {r['objective_value']:.4e} | "
                f"{r['objective_value_mean']:.4e} ± {r['best_cost_std']:.2e} | {r['S_A1']:.4e} | {r['S_A2']:.4e} | "
                f"{r['S_A3']:.4e} | {r['workspace_area']:.4e} | {'yes' if r['satisfies_length_constraint'] else 'no'} "
                f"| {conv} |")
        lines.append("")
    return "\n".join(lines)


def convergence_plot(cfg: CompareConfig, results: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    variants = list(cfg.variants) or [""]
    fig, axes = plt.subplots(1, len(variants), figsize=(6.5 * len(variants), 4.5), squeeze=False)
    for ax, v in zip(axes[0], variants):
        for alg in cfg.algorithms:
            hs = [r["history"] for r in results if r["algorithm"] == alg and r["variant"] == v]
            if not hs:
                continue
            runs = [r for r in results if r["algorithm"] == alg and r["variant"] == v]
            n = min(len(h) for h in hs)
            H = np.array([h[:n] for h in hs])
            mean = H.mean(axis=0) if cfg.table == "huo" else -H.mean(axis=0)
            per_iter = np.mean([r["n_evals"] / max(r["iterations"], 1) for r in runs])
            ax.plot(np.arange(1, n + 1) * per_iter, mean, label=alg, lw=2)
        if cfg.table == "huo" and cfg.threshold is not None:
            ax.axhline(cfg.threshold, c="k", ls=":", lw=1)
        ax.set_xlabel("evaluations (iterations x the run's evaluations per iteration)")
        ax.set_ylabel("best cost (Phi), mean over seeds" if cfg.table == "huo" else "objective Z, mean over seeds")
        ax.set_title(f"{cfg.study}" + (f", w1:w2 = {v}" if v else ""))
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(prog="python -m design_loop.compare", description=__doc__.splitlines()[0])
    ap.add_argument("--config", required=True, help="comparison config name or YAML path (configs/design/)")
    ap.add_argument("--seeds", type=int, help="override the number of seeds (>= 1)")
    ap.add_argument("--iterations", type=int, help="override the iterations per run (>= 1)")
    ap.add_argument("--pop", type=int, help="override the population size (>= 1)")
    ap.add_argument("--workers", type=int, help="parallel processes (>= 1; default from the config)")
    ap.add_argument("--algorithms", nargs="+", help="run only these algorithms")
    ap.add_argument("--out", help="output folder (default runs/<study>)")
    ap.add_argument("--budget", choices=("evaluations", "iterations"),
                    help="equal evaluations (pop x iterations, default) or the papers' equal iterations")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    where = {"out": None}

    def body() -> int:
        over = {}
        for k in ("seeds", "iterations", "pop", "workers"):  # 0 is a value, not "not given"
            v = getattr(args, k)
            check_int(f"--{k}", v, 1)
            if v is not None:
                over[k] = v
        cfg = CompareConfig.load(args.config)
        if args.algorithms:
            over["algorithms"] = tuple(args.algorithms)
        if args.budget:
            over["budget"] = args.budget
        cfg = from_mapping(CompareConfig, {**_as_dict(cfg), **over}, where="command line")
        out = Path(args.out or cfg.out or f"runs/{cfg.study}")
        where["out"] = out
        results = run_comparison(cfg, out, progress=not args.no_progress)
        records = summarize(cfg, results)
        (out / "results.json").write_text(json.dumps(records, indent=2))
        md = markdown_table(cfg, records)
        (out / "results.md").write_text(md)
        convergence_plot(cfg, results, out / "convergence.png")
        print(md)
        print(f"wrote {out / 'results.json'}, {out / 'results.md'}, {out / 'convergence.png'} "
              f"(store {out / 'study.sqlite'})")
        return 0

    def interrupted() -> str:
        out = where["out"]
        return (f"interrupted: the comparison stopped; finished rounds are in {out / 'study.sqlite'}; rerun the "
                f"same command to resume") if out else "interrupted"

    return run_main(body, args.debug, interrupted)


def _budget_text(cfg: CompareConfig) -> str:
    if cfg.budget == "evaluations":
        return f"equal budgets of {cfg.max_evals:,} evaluations (pop x MaxDT) per run"
    return f"{cfg.iterations} iterations per run (the papers' convention; evaluations differ)"


def _evals_text(r: dict) -> str:
    lo, hi = r["n_evals_min"], r["n_evals_max"]
    return f"{lo:,}" if lo == hi else f"{lo:,}–{hi:,}"


def _as_dict(cfg: CompareConfig) -> dict:
    d = {}
    for k, v in cfg.__dict__.items():
        if isinstance(v, MappingProxyType):
            v = {kk: (dict(vv) if isinstance(vv, MappingProxyType) else list(vv) if isinstance(vv, tuple) else vv)
                 for kk, vv in v.items()}
        elif isinstance(v, tuple):
            v = list(v)
        d[k] = v
    return d


if __name__ == "__main__":
    raise SystemExit(main())
