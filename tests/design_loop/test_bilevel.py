"""Bi-level design loop (issue #9): smoke studies end to end, resume, failures, report, evaluate equality."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np
import pytest
import yaml

from design_loop.bilevel_config import BilevelConfig
from design_loop.inner import InnerJob, design_string, run_inner_job
from design_loop.report import collect
from design_loop.run import BilevelStudy
from design_loop.store import StudyStore
from srl_gym.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent


def smoke_config(tmp: Path, mode: str, executor: str = "process", **inner) -> Path:
    """pop 4, 2 iterations on SitToStand (EMG-proxy reduction), a 2,100-step pre-training budget."""
    cfg = {"study": f"smoke_{mode}", "tasks": [{"task": "sit_to_stand", "score": "emg_reduction_pct"}],
           "objective": "learned", "optimizer": {"name": "mscfa", "pop": 4, "iterations": 2, "seed": 0},
           "inner": {"mode": mode, "episodes": 3, "pretrain_timesteps": 2100, "n_envs": 2, **inner},
           "execution": {"executor": executor, "workers": 2}}
    path = tmp / f"{mode}_{executor}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def results(store_path: Path) -> dict:
    """key -> (status, score, returns) of every inner evaluation in a store."""
    with StudyStore(store_path, readonly=True) as s:
        return {r["key"]: (r["status"], r["score"], r["metrics"].get("returns")) for r in s.inner_rows()}


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    """The two smoke studies of the issue (mode conditioned and mode scripted) on a 2-worker process pool."""
    tmp = tmp_path_factory.mktemp("bilevel")
    out = {}
    for mode in ("conditioned", "scripted"):
        path = smoke_config(tmp, mode)
        res = BilevelStudy(BilevelConfig.load(path), tmp / mode, log=lambda *_: None).run()
        out[mode] = (path, res)
    return out


@pytest.mark.parametrize("mode", ["conditioned", "scripted"])
def test_smoke_study_runs_end_to_end_and_the_report_prints_correlations(studies, mode, capsys):
    path, res = studies[mode]
    with StudyStore(res.store_path, create=False) as s:
        rows = s.inner_rows()
        evals = s.count("evaluations")
    inner = [r for r in rows if r["mode"] == mode]
    static = [r for r in rows if r["mode"] == "static"]
    assert evals >= 8 and res.failed == 0
    assert {tuple(r["x"]) for r in inner} == {tuple(r["x"]) for r in static}  # every design has both scores
    assert all(r["status"] == "ok" and np.isfinite(r["score"]) for r in inner)
    assert len({r["score"] for r in inner}) > 1  # the score discriminates designs
    assert all(r["provenance"]["versions"]["mujoco"] for r in inner)
    if mode == "conditioned":
        assert all(len(r["provenance"]["model_hash"]) == 64 and Path(r["provenance"]["policy_path"]).exists()
                   for r in inner)
    from design_loop.report import main

    assert main([str(res.store_path), "--bootstrap", "200"]) == 0
    md = capsys.readouterr().out
    assert "| Phi | " in md and "Spearman" in md and "Kendall" in md and "huo2025_optimal" in md
    rep = json.loads((res.store_path.parent / "report" / "report.json").read_text())
    rho = rep["analysis"]["correlations"]["Phi"]["spearman"]
    assert -1.0 <= rho["value"] <= 1.0 and rho["ci_low"] <= rho["ci_high"]
    for png in ("scatter.png", "pareto.png"):
        assert (res.store_path.parent / "report" / png).stat().st_size > 10_000


def test_rerun_of_a_finished_study_recomputes_nothing(studies, tmp_path):
    path, res = studies["scripted"]
    before = results(res.store_path)
    again = BilevelStudy(BilevelConfig.load(path), res.out, log=lambda *_: None).run()
    assert again.computed == 0 and results(res.store_path) == before
    np.testing.assert_array_equal(again.x_best, res.x_best)


def test_results_of_another_code_revision_are_reused_and_said_so(studies, tmp_path):
    """Every stored evaluation records the srl-gym code revision; a study continued after a code change reuses its
    stored results (their key does not hold the code), and both the run's log and the report say so."""
    import shutil
    import sqlite3

    from design_loop.report import analyse
    from srl_gym.runs import code_revision

    path, res = studies["scripted"]
    with StudyStore(res.store_path, create=False) as s:
        revs = {r["provenance"]["versions"]["srl-gym revision"] for r in s.inner_rows() if r["mode"] == "scripted"}
    assert revs == {code_revision()}
    out = tmp_path / "copy"
    shutil.copytree(res.out, out)
    con = sqlite3.connect(out / "study.sqlite")
    key, prov = con.execute("SELECT key, provenance FROM inner_evals WHERE mode = 'scripted' LIMIT 1").fetchone()
    prov = json.loads(prov)
    prov["versions"]["srl-gym revision"] = "0123456789ab"
    con.execute("UPDATE inner_evals SET provenance = ? WHERE key = ?", (json.dumps(prov), key))
    con.commit()
    con.close()
    lines: list[str] = []
    again = BilevelStudy(BilevelConfig.load(path), out, log=lambda *a: lines.append(" ".join(map(str, a)))).run()
    assert again.computed == 0
    assert sum("1 evaluation computed by other code revisions (0123456789ab: 1;" in x for x in lines) == 1, lines
    with StudyStore(out / "study.sqlite", create=False) as s:
        warnings = analyse(collect(s))["warnings"]
    assert any("computed by 2 code revisions" in w and "0123456789ab: 1" in w for w in warnings), warnings


def test_mode_conditioned_equals_srl_gym_evaluate_of_the_saved_policy(studies):
    _, res = studies["conditioned"]
    with StudyStore(res.store_path, create=False) as s:
        row = [r for r in s.inner_rows() if r["mode"] == "conditioned"][-1]  # evaluated after other designs
    cmd = [sys.executable, "-m", "srl_gym.evaluate", row["provenance"]["policy_path"], "--design",
           design_string(row["x"]), "--episodes", "3", "--seed", "1000000", "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=ROOT, timeout=300,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    cli = json.loads(out.stdout)
    assert cli["design"] == list(row["x"])
    assert cli["returns"] == row["metrics"]["returns"]
    assert cli["emg_change_pct"] == row["metrics"]["emg_change_pct"]
    assert -np.mean([v for k, v in cli["emg_change_pct"].items() if k.startswith("vastus")]) == row["score"]


def test_killed_study_resumes_without_duplicate_or_lost_evaluations(studies, tmp_path):
    path, ref = studies["scripted"]
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "design_loop.run", "--config", str(path), "--out", str(out)],
                            cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    db = out / "study.sqlite"
    deadline = time.time() + 240
    n_before = 0
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.3)
        if db.exists():
            with StudyStore(db, readonly=True) as s:
                n_before = sum(r["mode"] == "scripted" for r in s.inner_rows())
            if n_before >= 3:
                break
    assert proc.poll() is None, "the study finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    with StudyStore(db, create=False) as s:
        n_before = sum(r["mode"] == "scripted" for r in s.inner_rows())  # what the killed run stored
    resumed = BilevelStudy(BilevelConfig.load(path), out, log=lambda *_: None).run()
    got, want = results(db), results(ref.store_path)
    assert got == want  # the same evaluations, the same numbers, each once (the key is the primary key)
    n_inner = sum(1 for v in want.values() if v[2] is not None)
    assert resumed.computed == n_inner - n_before  # nothing stored was recomputed
    with StudyStore(db, create=False) as a, StudyStore(ref.store_path, create=False) as b:
        ea, eb = a.stored_evaluations(1), b.stored_evaluations(1)
    assert [e.x.tolist() for e in ea] == [e.x.tolist() for e in eb] and [e.cost for e in ea] == [e.cost for e in eb]
    np.testing.assert_array_equal(resumed.x_best, ref.x_best)


def test_failed_trainings_are_stored_with_reason_and_penalised(tmp_path):
    sys.path.insert(0, str(HERE))
    from bilevel_faults import fail_small_l1

    path = smoke_config(tmp_path, "scripted", executor="serial")
    res = BilevelStudy(BilevelConfig.load(path), tmp_path / "fail", job_fn=fail_small_l1, log=lambda *_: None).run()
    with StudyStore(res.store_path, create=False) as s:
        rows = [r for r in s.inner_rows() if r["mode"] == "scripted"]
    failed = [r for r in rows if r["x"][0] < 0.3]
    assert failed and all(r["status"] == "failed" and "injected" in r["reason"] for r in failed)
    assert all(r["status"] == "ok" for r in rows if r["x"][0] >= 0.3)
    data = collect(StudyStore(res.store_path, create=False))
    for d in data["designs"]:
        if d["x"][0] < 0.3:
            assert d["learned"] == 0.0 and d["status"].startswith("failed")  # the score's penalty


def test_a_worker_killed_mid_task_is_retried_on_the_process_pool(tmp_path):
    sys.path.insert(0, str(HERE))
    from bilevel_faults import kill_once

    from design_loop.executor import ProcessExecutor

    jobs = [InnerJob("sit_to_stand", "emg_reduction_pct", "scripted", x, "ppo", 0, 1_000_000, 1, ())
            for x in [(0.1, 0.4, 0.29, 0.21, 0.19), (0.25, 0.25, 0.25, 0.25, 0.0), (0.3, 0.3, 0.3, 0.3, 0.1)]]
    got = {}
    ex = ProcessExecutor(2, max_retries=2)
    try:
        ex.map(partial(kill_once, marker=str(tmp_path / "killed")), jobs, lambda i, r, a: got.setdefault(i, (r, a)))
    finally:
        ex.close()
    assert (tmp_path / "killed").exists()
    assert sorted(got) == [0, 1, 2] and all(r["status"] == "ok" for r, _ in got.values())
    assert max(a for _, a in got.values()) == 2  # at least one job ran twice
    assert [got[i][0]["score"] for i in range(3)] == [run_inner_job(j)["score"] for j in jobs]


def test_gait_task_scores_the_scripted_replay_like_srl_gym_evaluate():
    from srl_gym.evaluate import evaluate_controller

    x = (0.1, 0.4, 0.29, 0.21, 0.19)
    res = run_inner_job(InnerJob("gait", "calf_emg_reduction_pct", "scripted", x, "ppo", 0, 1_000_000, 1, ()))
    assert res["status"] == "ok", res["reason"]
    rep = evaluate_controller("srl_gym/GaitFollow-v0", 1, "0.1,0.4,0.29,0.21,0.19", seed=1_000_000)
    calf = [v for k, v in rep["emg_change_pct"].items() if k.startswith(("soleus", "medial_gastrocnemius"))]
    assert res["score"] == pytest.approx(-np.mean(calf)) and res["score"] > 5.0  # the replay SRL helps the calves


def test_inner_job_failure_comes_back_with_its_reason():
    job = InnerJob("sit_to_stand", "emg_reduction_pct", "conditioned", (0.1, 0.4, 0.29, 0.21, 0.19), "ppo", 0, 0, 1,
                   (("pretrain_timesteps", 10),), policy="/nonexistent/run")
    res = run_inner_job(job)
    assert res["status"] == "failed" and "/nonexistent/run" in res["reason"] and res["score"] is None


def test_key_identifies_design_mode_seed_and_budget():
    base = dict(task="grasp_reach", score="success_rate", mode="conditioned", x=(0.1, 0.4, 0.29, 0.21, 0.19),
                algo="ppo", train_seed=0, eval_seed=5, episodes=3, budget=(("pretrain_timesteps", 100),),
                policy_hash="ab")
    k = InnerJob(**base).key
    assert InnerJob(**base).key == k
    for change in ({"x": (0.1, 0.4, 0.29, 0.21, 0.19 + 1e-15)}, {"mode": "finetune"}, {"eval_seed": 6},
                   {"budget": (("pretrain_timesteps", 101),)}, {"policy_hash": "cd"}, {"episodes": 4}):
        assert InnerJob(**{**base, **change}).key != k, change


@pytest.mark.parametrize("override, words", [
    ({"inner": {"mode": "learned"}}, ["inner.mode", "'learned'", "conditioned"]),
    ({"inner": {"episodes": 0}}, ["inner.episodes", "0", ">= 1"]),
    ({"inner": {"pretrain_timesteps": "1e5"}}, ["pretrain_timesteps", "1.0e5"]),
    ({"optimizer": {"name": "mscfa2"}}, ["optimizer.name", "'mscfa2'"]),
    ({"optimizer": {"name": "hho"}, "objective": "both"}, ["both", "nsga2", "'hho'"]),
    ({"execution": {"executor": "dask"}}, ["execution.executor", "'dask'", "ray"]),
    ({"execution": {"workers": 0}}, ["execution.workers", ">= 1"]),
    ({"tasks": [{"task": "gaits"}]}, ["'gaits'", "did you mean 'gait'", "grasp_reach"]),
    ({"tasks": [{"task": "grasp_reach", "score": "return_mean"}]}, ["return_mean", "penalty"]),
    ({"inner": {"episode": 3}}, ["episode", "did you mean 'episodes'"]),
])
def test_bad_config_values_are_named_with_the_allowed_range(tmp_path, override, words):
    data = yaml.safe_load(smoke_config(tmp_path, "scripted").read_text())
    for k, v in override.items():
        data[k] = {**data[k], **v} if isinstance(v, dict) and isinstance(data.get(k), dict) else v
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as err:
        BilevelConfig.load(path)
    for w in words:
        assert w in str(err.value), (w, str(err.value))
    assert not (tmp_path / "smoke_scripted").exists()  # nothing was created


def test_shipped_study_configs_load():
    for name in ("bilevel_grasp_reach", "bilevel_sit_to_stand", "bilevel_gait"):
        cfg = BilevelConfig.load(name)
        assert cfg.inner.mode == "conditioned" and cfg.optimizer.name == "mscfa"


@pytest.mark.parametrize("mode", ["finetune", "scratch"])
def test_finetune_and_scratch_train_save_and_evaluate_like_srl_gym_evaluate(studies, tmp_path, mode):
    from srl_gym.evaluate import evaluate_run

    _, res = studies["conditioned"]
    policy, h = res.policies["sit_to_stand"]
    budget = {"finetune": (("finetune_timesteps", 256), ("pretrain_timesteps", 2100)),
              "scratch": (("scratch_timesteps", 256),)}[mode]
    x = (0.2, 0.35, 0.3, 0.25, 0.1)
    job = InnerJob("sit_to_stand", "emg_reduction_pct", mode, x, "ppo", 0, 1_000_000, 2, budget, policy, h,
                   str(tmp_path), n_envs=2)
    out = run_inner_job(job)
    assert out["status"] == "ok", out["reason"]
    run = Path(out["provenance"]["policy_path"])
    assert (run / "model.zip").exists() and len(out["provenance"]["model_hash"]) == 64
    if mode == "finetune":
        assert out["provenance"]["pretrained_hash"] == h and out["provenance"]["model_hash"] != h
    cli = evaluate_run(run, episodes=2, design=design_string(x), seed=1_000_000)
    assert cli["design"] == list(x) and cli["returns"] == out["metrics"]["returns"]
    assert run_inner_job(job)["metrics"]["returns"] == out["metrics"]["returns"]  # same seed, same training


def test_shortlist_trains_the_top_k_designs_from_scratch(studies, tmp_path):
    path, ref = studies["scripted"]
    data = yaml.safe_load(path.read_text())
    data["shortlist"] = {"top_k": 2}
    data["inner"]["scratch_timesteps"] = 256
    p = tmp_path / "short.yaml"
    p.write_text(yaml.safe_dump(data))
    import shutil

    shutil.copytree(ref.out, tmp_path / "s", ignore=shutil.ignore_patterns("report"))
    res = BilevelStudy(BilevelConfig.load(p), tmp_path / "s", log=lambda *_: None).run()
    assert res.computed == 2  # the loop and the references were read back; only the two scratch trainings ran
    d = collect(StudyStore(res.store_path, create=False))
    top = sorted(d["designs"], key=lambda r: -r["learned"])[:2]
    assert all(r["scratch"] is not None for r in top)
    assert sum(r["scratch"] is not None for r in d["designs"]) == 2


def test_stores_written_before_the_inner_tables_open_and_gain_them(tmp_path):
    path = tmp_path / "old.sqlite"
    with StudyStore(path) as s:
        s.conn.execute("DROP TABLE inner_evals")
        s.conn.execute("DROP TABLE artifacts")
    with StudyStore(path, create=False) as s:
        assert s.count("inner_evals") == 0 and s.count("artifacts") == 0


def test_integer_budgets_accept_yaml_floats_with_a_dot(tmp_path):
    data = yaml.safe_load(smoke_config(tmp_path, "scripted").read_text())
    data["inner"]["pretrain_timesteps"] = 2.0e5
    p = tmp_path / "f.yaml"
    p.write_text(yaml.safe_dump(data))
    assert BilevelConfig.load(p).inner.pretrain_timesteps == 200_000
    data["inner"]["pretrain_timesteps"] = 2.5
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="pretrain_timesteps: expected an integer, got float 2.5"):
        BilevelConfig.load(p)


@pytest.mark.parametrize("objective, optimizer", [("static", "mscfa"), ("both", "nsga2")])
def test_static_and_both_objectives_tell_the_optimiser_phi_and_the_score(tmp_path, objective, optimizer):
    data = yaml.safe_load(smoke_config(tmp_path, "scripted", executor="serial").read_text())
    data.update(objective=objective, optimizer={"name": optimizer, "pop": 4, "iterations": 1, "seed": 0},
                reference_designs=[])
    p = tmp_path / "obj.yaml"
    p.write_text(yaml.safe_dump(data))
    res = BilevelStudy(BilevelConfig.load(p), tmp_path / objective, log=lambda *_: None).run()
    with StudyStore(res.store_path, create=False) as s:
        evals = s.stored_evaluations(1)
        rows = s.inner_rows()
    static = {tuple(r["x"].tolist()): r["score"] for r in rows if r["mode"] == "static"}
    learned = {tuple(r["x"].tolist()): r["score"] for r in rows if r["mode"] == "scripted"}
    assert len(evals) >= 4 and set(static) == set(learned)
    for e in evals:
        x = tuple(e.x.tolist())
        if objective == "static":
            assert e.cost == static[x] and len(e.objectives) == 11
        else:
            np.testing.assert_array_equal(e.objectives, [static[x], -learned[x]])
    data = collect(StudyStore(res.store_path, create=False))
    from design_loop.report import analyse

    front = analyse(data, n_boot=50)["pareto_front"]
    pts = [(d["phi"], -d["learned"]) for d in data["designs"]]
    for d in front:  # nothing evaluated dominates a point of the front
        f = (d["phi"], -d["learned"])
        assert not any(p[0] <= f[0] and p[1] <= f[1] and p != f for p in pts)


def test_cli_errors_name_the_problem_and_create_nothing(tmp_path, capsys):
    from design_loop.report import main as report_main
    from design_loop.run import main as run_main

    path = smoke_config(tmp_path, "scripted")
    assert run_main(["--config", str(path), "--out", str(tmp_path / "o"), "--set", "inner.mode=bogus"]) == 2
    assert "inner.mode" in capsys.readouterr().err and not (tmp_path / "o").exists()
    assert report_main([str(tmp_path / "missing.sqlite")]) == 2
    assert "does not exist" in capsys.readouterr().err
    with StudyStore(tmp_path / "empty.sqlite"):
        pass
    assert report_main([str(tmp_path / "empty.sqlite")]) == 2
    assert "holds no study" in capsys.readouterr().err
