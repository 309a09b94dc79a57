"""``python -m design_loop.report STUDY.sqlite``: static metrics vs learned performance of a bi-level study.

    python -m design_loop.report runs/bilevel_grasp_reach/study.sqlite            # -> runs/.../report/
    python -m design_loop.report runs/bilevel_grasp_reach/study.sqlite --top-k 3 --out runs/rep --json

Reads only the store. Per design: Phi and the 11 sub-objectives of Huo eq. (4) beside the learned score (and the
from-scratch score of shortlisted designs). Agreement: Spearman and Kendall rank correlations between each
static metric (negated: higher = better) and the learned score, with percentile-bootstrap confidence intervals;
top-k overlap; regret = learned score of the best learned design minus that of the design with the lowest Phi.
Also where the paper's optimum and baseline stand under learned control, and the Pareto front of (Phi, -score).
Writes ``report.md``, ``report.json``, ``scatter.png`` (Phi and every sub-objective vs the learned score) and
``pareto.png``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from design_loop.problems.srl_huo2025 import OBJECTIVE_NAMES
from design_loop.rank_stats import pareto_front, rank_correlation, regret, top_k_overlap
from design_loop.store import StoreError, StudyStore
from srl_gym.design import PRESETS
from srl_gym.errors import SRLGymError


def _xkey(x) -> tuple:
    return tuple(float(v) for v in np.asarray(x, float))


def collect(store: StudyStore, study: str | None = None) -> dict:
    """Every design of the study with its static and learned numbers (a JSON-ready dict)."""
    runs = store.runs(study)
    if not runs:
        raise StoreError(f"{store.path} holds no study{'' if study is None else ' named ' + repr(study)}")
    run = runs[0]
    cfg = json.loads(run["config"])
    if "tasks" not in cfg or "inner" not in cfg:
        raise StoreError(f"{store.path}: run {run['study']!r} is not a bi-level study (design_loop.run)")
    study = run["study"]
    mode = cfg["inner"]["mode"]
    tasks = [(t["task"], float(t["weight"]), t.get("penalty")) for t in cfg["tasks"]]
    from design_loop.tasks import get_score

    penalties = {}
    for t in cfg["tasks"]:
        p = t.get("penalty")
        penalties[t["task"]] = float(p if p is not None else get_score(t["task"], t.get("score")).penalty)
    proposed = [_xkey(e.x) for e in store.stored_evaluations(run["run_id"])]
    rows = store.inner_rows(study)
    static = {_xkey(r["x"]): r for r in rows if r["mode"] == "static"}
    inner: dict[tuple, dict] = {}
    for r in rows:
        if r["mode"] != "static":
            inner.setdefault((r["mode"], _xkey(r["x"])), {})[r["task"]] = r

    def learned(m, xk):
        parts = inner.get((m, xk))
        if not parts or any(t not in parts for t, _, _ in tasks):
            return None, None
        total, status = 0.0, "ok"
        for t, w, _ in tasks:
            r = parts[t]
            ok = r["status"] == "ok" and r["score"] is not None
            total += w * (r["score"] if ok else penalties[t])
            if not ok:
                status = f"{r['status']}: {r['reason']}"
        return total, status

    order = list(dict.fromkeys(proposed))
    designs = []
    for xk in order:
        s = static.get(xk)
        y, st = learned(mode, xk)
        ys, _ = learned("scratch", xk)
        designs.append({"x": list(xk), "phi": None if s is None else s["score"],
                        "objectives": None if s is None else s["metrics"]["objectives"], "learned": y, "status": st,
                        "scratch": ys, "times_proposed": proposed.count(xk)})
    refs = {}
    for name, d in PRESETS.items():
        xk = _xkey(d.to_vector())
        y, st = learned(mode, xk)
        s = static.get(xk)
        if y is not None or s is not None:
            refs[name] = {"x": list(xk), "phi": None if s is None else s["score"], "learned": y, "status": st,
                          "scratch": learned("scratch", xk)[0]}
    return {"study": study, "store": str(store.path), "config": cfg, "mode": mode, "designs": designs,
            "references": refs, "n_inner_evaluations": sum(1 for r in rows if r["mode"] != "static"),
            "n_failed": sum(1 for r in rows if r["mode"] != "static" and r["status"] != "ok")}


def analyse(data: dict, top_k: int = 5, n_boot: int = 2000, seed: int = 0) -> dict:
    """Rank agreement of every static metric with the learned score over the study's designs."""
    ds = [d for d in data["designs"] if d["phi"] is not None and d["learned"] is not None]
    y = np.array([d["learned"] for d in ds])
    phi = np.array([d["phi"] for d in ds])
    F = np.array([[d["objectives"][n] for n in OBJECTIVE_NAMES] for d in ds]).reshape(len(ds), -1)
    out = {"n_designs": len(ds), "top_k": int(min(top_k, len(ds))), "correlations": {}}
    metrics = {"Phi": phi, **{n: F[:, i] for i, n in enumerate(OBJECTIVE_NAMES)}}
    for name, v in metrics.items():
        out["correlations"][name] = {k: rank_correlation(-v, y, k, n_boot, seed=seed) for k in ("spearman", "kendall")}
    if len(ds):
        out["top_k_overlap"] = top_k_overlap(-phi, y, top_k)
        out["regret"] = regret(-phi, y)
        i_y, i_s = out["regret"]["learned_best_index"], out["regret"]["static_best_index"]
        out["learned_pick"] = ds[i_y]
        out["static_pick"] = ds[i_s]
        front = pareto_front(np.column_stack([phi, -y]))
        out["pareto_front"] = [ds[i] for i in front]
        for ref in data["references"].values():  # where the paper's designs rank among the study's
            if ref["learned"] is not None:
                ref["learned_percentile"] = float(100.0 * np.mean(y <= ref["learned"]))
            if ref["phi"] is not None:
                ref["phi_percentile_best"] = float(100.0 * np.mean(phi >= ref["phi"]))
    scr = [(d["learned"], d["scratch"]) for d in ds if d["scratch"] is not None]
    if len(scr) >= 3:
        a, b = np.array(scr).T
        out["cheap_vs_scratch"] = {k: rank_correlation(a, b, k, n_boot, seed=seed) for k in ("spearman", "kendall")}
    return out


def _f(v, fmt=".3f") -> str:
    return "n/a" if v is None or (isinstance(v, float) and not np.isfinite(v)) else format(v, fmt)


def _corr_cell(c: dict) -> str:
    if not np.isfinite(c["value"]):
        return "undefined (constant)"
    return f"{c['value']:+.2f} [{_f(c['ci_low'], '+.2f')}, {_f(c['ci_high'], '+.2f')}]"


def markdown(data: dict, an: dict) -> str:
    cfg = data["config"]
    tasks = ", ".join(f"{t['task']} ({t.get('score') or 'default score'}, w {t['weight']})" for t in cfg["tasks"])
    L = [f"# Bi-level design study `{data['study']}`", "",
         f"- tasks: {tasks}; inner mode **{data['mode']}** ({cfg['inner']['episodes']} episodes per design; budgets "
         f"{ {k: v for k, v in cfg['inner'].items() if k.endswith('timesteps')} or 'none'})",
         f"- objective: {cfg['objective']}; optimiser {cfg['optimizer']['name']} (pop {cfg['optimizer']['pop']}, "
         f"{cfg['optimizer']['iterations']} iterations, seed {cfg['optimizer']['seed']})",
         f"- {an['n_designs']} designs with both scores; {data['n_inner_evaluations']} inner evaluations, "
         f"{data['n_failed']} failed or diverged (penalised)", "",
         "## Static metric vs learned score (rank correlation, 95 % bootstrap CI)", "",
         "Positive = the static metric (lower is better) ranks designs like the learned score (higher is better).", "",
         "| static metric | Spearman ρ | Kendall τ |", "|---|---|---|"]
    for name, c in an["correlations"].items():
        L.append(f"| {name} | {_corr_cell(c['spearman'])} | {_corr_cell(c['kendall'])} |")
    if an["n_designs"]:
        r = an["regret"]
        lp, sp = an["learned_pick"], an["static_pick"]
        L += ["", f"Top-{an['top_k']} overlap (Phi vs learned): {_f(an['top_k_overlap'], '.2f')}", "",
              f"Regret of choosing the static optimum: {r['regret']:.4g} "
              f"({100 * r['regret_fraction_of_range']:.0f} % of the learned-score range)", "",
              "## The learned loop's pick vs the static optimum", "",
              "| | design [l1, l2, l3, l4, c] m | Phi | learned score |", "|---|---|---|---|",
              f"| best learned score | {np.round(lp['x'], 3).tolist()} | {_f(lp['phi'], '.4f')} | "
              f"{_f(lp['learned'], '.4g')} |",
              f"| lowest Phi | {np.round(sp['x'], 3).tolist()} | {_f(sp['phi'], '.4f')} | {_f(sp['learned'], '.4g')} |"]
        for name, ref in data["references"].items():
            pct = ref.get("learned_percentile")
            where = "" if pct is None else f" (as good as or better than {pct:.0f} % of the study's designs)"
            L.append(f"| {name} (paper) | {np.round(ref['x'], 3).tolist()} | {_f(ref['phi'], '.4f')} | "
                     f"{_f(ref['learned'], '.4g')}{where} |")
        L += ["", "## Pareto front of (Phi, -learned score)", "", "| design | Phi | learned |", "|---|---|---|"]
        for d in an["pareto_front"]:
            L.append(f"| {np.round(d['x'], 3).tolist()} | {d['phi']:.4f} | {d['learned']:.4g} |")
    if "cheap_vs_scratch" in an:
        c = an["cheap_vs_scratch"]
        L += ["", f"Shortlist: {data['mode']} score vs from-scratch score: Spearman {_corr_cell(c['spearman'])}, "
                  f"Kendall {_corr_cell(c['kendall'])}"]
    L += ["", "## Designs (by learned score)", "",
          "| l1 | l2 | l3 | l4 | c | Phi | " + " | ".join(OBJECTIVE_NAMES) + " | learned | scratch | status |",
          "|" + "---|" * (9 + len(OBJECTIVE_NAMES))]
    for d in sorted(data["designs"], key=lambda d: -(d["learned"] if d["learned"] is not None else -np.inf)):
        obj = d["objectives"] or {}
        L.append("| " + " | ".join(f"{v:.3f}" for v in d["x"]) + f" | {_f(d['phi'], '.4f')} | "
                 + " | ".join(_f(obj.get(n), ".3g") for n in OBJECTIVE_NAMES)
                 + f" | {_f(d['learned'], '.4g')} | {_f(d['scratch'], '.4g')} | {d['status'] or 'n/a'} |")
    return "\n".join(L) + "\n"


def figures(data: dict, an: dict, out: Path) -> list[Path]:
    """``scatter.png`` (Phi and each sub-objective vs learned score) and ``pareto.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ds = [d for d in data["designs"] if d["phi"] is not None and d["learned"] is not None]
    if not ds:
        return []
    y = np.array([d["learned"] for d in ds])
    score = data["config"]["tasks"][0].get("score") if len(data["config"]["tasks"]) == 1 else "weighted score"
    ylab = f"learned score ({score or 'default'}, {data['mode']})"
    names = ["Phi", *OBJECTIVE_NAMES]
    fig, axes = plt.subplots(3, 4, figsize=(15, 10))
    for ax, name in zip(axes.flat, names):
        v = np.array([d["phi"] if name == "Phi" else d["objectives"][name] for d in ds])
        ax.scatter(v, y, s=18, c="0.45", alpha=0.7)
        for i, (ref, d) in enumerate(data["references"].items()):
            if d["learned"] is not None and d["phi"] is not None and name == "Phi":
                ax.scatter([d["phi"]], [d["learned"]], marker="*", s=160, c=f"C{i}", label=ref, zorder=3)
        rho = an["correlations"][name]["spearman"]["value"]
        ax.set_title(f"{name}  (Spearman of -{name} vs score: {_f(rho, '+.2f')})", fontsize=9)
        ax.set_xlabel(f"{name} (lower is better)", fontsize=8)
        ax.tick_params(labelsize=7)
        if name == "Phi" and data["references"]:
            ax.legend(fontsize=7)
    for ax in axes[:, 0]:
        ax.set_ylabel(ylab, fontsize=8)
    fig.suptitle(f"{data['study']}: static metrics (Huo eq. 4) vs learned performance, {len(ds)} designs")
    fig.tight_layout()
    p1 = out / "scatter.png"
    fig.savefig(p1, dpi=90)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 5))
    phi = np.array([d["phi"] for d in ds])
    ax.scatter(phi, y, s=20, c="0.6", label="evaluated designs")
    front = an["pareto_front"]
    ax.plot([d["phi"] for d in front], [d["learned"] for d in front], "o-", c="C3", label="Pareto front")
    for i, (ref, d) in enumerate(data["references"].items()):
        if d["learned"] is not None and d["phi"] is not None:
            ax.scatter([d["phi"]], [d["learned"]], marker="*", s=200, c=f"C{i}", label=ref, zorder=3)
    ax.set_xlabel("static Phi (Huo eqs. 1-4, lower is better)")
    ax.set_ylabel(ylab)
    ax.set_title("Pareto front: minimise Phi, maximise the learned score")
    ax.legend(fontsize=8)
    fig.tight_layout()
    p2 = out / "pareto.png"
    fig.savefig(p2, dpi=100)
    plt.close(fig)
    return [p1, p2]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m design_loop.report", description=__doc__.splitlines()[0])
    ap.add_argument("store", help="study.sqlite of python -m design_loop.run")
    ap.add_argument("--study", default=None, help="study name (default: the store's first)")
    ap.add_argument("--out", default=None, help="output folder (default: <store folder>/report)")
    ap.add_argument("--top-k", type=int, default=5, help="k of the top-k overlap")
    ap.add_argument("--bootstrap", type=int, default=2000, help="bootstrap resamples of the CIs")
    ap.add_argument("--seed", type=int, default=0, help="bootstrap seed")
    ap.add_argument("--json", action="store_true", help="print the JSON instead of the Markdown")
    args = ap.parse_args(argv)
    try:
        if args.top_k < 1 or args.bootstrap < 1:
            raise SRLGymError(f"--top-k and --bootstrap must be >= 1, got {args.top_k} and {args.bootstrap}")
        with StudyStore(args.store, create=False) as store:
            data = collect(store, args.study)
        an = analyse(data, args.top_k, args.bootstrap, args.seed)
    except SRLGymError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path(args.store).parent / "report"
    out.mkdir(parents=True, exist_ok=True)
    md = markdown(data, an)
    (out / "report.md").write_text(md)
    full = {**data, "analysis": an}
    (out / "report.json").write_text(json.dumps(full, indent=1, default=float))
    pngs = figures(data, an, out)
    print(json.dumps(full, default=float) if args.json else md)
    print(f"wrote {out / 'report.md'}, {out / 'report.json'}" + "".join(f", {p}" for p in pngs), file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
