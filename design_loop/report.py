"""``python -m design_loop.report STUDY.sqlite``: static metrics vs learned performance of a bi-level study.

    python -m design_loop.report runs/bilevel_grasp_reach/study.sqlite            # -> runs/.../report/
    python -m design_loop.report runs/bilevel_grasp_reach/study.sqlite --top-k 3 --out runs/rep --json

Reads only the store. Per design: Phi and the 11 sub-objectives of Huo eq. (4) beside the learned score (and the
from-scratch score of shortlisted designs). Agreement: Spearman and Kendall rank correlations between each
static metric (negated: higher = better) and the learned score, with percentile-bootstrap confidence intervals;
top-k overlap; regret = learned score of the best learned design minus that of the design with the lowest Phi.
Also where the paper's optimum and baseline stand under learned control, and the Pareto front of (Phi, -score).
Ties of the score are counted and warned about; top-k overlap and regret are marked "not informative" when the
score is nearly constant (``rank_stats.nearly_constant``). A study in inner mode ``scripted`` reports a
"scripted-controller score", not a learned one. The store is opened read-only (a read-only copy works, and a
running study is not disturbed). Writes ``report.md``, ``report.json``, ``scatter.png`` (Phi and every
sub-objective vs the score) and ``pareto.png``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from design_loop.cli import ArgumentParser, check_int, run_main
from design_loop.problems.srl_huo2025 import OBJECTIVE_NAMES
from design_loop.rank_stats import (
    nearly_constant,
    pareto_front,
    rank_correlation,
    regret,
    ties,
    top_k_chance,
    top_k_overlap,
)
from design_loop.store import StoreError, StudyStore, code_revision_counts
from design_loop.tasks import score_label
from srl_gym.design import PRESETS


def _xkey(x) -> tuple:
    return tuple(float(v) for v in np.asarray(x, float))


def collect(store: StudyStore, study: str | None = None) -> dict:
    """Every design of the study with its static and learned numbers (a JSON-ready dict)."""
    runs = store.runs(study)
    if not runs:
        raise StoreError(f"{store.path} holds no study{'' if study is None else ' named ' + repr(study)}",
                         usage=True)
    run = runs[0]
    cfg = json.loads(run["config"])
    if "tasks" not in cfg or "inner" not in cfg:
        raise StoreError(f"{store.path}: run {run['study']!r} is not a bi-level study (design_loop.run); "
                         f"python -m design_loop.compare writes its own tables", usage=True)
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
    by_mode: dict[str, int] = {}
    for r in rows:
        if r["mode"] != "static":
            by_mode[r["mode"]] = by_mode.get(r["mode"], 0) + 1
    revisions = code_revision_counts(rows)
    return {"study": study, "store": str(store.path), "config": cfg, "mode": mode, "score_label": score_label(mode),
            "designs": designs, "references": refs, "n_proposed": len(proposed), "code_revisions": revisions,
            "n_inner_evaluations": sum(by_mode.values()), "n_inner_by_mode": by_mode,
            "n_failed": sum(1 for r in rows if r["mode"] != "static" and r["status"] != "ok")}


def analyse(data: dict, top_k: int = 5, n_boot: int = 2000, seed: int = 0) -> dict:
    """Rank agreement of every static metric with the learned score over the study's designs."""
    ds = [d for d in data["designs"] if d["phi"] is not None and d["learned"] is not None]
    y = np.array([d["learned"] for d in ds])
    phi = np.array([d["phi"] for d in ds])
    F = np.array([[d["objectives"][n] for n in OBJECTIVE_NAMES] for d in ds]).reshape(len(ds), -1)
    label = data.get("score_label") or score_label(data.get("mode", ""))
    out = {"n_designs": len(ds), "top_k": int(min(top_k, len(ds))), "correlations": {}, "warnings": [],
           "ties": {"score": ties(y), "Phi": ties(phi)}, "score_nearly_constant": bool(nearly_constant(y))}
    metrics = {"Phi": phi, **{n: F[:, i] for i, n in enumerate(OBJECTIVE_NAMES)}}
    for name, v in metrics.items():
        out["correlations"][name] = {k: rank_correlation(-v, y, k, n_boot, seed=seed) for k in ("spearman", "kendall")}
    t = out["ties"]["score"]
    if t["n_tied"]:
        out["warnings"].append(
            f"ties: {t['n_tied']} of {t['n']} designs share their {label} with another design (largest group: "
            f"{t['largest_group']} designs at {t['largest_value']:.4g}); Spearman ranks ties by their mean, Kendall "
            f"tau-b counts tied pairs as neither agreeing nor disagreeing")
    if out["score_nearly_constant"] and len(ds):
        out["warnings"].append(
            f"the {label} is nearly constant ({t['largest_group']} of {t['n']} designs share one value): rank "
            f"correlations rest on {t['n'] - t['largest_group']} designs; top-k overlap and regret are not "
            f"informative")
    revs = data.get("code_revisions") or {}
    if len(revs) > 1:
        out["warnings"].append(
            "the store's evaluations were computed by " + str(len(revs)) + " code revisions ("
            + ", ".join(f"{k}: {n}" for k, n in sorted(revs.items(), key=lambda kv: -kv[1]))
            + "): a study continued after a code change reuses its stored results (their key holds the design, mode, "
              "seeds and budgets, not the code); run into a new --out to compute every design with one revision")
    undef = out["correlations"]["Phi"]["spearman"]["n_undefined"]
    if undef > 0.05 * n_boot:
        out["warnings"].append(f"{100 * undef / n_boot:.0f} % of the bootstrap resamples had a constant {label} "
                               f"(counted as no association): the confidence intervals are wide for that reason")
    if len(ds):
        out["top_k_overlap"] = top_k_overlap(-phi, y, top_k)
        out["top_k_chance"] = top_k_chance(y, top_k)
        out["top_k_informative"] = bool(not out["score_nearly_constant"] and out["top_k_chance"] < 1.0
                                        and np.isfinite(out["top_k_overlap"]))
        out["regret"] = regret(-phi, y)
        out["regret"]["informative"] = bool(not out["score_nearly_constant"])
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
        return f"undefined ({c.get('ci_note') or 'constant'})"
    if not np.isfinite(c["ci_low"]):
        return f"{c['value']:+.2f} [no CI: {c.get('ci_note')}]"
    return f"{c['value']:+.2f} [{_f(c['ci_low'], '+.2f')}, {_f(c['ci_high'], '+.2f')}]"


def markdown(data: dict, an: dict) -> str:
    cfg = data["config"]
    label = data.get("score_label") or score_label(data["mode"])
    tasks = ", ".join(f"{t['task']} ({t.get('score') or 'default score'}, w {t['weight']})" for t in cfg["tasks"])
    by_mode = ", ".join(f"{n} {m}" for m, n in data.get("n_inner_by_mode", {}).items())
    L = [f"# Bi-level design study `{data['study']}`", "",
         f"- tasks: {tasks}; inner mode **{data['mode']}** ({cfg['inner']['episodes']} episodes per design; budgets "
         f"{ {k: v for k, v in cfg['inner'].items() if k.endswith('timesteps')} or 'none'}); the score is a "
         f"**{label}**" + (" (no learning: the task's scripted controller)" if data["mode"] == "scripted" else ""),
         f"- objective: {cfg['objective']}; optimiser {cfg['optimizer']['name']} (pop {cfg['optimizer']['pop']}, "
         f"{cfg['optimizer']['iterations']} iterations, seed {cfg['optimizer']['seed']}); the optimiser minimises "
         f"cost = " + {"learned": f"-{label}", "static": "Phi", "both": f"(Phi, -{label})"}.get(cfg["objective"], "?"),
         f"- designs: the optimiser proposed {data.get('n_proposed', len(data['designs']))} "
         f"({len(data['designs'])} distinct, {an['n_designs']} with both scores) + {len(data['references'])} reference "
         f"designs; inner evaluations in the store: {data['n_inner_evaluations']}"
         + (f" ({by_mode})" if by_mode else "") + f", {data['n_failed']} of them failed or diverged (penalised)", ""]
    if an.get("warnings"):
        L += ["## Warnings", ""] + [f"- {w}" for w in an["warnings"]] + [""]
    L += [f"## Static metric vs {label} (rank correlation, 95 % bootstrap CI)", "",
          f"Positive = the static metric (lower is better) ranks designs like the {label} (higher is better).", "",
          "| static metric | Spearman ρ | Kendall τ |", "|---|---|---|"]
    for name, c in an["correlations"].items():
        L.append(f"| {name} | {_corr_cell(c['spearman'])} | {_corr_cell(c['kendall'])} |")
    if an["n_designs"]:
        r = an["regret"]
        lp, sp = an["learned_pick"], an["static_pick"]
        why = f"not informative: the {label} is nearly constant"
        ov = f"{_f(an['top_k_overlap'], '.2f')} (a random pick: {_f(an['top_k_chance'], '.2f')})"
        if not an["top_k_informative"]:
            ov += f", {why if an['score_nearly_constant'] else 'not informative: every pick overlaps'}"
        rg = (f"{r['regret']:.4g} ({100 * r['regret_fraction_of_range']:.0f} % of the {label} range)"
              + ("" if r["informative"] else f", {why}"))
        L += ["", f"Top-{an['top_k']} overlap (Phi vs {label}): {ov}", "",
              f"Regret of choosing the static optimum: {rg}", "",
              "## The loop's pick vs the static optimum", "",
              f"| | design [l1, l2, l3, l4, c] m | Phi | {label} |", "|---|---|---|---|",
              f"| best {label} | {np.round(lp['x'], 3).tolist()} | {_f(lp['phi'], '.4f')} | "
              f"{_f(lp['learned'], '.4g')} |",
              f"| lowest Phi | {np.round(sp['x'], 3).tolist()} | {_f(sp['phi'], '.4f')} | {_f(sp['learned'], '.4g')} |"]
        for name, ref in data["references"].items():
            pct = ref.get("learned_percentile")
            where = "" if pct is None else f" (as good as or better than {pct:.0f} % of the study's designs)"
            L.append(f"| {name} (paper) | {np.round(ref['x'], 3).tolist()} | {_f(ref['phi'], '.4f')} | "
                     f"{_f(ref['learned'], '.4g')}{where} |")
        L += ["", f"## Pareto front of (Phi, -{label})", "", f"| design | Phi | {label} |", "|---|---|---|"]
        for d in an["pareto_front"]:
            L.append(f"| {np.round(d['x'], 3).tolist()} | {d['phi']:.4f} | {d['learned']:.4g} |")
    if "cheap_vs_scratch" in an:
        c = an["cheap_vs_scratch"]
        L += ["", f"Shortlist: {data['mode']} score vs from-scratch score: Spearman {_corr_cell(c['spearman'])}, "
                  f"Kendall {_corr_cell(c['kendall'])}"]
    L += ["", f"## Designs (by {label})", "",
          "| l1 | l2 | l3 | l4 | c | Phi | " + " | ".join(OBJECTIVE_NAMES) + f" | {label} | scratch | status |",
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
    ylab = f"{data.get('score_label') or score_label(data['mode'])} ({score or 'default'}, {data['mode']})"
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
    ap = ArgumentParser(prog="python -m design_loop.report", description=__doc__.splitlines()[0])
    ap.add_argument("store", help="study.sqlite of python -m design_loop.run (or its folder)")
    ap.add_argument("--study", default=None, help="study name (default: the store's first)")
    ap.add_argument("--out", default=None, help="output folder (default: <store folder>/report)")
    ap.add_argument("--top-k", type=int, default=5, help="k of the top-k overlap (>= 1)")
    ap.add_argument("--bootstrap", type=int, default=2000, help="bootstrap resamples of the CIs (>= 1)")
    ap.add_argument("--seed", type=int, default=0, help="bootstrap seed (>= 0)")
    ap.add_argument("--json", action="store_true", help="print the JSON instead of the Markdown")
    args = ap.parse_args(argv)

    def body() -> int:
        check_int("--top-k", args.top_k, 1)
        check_int("--bootstrap", args.bootstrap, 1, 1_000_000)
        check_int("--seed", args.seed, 0, 2**32 - 1)
        path = Path(args.store)
        if path.is_dir() and (path / "study.sqlite").is_file():
            path = path / "study.sqlite"
        with StudyStore(path, create=False, readonly=True) as store:
            data = collect(store, args.study)
        an = analyse(data, args.top_k, args.bootstrap, args.seed)
        out = Path(args.out) if args.out else path.parent / "report"
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"cannot write the report to {out} ({exc.strerror or exc}); give --out FOLDER "
                             f"(the store itself is only read)", usage=True) from None
        md = markdown(data, an)
        (out / "report.md").write_text(md)
        full = {**data, "analysis": an}
        (out / "report.json").write_text(json.dumps(full, indent=1, default=float))
        pngs = figures(data, an, out)
        print(json.dumps(full, default=float) if args.json else md)
        for w in an["warnings"]:
            print(f"warning: {w}", file=sys.stderr)
        print(f"wrote {out / 'report.md'}, {out / 'report.json'}" + "".join(f", {p}" for p in pngs), file=sys.stderr)
        return 0

    return run_main(body, args.debug)


if __name__ == "__main__":
    raise SystemExit(main())
