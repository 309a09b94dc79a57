"""Study store: transactional rows, clear errors on foreign files, resume after SIGKILL."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from design_loop.problems.objectives import sphere
from design_loop.store import StoreError, StudyStore
from design_loop.study import run_stored

ROOT = Path(__file__).resolve().parents[2]


def test_run_rows_and_readback(tmp_path):
    obj = sphere(3)
    with StudyStore(tmp_path / "s.sqlite") as st:
        a = run_stored(st, "t", obj, "mscfa", 0, pop=8, iterations=5)
        assert st.count("evaluations") == a.n_evals == 40 and st.count("iterations") == 5
        b = run_stored(st, "t", obj, "mscfa", 0, pop=8, iterations=5)  # finished run: read back, no new rows
        assert b.new_evals == 0 and b.replayed_evals == 40 and b.history == a.history
        assert st.count("evaluations") == 40
        runs = st.runs("t")
        assert runs[0]["status"] == "complete" and "numpy" in json.loads(runs[0]["versions"])
        with pytest.raises(StoreError, match="different configuration"):
            run_stored(st, "t", obj, "mscfa", 0, pop=9, iterations=5)


def test_foreign_and_corrupt_files_are_left_untouched(tmp_path):
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"not a database at all" * 10)
    before = junk.read_bytes()
    with pytest.raises(StoreError, match="not an SQLite file"):
        StudyStore(junk)
    assert junk.read_bytes() == before
    other = tmp_path / "other.sqlite"
    con = sqlite3.connect(other)
    con.execute("CREATE TABLE people (name TEXT)")
    con.commit()
    con.close()
    before = other.read_bytes()
    with pytest.raises(StoreError, match="not an srl-gym study store"):
        StudyStore(other)
    assert other.read_bytes() == before
    with pytest.raises(StoreError, match="does not exist"):
        StudyStore(tmp_path / "missing.sqlite", create=False)


def _compare_cmd(cfg: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "design_loop.compare", "--config", str(cfg), "--out", str(out), "--no-progress"]


def _rows(path: Path):
    con = sqlite3.connect(path)
    ev = con.execute("SELECT r.algorithm, r.seed, e.eval_index, e.x, e.cost FROM evaluations e "
                     "JOIN runs r USING (run_id) ORDER BY r.algorithm, r.seed, e.eval_index").fetchall()
    it = con.execute("SELECT r.algorithm, r.seed, i.iteration, i.best_cost, i.best_x FROM iterations i "
                     "JOIN runs r USING (run_id) ORDER BY r.algorithm, r.seed, i.iteration").fetchall()
    con.close()
    return ev, it


def test_sigkill_then_resume_gives_the_uninterrupted_result(tmp_path):
    cfg = tmp_path / "study.yaml"
    cfg.write_text(
        "study: resume_test\nproblem: sphere\nproblem_args: {n_var: 3, delay_s: 0.02}\n"
        "algorithms: [mscfa, scahho]\npop: 10\niterations: 25\nseeds: 2\nworkers: 1\ntable: huo\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    ref = tmp_path / "ref"
    subprocess.run(_compare_cmd(cfg, ref), check=True, env=env, cwd=ROOT, capture_output=True, timeout=600)
    out = tmp_path / "killed"
    proc = subprocess.Popen(_compare_cmd(cfg, out), env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    store = out / "study.sqlite"
    deadline = time.time() + 120
    n = 0
    while time.time() < deadline:
        time.sleep(0.2)
        if store.exists():
            try:
                con = sqlite3.connect(store, timeout=1)
                n = con.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
                con.close()
            except sqlite3.Error:
                continue
            if n > 150:
                break
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    ev_ref, it_ref = _rows(ref / "study.sqlite")
    assert 150 < n < len(ev_ref), "the study must be killed part-way"
    subprocess.run(_compare_cmd(cfg, out), check=True, env=env, cwd=ROOT, capture_output=True, timeout=600)
    ev, it = _rows(store)
    assert ev == ev_ref  # every evaluation once, identical x (float64 bytes) and cost, in order
    assert it == it_ref
    a = json.loads((ref / "results.json").read_text())
    b = json.loads((out / "results.json").read_text())
    for ra, rb in zip(a, b):
        assert ra["best_cost_mean"] == rb["best_cost_mean"] and ra["best_solution"] == rb["best_solution"]


def test_compare_cli_writes_tables(tmp_path):
    from design_loop import compare

    out = tmp_path / "liu"
    assert compare.main(["--config", "liu2024_tables", "--seeds", "2", "--iterations", "15", "--pop", "12",
                         "--algorithms", "scahho", "pso", "--workers", "1", "--out", str(out), "--no-progress"]) == 0
    recs = json.loads((out / "results.json").read_text())
    assert len(recs) == 3 * 2  # weight ratios x algorithms
    keys = {"algorithm", "best_cost_mean", "best_cost_std", "best_solution", "conv_iter", "time_per_iter_s",
            "S_A1", "S_A2", "S_A3", "workspace_area", "satisfies_length_constraint"}
    assert keys <= set(recs[0])
    assert (out / "convergence.png").stat().st_size > 10_000 and "Liu Tables" in (out / "results.md").read_text()
    assert compare.main(["--config", "liu2024_tables", "--algorithms", "scahho", "psoo", "--out", str(out)]) == 2
