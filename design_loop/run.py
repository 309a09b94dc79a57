"""``python -m design_loop.run``: a bi-level design study (optimiser over designs outside, policies inside).

    python -m design_loop.run --config configs/design/bilevel_grasp_reach.yaml --out runs/bilevel_grasp
    python -m design_loop.run --config bilevel_sit_to_stand --set inner.mode=scripted --set execution.workers=1
    python -m design_loop.report runs/bilevel_grasp/study.sqlite

The outer optimiser (``optimizer.name``, MSCFA by default) proposes designs x = (l1..l4, c); each gets the
static Phi of Huo et al. (eqs. 1-4, ``SRLDesignProblem``) and a learned-performance score from the inner loop
(``design_loop.inner``) on the configured task(s); the optimiser minimises -score (``objective: learned``), Phi
(``static``) or both as objective vectors (``both``; the report draws the Pareto front). Everything is written to
``OUT/study.sqlite`` as it is computed: running the same command again resumes a killed study without
recomputing or duplicating any evaluation (inner results are keyed by design, task, mode, seeds, budgets and
policy hash; the optimiser is replayed with its seed, ``design_loop.study.run_stored``).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from design_loop.bilevel_config import BilevelConfig
from design_loop.cli import ArgumentParser, run_main
from design_loop.executor import make_executor
from design_loop.inner import InnerJob, file_sha256, pretrain, run_inner_job
from design_loop.problems.objectives import Objective
from design_loop.store import StoreError, StudyStore, code_revision_counts, package_versions
from design_loop.study import run_config, run_stored
from design_loop.tasks import get_task, score_label
from srl_gym.config import resolve_config_path
from srl_gym.design import DESIGN_LB, DESIGN_UB, SRLDesign
from srl_gym.errors import ConfigError, SRLGymError

STORE_NAME = "study.sqlite"


def static_key(static_cfg_hash: str, x) -> str:
    ident = {"static": static_cfg_hash, "x": [float(v).hex() for v in x]}
    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:32]


def loop_config(cfg: BilevelConfig) -> dict:
    """The part of the configuration the outer loop's results depend on (stored with the run; a resume with a
    different one is refused). Execution, shortlist, reference designs and the budgets of other modes may change
    between resumes."""
    d = cfg.as_dict()
    inner = cfg.inner
    used = {"mode": inner.mode, "eval_seed": inner.eval_seed, "episodes": inner.episodes, **inner.budget()}
    if inner.mode != "scripted":  # settings the main mode does not use (e.g. the shortlist's budget) may change
        used.update(algo=inner.algo, train_seed=inner.train_seed, n_envs=inner.n_envs, pretrained=inner.pretrained)
    return {**{k: d[k] for k in ("study", "tasks", "objective", "optimizer", "static")}, "inner": used}


class StudyFailedError(SRLGymError):
    """Every inner evaluation of a mode failed: the study stops instead of optimising penalties."""


class _StopStudy(BaseException):
    """Carries a :class:`StudyFailedError` or a :class:`StoreError` out of the objective (``Objective`` isolates
    ordinary exceptions point by point, which would re-run and penalise every design)."""

    def __init__(self, error: SRLGymError):
        super().__init__(str(error))
        self.error = error


@dataclass
class StudyResult:
    """What a run of the study did. Inner evaluations: ``computed + cached`` were requested (``failed`` of them
    failed or diverged and were penalised); designs: the optimiser proposed ``proposed`` (``replayed`` of them
    read back from the store by the resume replay), plus ``references`` reference designs."""

    out: Path
    store_path: Path
    x_best: np.ndarray
    f_best: float
    n_designs: int
    computed: int = 0
    cached: int = 0
    failed: int = 0
    wall_time_s: float = 0.0
    policies: dict = field(default_factory=dict)
    proposed: int = 0
    replayed: int = 0
    references: int = 0


class BilevelStudy:
    """One study folder: its store, the static problem, the policies and the executor."""

    def __init__(self, cfg: BilevelConfig, out: str | Path, job_fn=run_inner_job, executor=None, log=print):
        self.cfg, self.out, self.job_fn, self.log = cfg, Path(out), job_fn, log
        from design_loop.problems.srl_huo2025 import SRLDesignProblem

        # everything that can be checked without writing is checked before the folder and the store exist
        self.static_path = resolve_config_path(cfg.static, "design")
        self.static_hash = hashlib.sha256(self.static_path.read_bytes()).hexdigest()[:16]
        self.problem = SRLDesignProblem(cfg.static)
        self.store = StudyStore(self.out / STORE_NAME)  # the writer lock: one process writes a study at a time
        if self.store.stale_lock:
            h = self.store.stale_lock
            self.log(f"note: the last writer of {self.store.path} (pid {h.get('pid')} on {h.get('host')}) ended "
                     f"without closing it; its stale lock was taken over")
        try:
            ex = cfg.execution
            self.executor = executor or make_executor(ex.executor, ex.workers, ex.max_retries, ex.ray_address)
        except BaseException:
            self.store.close()
            raise
        self.policies: dict[str, tuple[str, str]] = {}
        self.computed = self.cached = self.failed = 0
        self._usable: dict[str, bool] = {}  # mode -> some evaluation of this run came back ok or diverged

    # -------------------------------------------------------------------------------- policies
    def ensure_policies(self) -> None:
        """The design-conditioned policy of every task (trained once per study, or ``inner.pretrained``)."""
        inner = self.cfg.inner
        if inner.mode not in ("conditioned", "finetune"):
            return
        for t in self.cfg.tasks:
            if inner.pretrained == "shipped":  # the package's design-conditioned agent of the task (srl_gym.pretrained)
                from srl_gym import pretrained

                name = pretrained.agent_for(get_task(t.task).env_id, conditioned=True)
                self.policies[t.task] = ("shipped:" + name, file_sha256(pretrained.ROOT / name / pretrained.WEIGHTS))
                continue
            if inner.pretrained is not None:
                if len(self.cfg.tasks) > 1:
                    raise ConfigError("inner.pretrained names one run folder; it cannot serve several tasks")
                path = Path(inner.pretrained)
                if not (path / "model.zip").exists():
                    raise ConfigError(f"inner.pretrained = {str(path)!r} is not a run folder (no model.zip)")
                self.policies[t.task] = (str(path.resolve()), file_sha256(path / "model.zip"))
                continue
            ident = {"task": t.task, "algo": inner.algo, "seed": inner.train_seed,
                     "timesteps": inner.pretrain_timesteps, "n_envs": inner.n_envs}
            akey = "conditioned:" + hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:16]
            art = self.store.get_artifact(akey)
            path = self.out / "policies" / f"{t.task}_{inner.algo}_s{inner.train_seed}_{inner.pretrain_timesteps}"
            if art is not None and (Path(art["path"]) / "model.zip").exists() \
                    and file_sha256(Path(art["path"]) / "model.zip") == art["sha256"]:
                self.policies[t.task] = (art["path"], art["sha256"])
                continue
            if art is not None:
                raise StoreError(f"the design-conditioned policy of {t.task} in {art['path']} is missing or changed "
                                 f"(sha256 {art['sha256'][:12]}...); its stored evaluations depend on it. Restore it "
                                 f"or start a new study folder")
            self.log(f"pretraining the design-conditioned {inner.algo} policy for {t.task} "
                     f"({inner.pretrain_timesteps} steps) -> {path}")
            info = pretrain(t.task, path, inner.algo, inner.train_seed, inner.pretrain_timesteps, inner.n_envs,
                            inner.episodes)
            self.store.put_artifact(akey, "conditioned_policy", str(path.resolve()), info["model_hash"], info)
            self.policies[t.task] = (str(path.resolve()), info["model_hash"])

    # -------------------------------------------------------------------------------- evaluations
    def jobs(self, X: np.ndarray, mode: str) -> list[InnerJob]:
        inner = self.cfg.inner
        out = []
        for x in np.atleast_2d(X):
            for t in self.cfg.tasks:
                pol, h = self.policies.get(t.task, (None, None)) if mode in ("conditioned", "finetune") else (
                    None, None)
                out.append(InnerJob(task=t.task, score=t.score_name, mode=mode, x=tuple(float(v) for v in x),
                                    algo=inner.algo, train_seed=inner.train_seed, eval_seed=inner.eval_seed,
                                    episodes=inner.episodes, budget=tuple(sorted(inner.budget(mode).items())),
                                    policy=pol, policy_hash=h, out_dir=str((self.out / "runs").resolve()),
                                    n_envs=inner.n_envs))
        return out

    def note_other_revisions(self) -> None:
        """Say when the store holds this study's evaluations computed by another srl-gym code revision: a continued
        study replays and reuses them (their key holds the design, mode, seeds and budgets, not the code)."""
        now = package_versions()["srl-gym revision"]
        other = {k: c for k, c in code_revision_counts(self.store.inner_rows(self.cfg.study)).items() if k != now}
        if other:
            n = sum(other.values())
            self.log(f"note: this store holds {n} evaluation{'s' if n != 1 else ''} computed by other code revisions "
                     f"({', '.join(f'{k}: {c}' for k, c in sorted(other.items()))}; this is {now}); a continued "
                     f"study reuses them (their key holds the design, mode, seeds and budgets, not the code): run "
                     f"into a new --out to recompute them")

    def run_jobs(self, jobs: list[InnerJob], count: bool = True) -> dict[str, dict]:
        """Results by key: stored ones read back, the others computed (each stored as soon as it is done).
        ``count=False``: a look-up of results this run already counted (the shortlist's ranking)."""
        unique = {j.key: j for j in jobs}
        have = self.store.get_inner(unique)
        missing = [j for k, j in unique.items() if k not in have]
        # every requested evaluation is either computed now or read from the store (a design asked for twice in
        # one batch is computed once and read once), so computed + cached = the number of requests
        if count:
            self.cached += len(jobs) - len(missing)

        def on_result(i, res, attempts):
            job = missing[i]
            res = {**res, "key": job.key}
            res.setdefault("provenance", {})
            res["provenance"] = {**res["provenance"], "versions": package_versions()}
            self.store.put_inner(self.cfg.study, job.to_dict(), res, attempts)
            have[job.key] = res
            self.computed += 1
            if res["status"] != "ok":
                self.log(f"  {job.mode} {job.task} x={np.round(job.x, 3).tolist()}: {res['status']}: {res['reason']}")

        if missing:
            self.executor.map(self.job_fn, missing, on_result)
        if count:
            self.failed += sum(1 for j in jobs if have[j.key]["status"] != "ok")
        self._check_usable(jobs, have)
        return have

    def _check_usable(self, jobs: list[InnerJob], have: dict[str, dict]) -> None:
        """Stop the study when every evaluation of a mode failed so far (a broken setup, not a design's outcome):
        the failed rows are removed from the store so a rerun after the fix computes them again."""
        if not jobs:
            return
        mode = jobs[0].mode
        if self._usable.get(mode):
            return
        results = [have[j.key] for j in jobs]
        if any(r["status"] in ("ok", "diverged") for r in results):
            self._usable[mode] = True
            return
        removed = self.store.delete_failed_inner(self.cfg.study, mode)
        first = results[0].get("reason") or results[0]["status"]
        raise _StopStudy(StudyFailedError(
            f"every inner evaluation in mode {mode} failed ({len(results)} of {len(results)}; the first: {first}); "
            f"the study stops instead of optimising penalties. The {removed} failed results were removed from "
            f"{self.store.path} so a rerun after the fix computes them again"))

    def learned(self, X: np.ndarray, mode: str | None = None, count: bool = True) -> tuple[np.ndarray, list[str]]:
        """Weighted learned score per design (penalty for failed / diverged parts) and a status per design."""
        mode = mode or self.cfg.inner.mode
        X = np.atleast_2d(X)
        jobs = self.jobs(X, mode)
        res = self.run_jobs(jobs, count)
        n_t = len(self.cfg.tasks)
        scores, status = np.zeros(len(X)), []
        for d in range(len(X)):
            bad = []
            for j, t in zip(jobs[d * n_t : (d + 1) * n_t], self.cfg.tasks):
                r = res[j.key]
                ok = r["status"] == "ok" and r["score"] is not None
                scores[d] += t.weight * (float(r["score"]) if ok else t.penalty_value)
                if not ok:
                    bad.append(f"{t.task} {r['status']}: {r['reason']}")
            status.append("ok" if not bad else ("penalised: " + "; ".join(bad))[:500])
        return scores, status

    def static(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Phi (pop,) and the 11 sub-objectives (pop, 11) of Huo eq. (4), stored per design."""
        from design_loop.problems.srl_huo2025 import OBJECTIVE_NAMES

        X = np.atleast_2d(X)
        keys = [static_key(self.static_hash, x) for x in X]
        have = self.store.get_inner(keys)
        miss = [i for i, k in enumerate(keys) if k not in have]
        if miss:
            ev = self.problem.evaluate(X[miss])
            for n, i in enumerate(miss):
                res = {"key": keys[i], "status": "ok", "reason": "", "score": float(ev.phi[n]),
                       "metrics": {"phi": float(ev.phi[n]), "objectives": dict(zip(OBJECTIVE_NAMES, ev.F[n].tolist())),
                                   "braced_force_N": float(ev.braced_force[n])},
                       "provenance": {"static_config": str(self.static_path), "static_config_sha": self.static_hash}}
                job = {"task": f"static:{self.cfg.static}", "mode": "static", "x": X[i].tolist()}
                self.store.put_inner(self.cfg.study, job, res)
                have[keys[i]] = res
        phi = np.array([have[k]["score"] for k in keys])
        F = np.array([[have[k]["metrics"]["objectives"][n] for n in OBJECTIVE_NAMES] for k in keys])
        return phi, F

    def objective(self) -> Objective:
        kind = self.cfg.objective

        def fn(X):
            try:
                phi, F11 = self.static(X)
                if kind == "static":
                    self.learned(X)  # the comparison needs the learned score of every proposed design too
                    return phi, F11
                score, _ = self.learned(X)
            except StoreError as exc:  # the store failed, not the designs: stop, do not penalise them
                raise _StopStudy(exc) from exc
            if kind == "learned":
                return -score, None
            return -score, np.column_stack([phi, -score])

        n_obj = {"static": 11, "learned": 1, "both": 2}[kind]
        return Objective(f"bilevel_{kind}", 5, DESIGN_LB.copy(), DESIGN_UB.copy(), n_obj, fn)

    # -------------------------------------------------------------------------------- the study
    def run(self) -> StudyResult:
        cfg, o = self.cfg, self.cfg.optimizer
        t0 = time.perf_counter()
        try:
            objective = self.objective()
            run_cfg = run_config(objective, o.name, o.seed, o.pop, o.iterations, "", dict(o.params), loop_config(cfg))
            # the resume check reads only; the config is written once the store accepted it
            self.store.find_run(cfg.study, o.name, "", o.seed, run_cfg)
            _write_text_atomic(self.out / "config.yaml", yaml.safe_dump(cfg.as_dict(), sort_keys=False))
            self.note_other_revisions()
            self.ensure_policies()

            def on_iteration(it, n, replayed):
                self.log(f"iteration {it}/{o.iterations}: {n} designs proposed ({replayed} replayed from the store, "
                         f"{n - replayed} evaluated now); inner evaluations: {self.computed} computed + {self.cached} "
                         f"read from the store, {self.failed} failed or diverged")

            summ = run_stored(self.store, cfg.study, objective, o.name, o.seed, o.pop, o.iterations,
                              params=dict(o.params), config=loop_config(cfg), on_iteration=on_iteration)
            refs = np.array([SRLDesign.preset(n).to_vector() for n in cfg.reference_designs]).reshape(-1, 5)
            if len(refs):
                self.static(refs)
                self.learned(refs)
            if cfg.shortlist.top_k:
                self.shortlist(cfg.shortlist.top_k)
            n = len({tuple(r["x"]) for r in self.store.inner_rows(cfg.study) if r["mode"] == "static"})
        except BaseException as exc:
            self.executor.close(kill=True)  # Ctrl-C or an error: stop the workers now, do not wait for them
            self.close()
            if isinstance(exc, _StopStudy):
                raise exc.error from None
            raise
        self.close()
        return StudyResult(self.out, self.out / STORE_NAME, summ.x_best, summ.f_best, n, self.computed, self.cached,
                           self.failed, time.perf_counter() - t0, dict(self.policies), summ.n_evals,
                           summ.replayed_evals, len(refs))

    def close(self) -> None:
        """Stop the executor and close the store (releases the writer lock)."""
        self.executor.close()
        self.store.close()

    def shortlist(self, k: int) -> None:
        """Mode ``scratch`` for the ``k`` best designs (learned score of the main mode) the loop evaluated; the
        reference designs (scored after the loop, outside the optimiser's search) are not candidates."""
        refs = {tuple(SRLDesign.preset(n).to_vector()) for n in self.cfg.reference_designs}
        rows = [r for r in self.store.inner_rows(self.cfg.study)
                if r["mode"] == self.cfg.inner.mode and tuple(r["x"]) not in refs]
        X = np.unique(np.array([r["x"] for r in rows]).reshape(-1, 5), axis=0)
        if not len(X):
            return
        score, _ = self.learned(X, count=False)  # stored by the loop: a look-up, not new requests
        top = X[np.argsort(-score, kind="stable")[:k]]
        self.log(f"shortlist: training {len(top)} designs from scratch ({self.cfg.inner.scratch_timesteps} steps)")
        self.learned(top, "scratch")


def _write_text_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def parse_sets(items: list[str]) -> dict:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ConfigError(f"--set expects key=value (e.g. inner.mode=scripted), got {item!r}")
        k, v = item.split("=", 1)
        try:
            out[k.strip()] = yaml.safe_load(v)
        except yaml.YAMLError as exc:
            raise ConfigError(f"--set {item!r}: the value is not valid YAML ({exc})") from None
    return out


def cost_meaning(cfg: BilevelConfig) -> str:
    label = score_label(cfg.inner.mode)
    return {"learned": f"cost = -{label}", "static": "cost = Phi (Huo eq. 4)",
            "both": f"cost = -{label}; objective vector (Phi, -{label})"}[cfg.objective]


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(prog="python -m design_loop.run", description=__doc__.splitlines()[0])
    ap.add_argument("--config", required=True, help="study YAML (configs/design/bilevel_<task>.yaml) or its name")
    ap.add_argument("--out", default=None, help="study folder (default runs/<study>); rerun to resume")
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                    help="override config values, e.g. inner.mode=scripted optimizer.pop=4")
    args = ap.parse_args(argv)
    where = {"store": None}

    def body() -> int:
        cfg = BilevelConfig.load(args.config, parse_sets(args.set))
        out = Path(args.out or f"runs/{cfg.study}")
        where["store"] = out / STORE_NAME
        res = BilevelStudy(cfg, out).run()
        label = score_label(cfg.inner.mode)
        modes = cfg.inner.mode + (" + scratch (shortlist)" if cfg.shortlist.top_k else "")
        print(f"study {cfg.study}: {res.n_designs} distinct designs; the optimiser proposed {res.proposed} "
              f"({res.replayed} replayed from the store, {res.proposed - res.replayed} evaluated now), plus "
              f"{res.references} reference designs")
        print(f"inner evaluations ({modes}): {res.computed + res.cached} = {res.computed} computed + {res.cached} "
              f"read from the store; {res.failed} of them failed or diverged (penalised); {res.wall_time_s:.0f} s")
        print(f"best design (objective {cfg.objective}; {cost_meaning(cfg)}, lower is better): "
              f"{np.round(res.x_best, 3).tolist()}, cost {res.f_best:.4g}"
              + (f" ({label} {-res.f_best:.4g})" if cfg.objective != "static" else ""))
        print(f"store: {res.store_path}\nreport: python -m design_loop.report {res.store_path}")
        return 0

    def interrupted() -> str:
        return (f"interrupted: the study stopped; what was computed is in {where['store']}; rerun the same command "
                f"to resume") if where["store"] else "interrupted"

    return run_main(body, args.debug, interrupted)


if __name__ == "__main__":
    raise SystemExit(main())
