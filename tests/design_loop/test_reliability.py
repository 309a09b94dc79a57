"""Issue 19 (design loop) and issue 20 item 6: nothing lost, nothing run that the user did not ask for.

Every test reproduces a failure seen on main: a refused resume that had overwritten config.yaml, ``--seeds 0``
starting the full study, workers outliving a SIGKILLed parent (and writing after it), two writers on one store,
an ignored integrity check, read-only stores, a study whose every evaluation failed finishing "successfully",
Ray's attempts, tracebacks instead of one-line errors, and report statistics outside their own CIs.
"""

from __future__ import annotations

import ctypes
import json
import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from design_loop.bilevel_config import BilevelConfig
from design_loop.cli import run_main
from design_loop.rank_stats import nearly_constant, rank_correlation, ties, top_k_chance
from design_loop.run import BilevelStudy, StudyFailedError
from design_loop.store import StoreError, StoreLockedError, StudyStore
from srl_gym.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
PY = sys.executable
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc and prctl")


def tiny_config(tmp: Path, **over) -> Path:
    """MSCFA pop 4 x 1 iteration, scripted SitToStand, 1 episode, serial: ~3 s."""
    cfg = {"study": "rel", "tasks": [{"task": "sit_to_stand", "score": "emg_reduction_pct"}], "objective": "learned",
           "optimizer": {"name": "mscfa", "pop": 4, "iterations": 1, "seed": 0},
           "inner": {"mode": "scripted", "episodes": 1}, "execution": {"executor": "serial"},
           "reference_designs": ["huo2025_optimal"]}
    for k, v in over.items():
        cfg[k] = {**cfg[k], **v} if isinstance(v, dict) and isinstance(cfg.get(k), dict) else v
    path = tmp / f"tiny_{abs(hash(json.dumps(over, sort_keys=True)))}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def rows(db: Path) -> tuple:
    """Everything a study stored (read-only, beside any writer)."""
    with StudyStore(db, readonly=True) as s:
        inner = sorted((r["key"], r["status"], r["score"]) for r in s.inner_rows())
        ev = [(e.x.tolist(), e.cost) for e in s.stored_evaluations(1)] if s.runs() else []
        return inner, ev, [r["config"] for r in s.runs()]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rel")
    path = tiny_config(tmp)
    res = BilevelStudy(BilevelConfig.load(path), tmp / "study", log=lambda *_: None).run()
    return path, res


def copy_study(finished, dst: Path) -> Path:
    shutil.copytree(finished[1].out, dst, ignore=shutil.ignore_patterns("report"))
    return dst / "study.sqlite"


def one_line_error(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


# ------------------------------------------------------------------------------------------ item 2
def test_a_refused_resume_writes_nothing_not_even_config_yaml(finished, tmp_path, capsys):
    from design_loop.run import main

    db = copy_study(finished, tmp_path / "s")
    cfg_before, rows_before = (tmp_path / "s" / "config.yaml").read_bytes(), rows(db)
    rc = main(["--config", str(finished[0]), "--out", str(tmp_path / "s"), "--set", "optimizer.pop=5"])
    line = one_line_error(capsys.readouterr().err)
    assert rc == 2 and "different configuration" in line and "optimizer" in line and "nothing was written" in line
    assert (tmp_path / "s" / "config.yaml").read_bytes() == cfg_before and rows(db) == rows_before
    assert not (tmp_path / "s" / "policies").exists()


def test_config_yaml_is_written_once_the_resume_is_accepted(finished, tmp_path):
    copy_study(finished, tmp_path / "s")
    (tmp_path / "s" / "config.yaml").unlink()
    data = yaml.safe_load(finished[0].read_text())
    data["execution"]["workers"] = 3  # execution settings may change between resumes
    p = tmp_path / "w.yaml"
    p.write_text(yaml.safe_dump(data))
    res = BilevelStudy(BilevelConfig.load(p), tmp_path / "s", log=lambda *_: None).run()
    assert res.computed == 0
    assert yaml.safe_load((tmp_path / "s" / "config.yaml").read_text())["execution"]["workers"] == 3


# ------------------------------------------------------------------------------------------ item 3
@pytest.mark.parametrize("flag", ["--seeds", "--pop", "--workers", "--iterations"])
def test_compare_zero_is_a_value_not_not_given(tmp_path, capsys, flag):
    from design_loop.compare import main

    t0 = time.perf_counter()
    rc = main(["--config", "huo2025_table1", flag, "0", "--out", str(tmp_path / "c"), "--no-progress"])
    line = one_line_error(capsys.readouterr().err)
    assert rc == 2 and f"{flag} = 0 must be >= 1" in line
    assert not (tmp_path / "c").exists() and time.perf_counter() - t0 < 10  # nothing started


# ------------------------------------------------------------------------------------------ item 4
def _session(sid: int) -> list[int]:
    """Live processes of session ``sid`` (the study started with start_new_session: all its descendants)."""
    out = []
    for d in Path("/proc").glob("[0-9]*"):
        try:
            st = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(st[3]) == sid and st[0] != "Z":
            out.append(int(d.name))
    return out


def _wait(cond, timeout: float, step: float = 0.1) -> bool:
    end = time.time() + timeout
    while time.time() < end:
        if cond():
            return True
        time.sleep(step)
    return cond()


def _count(db: Path, table: str, where: str = "") -> int:
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1)
        try:
            return con.execute(f"SELECT COUNT(*) FROM {table} {where}").fetchone()[0]
        finally:
            con.close()
    except sqlite3.Error:
        return 0


def _compare_config(tmp: Path, workers: int = 2, iterations: int = 150, seeds: int = 2) -> Path:
    cfg = tmp / "cmp.yaml"
    cfg.write_text("study: rel_compare\nproblem: sphere\nproblem_args: {n_var: 3, delay_s: 0.02}\n"
                   f"algorithms: [mscfa, scahho]\npop: 10\niterations: {iterations}\nseeds: {seeds}\n"
                   f"workers: {workers}\ntable: huo\n")
    return cfg


@linux_only
@pytest.mark.parametrize("kind", ["run", "compare"])
def test_sigkill_of_the_parent_leaves_no_process_and_no_later_write(tmp_path, kind):
    if kind == "run":  # spawn pool of 2 workers + the resource tracker
        cfg = tiny_config(tmp_path, optimizer={"iterations": 30}, execution={"executor": "process", "workers": 2})
        cmd, table, n_procs = [PY, "-m", "design_loop.run", "--config", str(cfg)], "inner_evals", 4
    else:  # fork pool of 2 workers writing rounds to the store themselves
        cmd, table, n_procs = [PY, "-m", "design_loop.compare", "--config", str(_compare_config(tmp_path)),
                               "--no-progress"], "evaluations", 3
    out = tmp_path / "out"
    proc = subprocess.Popen([*cmd, "--out", str(out)], cwd=ROOT, env=ENV, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        db = out / "study.sqlite"
        assert _wait(lambda: len(_session(proc.pid)) >= n_procs and _count(db, table) > 0, 120), "never started"
        os.kill(proc.pid, signal.SIGKILL)  # the parent only, as the OOM killer or `kill -9 PID` would
        proc.wait()
        assert _wait(lambda: not _session(proc.pid), 5), f"left running: {_session(proc.pid)}"
        n = _count(db, table)
        time.sleep(1.0)
        assert _count(db, table) == n  # nothing writes after the parent died
    finally:
        for pid in _session(proc.pid):
            os.kill(pid, signal.SIGKILL)


_FORKED_WORKER = """
import os, sys, time
from design_loop.store import StoreError, StudyStore
holder = StudyStore(sys.argv[1])
parent = os.getpid()
if os.fork() == 0:  # a worker without die_with_parent: only the store's own check stands between it and a write
    w = StudyStore(sys.argv[1], worker_of=parent)
    w.put_artifact("before", "k", "p", "h", {})
    print("ready", flush=True)
    while os.getppid() == parent:
        time.sleep(0.02)
    try:
        w.put_artifact("after", "k", "p", "h", {})
        print("WROTE", flush=True)
    except StoreError as exc:
        print("REFUSED", exc, flush=True)
    os._exit(0)
time.sleep(120)
"""


@linux_only
def test_a_worker_never_writes_once_the_lock_holder_is_gone(tmp_path):
    db = tmp_path / "s.sqlite"
    proc = subprocess.Popen([PY, "-c", _FORKED_WORKER, str(db)], cwd=ROOT, env=ENV, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        line = proc.stdout.readline()
    finally:
        proc.kill()
    assert line.startswith("REFUSED") and f"(pid {proc.pid}) is gone" in line and "without writing" in line, line
    with StudyStore(db, readonly=True) as r:
        assert r.get_artifact("before") is not None and r.get_artifact("after") is None
    with pytest.raises(StoreError, match=f"not held by pid {os.getpid()}"):  # a worker of a non-holder cannot open
        StudyStore(db, worker_of=os.getpid())


# ------------------------------------------------------------------------------------------ item 5
def _hold_lock(db: Path) -> subprocess.Popen:
    code = ("import sys, time; from design_loop.store import StudyStore; s = StudyStore(sys.argv[1]); "
            "print('ready', flush=True); time.sleep(120)")
    proc = subprocess.Popen([PY, "-c", code, str(db)], cwd=ROOT, env=ENV, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    return proc


def test_a_second_writer_is_refused_with_the_holders_pid_and_host_and_a_stale_lock_is_taken_over(tmp_path, capsys):
    db = tmp_path / "out" / "study.sqlite"
    holder = _hold_lock(db)
    try:
        with pytest.raises(StoreLockedError) as err:
            StudyStore(db)
        msg = str(err.value)
        assert f"pid {holder.pid} on {socket.gethostname()}" in msg and "in use by another writer" in msg
        with StudyStore(db, readonly=True) as r:  # readers are not blocked
            assert r.count("runs") == 0
        from design_loop.compare import main

        rc = main(["--config", str(_compare_config(tmp_path)), "--out", str(tmp_path / "out"), "--no-progress"])
        line = one_line_error(capsys.readouterr().err)
        assert rc == 1 and f"pid {holder.pid}" in line
        assert _count(db, "evaluations") == 0  # the refused writer computed and wrote nothing
    finally:
        holder.kill()
        holder.wait()
    assert Path(str(db) + ".lock").exists()  # killed: its lock file stays, but the kernel released the lock
    with StudyStore(db) as s:
        assert s.stale_lock["pid"] == holder.pid
    assert not Path(str(db) + ".lock").exists()  # a clean close removes it


def test_two_concurrent_compares_one_is_refused_the_other_completes(tmp_path):
    cfg, out = _compare_config(tmp_path, workers=1, iterations=150, seeds=1), tmp_path / "out"
    cmd = [PY, "-m", "design_loop.compare", "--config", str(cfg), "--out", str(out), "--no-progress"]
    first = subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        assert _wait(lambda: _count(out / "study.sqlite", "evaluations") > 0, 60)
        second = subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
        assert second.returncode == 1 and f"pid {first.pid}" in one_line_error(second.stderr)
        assert first.wait(timeout=300) == 0, first.stderr.read()
    finally:
        first.kill()
    con = sqlite3.connect(out / "study.sqlite")
    per_run = con.execute("SELECT COUNT(*), COUNT(DISTINCT eval_index), MAX(eval_index) FROM evaluations "
                          "GROUP BY run_id").fetchall()
    its = con.execute("SELECT r.algorithm, COUNT(*) FROM iterations i JOIN runs r USING (run_id) "
                      "GROUP BY run_id").fetchall()
    status = con.execute("SELECT status FROM runs").fetchall()
    con.close()
    # nothing twice, no gap; equal evaluation budgets: 1,500 each (SCA-HHO spends them in fewer iterations)
    assert len(per_run) == 2 and all(n == d == m + 1 == 1500 for n, d, m in per_run)
    assert all((n_it == 150) if algo == "mscfa" else (1 <= n_it <= 150) for algo, n_it in its), its
    assert status == [("complete",), ("complete",)]


def test_writers_in_one_process_share_the_lock(tmp_path):
    db = tmp_path / "s.sqlite"
    with StudyStore(db) as a, StudyStore(db, create=False) as b:
        a.put_artifact("a", "k", "p", "h", {})
        assert b.get_artifact("a")["path"] == "p"
    assert not Path(str(db) + ".lock").exists()


# ------------------------------------------------------------------------------------------ item 6 and 10
def _corrupt_a_btree_page(db: Path) -> None:
    """Overwrite the cell count of the evaluations table's root page: a structural fault quick_check reports."""
    con = sqlite3.connect(db)
    root, page_size = con.execute("SELECT rootpage FROM sqlite_master WHERE name='evaluations'").fetchone()[0], \
        con.execute("PRAGMA page_size").fetchone()[0]
    con.execute("PRAGMA journal_mode = DELETE")  # everything in the main file
    con.close()
    with open(db, "r+b") as fh:
        fh.seek((root - 1) * page_size + (100 if root == 1 else 0) + 3)
        fh.write(b"\x7f\xff")


def test_a_damaged_store_is_refused_untouched_by_writers_readers_and_the_clis(finished, tmp_path, capsys):
    db = copy_study(finished, tmp_path / "s")
    _corrupt_a_btree_page(db)
    before = db.read_bytes()
    for kwargs in ({}, {"create": False}, {"readonly": True}):
        with pytest.raises(StoreError, match="failed SQLite's integrity check.*left untouched"):
            StudyStore(db, **kwargs)
    from design_loop.report import main as report_main
    from design_loop.run import main as run_main_

    assert report_main([str(db)]) == 1
    assert "integrity check" in one_line_error(capsys.readouterr().err)
    assert run_main_(["--config", str(finished[0]), "--out", str(tmp_path / "s")]) == 1
    assert "integrity check" in one_line_error(capsys.readouterr().err)
    assert db.read_bytes() == before and not (tmp_path / "s" / "report").exists()


def test_report_on_an_empty_file_names_it_and_leaves_it(tmp_path, capsys):
    from design_loop.report import main

    empty = tmp_path / "empty.sqlite"
    empty.touch()
    assert main([str(empty)]) == 2
    line = one_line_error(capsys.readouterr().err)
    assert "empty file (0 bytes)" in line and "does not exist" not in line
    assert empty.stat().st_size == 0 and not Path(str(empty) + ".lock").exists()


def _drop_dac_caps() -> None:
    """preexec_fn: root without CAP_DAC_OVERRIDE / CAP_DAC_READ_SEARCH obeys file permissions (as a user would)."""
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (1, 2):
        if libc.prctl(24, cap, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
            raise OSError(ctypes.get_errno(), "PR_CAPBSET_DROP")


@linux_only
@pytest.mark.parametrize("what", ["file", "folder"])
def test_a_read_only_store_is_reported_and_refuses_resuming_with_one_line(finished, tmp_path, what):
    copy_study(finished, tmp_path / "s")
    folder, db = tmp_path / "s", tmp_path / "s" / "study.sqlite"
    before = rows(db)
    db.chmod(0o444)
    if what == "folder":
        folder.chmod(0o555)
    pre = _drop_dac_caps if os.geteuid() == 0 else None
    try:
        run = subprocess.run([PY, "-m", "design_loop.run", "--config", str(finished[0]), "--out", str(folder)],
                             cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120, preexec_fn=pre)
        rep = subprocess.run([PY, "-m", "design_loop.report", str(folder), "--bootstrap", "50", "--out",
                              str(tmp_path / "rep")], cwd=ROOT, env=ENV, capture_output=True, text=True,
                             timeout=120, preexec_fn=pre)
    finally:
        folder.chmod(0o755)
        db.chmod(0o644)
    line = one_line_error(run.stderr)
    assert run.returncode == 1 and ("is read-only" if what == "file" else "is not writable") in line
    assert rep.returncode == 0, rep.stderr
    assert "## Static metric vs scripted-controller score" in (tmp_path / "rep" / "report.md").read_text()
    assert rows(db) == before


def test_run_with_an_unknown_static_config_creates_nothing(tmp_path, capsys):
    from design_loop.run import main

    rc = main(["--config", str(tiny_config(tmp_path)), "--out", str(tmp_path / "o"), "--set", "static=nope"])
    line = one_line_error(capsys.readouterr().err)
    assert rc == 2 and "static = 'nope'" in line and "huo2025" in line and not (tmp_path / "o").exists()


def test_run_given_a_compare_config_names_the_command_that_takes_it(tmp_path, capsys):
    """Issue 20 item 9: a static-metrics config given to run says to use compare (not "unknown key 'problem'")."""
    from design_loop.run import main

    rc = main(["--config", "huo2025_table1", "--out", str(tmp_path / "o")])
    line = one_line_error(capsys.readouterr().err)
    assert rc == 2 and "design_loop.compare --config huo2025_table1" in line and "unknown key" not in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("argv, words", [
    (["--set", "inner.mode=["], ["--set 'inner.mode=['", "not valid YAML"]),
    (["--set", "optimizer.params={v_max: .nan}"], ["optimizer.params.v_max", "finite"]),
    (["--set", "optimizer.params={bogus: 1}"], ["optimizer mscfa", "bogus"]),
    (["--bogus-flag"], ["unrecognized arguments: --bogus-flag"]),
])
def test_run_usage_errors_are_one_line_with_exit_code_2(tmp_path, capsys, argv, words):
    from design_loop.run import main

    try:
        rc = main(["--config", str(tiny_config(tmp_path)), "--out", str(tmp_path / "o"), *argv])
    except SystemExit as exc:  # argparse
        rc = exc.code
    line = one_line_error(capsys.readouterr().err)
    assert rc == 2 and all(w in line for w in words), line
    assert not (tmp_path / "o").exists()


def test_unexpected_errors_are_one_line_unless_debug(capsys):
    def boom() -> int:
        raise RuntimeError("disk\nfull")

    assert run_main(boom, debug=False) == 1
    line = one_line_error(capsys.readouterr().err)
    assert "RuntimeError: disk full" in line and "--debug" in line
    with pytest.raises(RuntimeError):
        run_main(boom, debug=True)
    assert run_main(lambda: (_ for _ in ()).throw(ConfigError("x = 1 must be >= 2")), debug=False) == 2


@pytest.mark.parametrize("argv, words", [(["--seed", "-1"], "--seed = -1 must be in [0, 4294967295]"),
                                         (["--bootstrap", "0"], "--bootstrap = 0 must be in [1, 1000000]"),
                                         (["--top-k", "0"], "--top-k = 0 must be >= 1")])
def test_report_numeric_options_are_checked(finished, capsys, argv, words):
    from design_loop.report import main

    assert main([str(finished[1].store_path), *argv]) == 2
    assert words in one_line_error(capsys.readouterr().err)


@linux_only
@pytest.mark.parametrize("kind", ["run", "compare"])
def test_ctrl_c_stops_with_one_line_kills_the_workers_and_keeps_the_store(tmp_path, kind):
    if kind == "run":  # long enough that it cannot finish before the interrupt; spawn pool
        cfg = tiny_config(tmp_path, optimizer={"iterations": 30}, execution={"executor": "process", "workers": 2})
        cmd, table, where = [PY, "-m", "design_loop.run", "--config", str(cfg)], "inner_evals", "WHERE mode != 'static'"
    else:  # fork pool; the sphere problem's delay makes every run last seconds
        cfg = _compare_config(tmp_path)
        cmd, table, where = [PY, "-m", "design_loop.compare", "--config", str(cfg), "--no-progress"], "evaluations", ""
    out = tmp_path / "out"
    # SIGINT as in a terminal: a test run from a background job (``cmd &`` without job control) inherits SIGINT
    # ignored, which Python then keeps, so the child gets the default disposition back first
    proc = subprocess.Popen([*cmd, "--out", str(out)], cwd=ROOT, env=ENV, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert _wait(lambda: _count(out / "study.sqlite", table, where) >= 1, 120)
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal sends to the whole foreground group
        err = proc.communicate(timeout=60)[1]
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("interrupted:") and "rerun the same command" in lines[0], err
    assert _wait(lambda: not _session(proc.pid), 5), f"left running: {_session(proc.pid)}"
    assert not Path(str(out / "study.sqlite") + ".lock").exists()  # released, not left stale
    n = _count(out / "study.sqlite", table, where)
    if kind == "compare":  # the resume completes every run, nothing twice, nothing lost
        subprocess.run([*cmd, "--out", str(out)], cwd=ROOT, env=ENV, check=True, capture_output=True, timeout=300)
        con = sqlite3.connect(out / "study.sqlite")
        per_run = con.execute("SELECT COUNT(*), COUNT(DISTINCT eval_index), MAX(eval_index) FROM evaluations "
                              "GROUP BY run_id").fetchall()
        its = con.execute("SELECT r.algorithm, COUNT(*) FROM iterations i JOIN runs r USING (run_id) "
                          "GROUP BY run_id").fetchall()
        con.close()
        # equal evaluation budgets (pop x iterations = 1,500 each): MSCFA spends them in 150 iterations, SCA-HHO
        # (dives and sine-cosine rounds ask for more points per iteration) in fewer
        assert len(per_run) == 4 and all(c == d == m + 1 == 1500 for c, d, m in per_run)
        assert all((n_it == 150) if algo == "mscfa" else (1 <= n_it <= 150) for algo, n_it in its), its
        assert sum(c for c, _, _ in per_run) > n
    else:
        with StudyStore(out / "study.sqlite") as s:  # a writer opens it: intact, unlocked
            assert len([r for r in s.inner_rows() if r["mode"] != "static"]) == n


# ------------------------------------------------------------------------------------------ item 8
@pytest.mark.parametrize("override, words", [
    ({"inner": {"eval_seed": -5}}, "inner.eval_seed = -5 must be in [0, "),
    ({"inner": {"train_seed": -1}}, "inner.train_seed = -1 must be in [0, 4294967295]"),
    ({"optimizer": {"seed": 2**32}}, "optimizer.seed = 4294967296 must be in [0, 4294967295]"),
    ({"inner": {"pretrained": "/nonexistent/run"}}, "inner.pretrained = '/nonexistent/run' is not a run folder"),
])
def test_out_of_range_seeds_and_paths_are_refused_before_anything_runs(tmp_path, override, words):
    with pytest.raises(ConfigError) as err:
        BilevelConfig.load(tiny_config(tmp_path, **override))
    assert words in str(err.value)


def test_ray_without_ray_is_a_config_error_before_anything_is_created(tmp_path, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "ray" else real(name, *a))
    with pytest.raises(ConfigError, match="execution.executor = 'ray' needs Ray.*pip install"):
        BilevelConfig.load(tiny_config(tmp_path, execution={"executor": "ray"}))


def test_compare_config_ranges(tmp_path, capsys):
    from design_loop.compare import main

    cfg = _compare_config(tmp_path)
    cfg.write_text(cfg.read_text() + "conv_rel_tol: -0.5\n")
    assert main(["--config", str(cfg), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert "conv_rel_tol = -0.5 must be >= 0" in one_line_error(capsys.readouterr().err)
    assert not (tmp_path / "o").exists()


def test_a_study_whose_every_evaluation_fails_stops_and_a_rerun_computes_them(tmp_path):
    sys.path.insert(0, str(HERE))
    from bilevel_faults import always_fail

    path = tiny_config(tmp_path)
    with pytest.raises(StudyFailedError) as err:
        BilevelStudy(BilevelConfig.load(path), tmp_path / "s", job_fn=always_fail, log=lambda *_: None).run()
    msg = str(err.value)
    assert "every inner evaluation in mode scripted failed (4 of 4" in msg and "injected" in msg and "\n" not in msg
    with StudyStore(tmp_path / "s" / "study.sqlite", readonly=True) as s:
        assert s.count("evaluations") == 0  # the optimiser was never told the penalties
        assert not [r for r in s.inner_rows() if r["mode"] == "scripted"]  # failures removed: a rerun computes
    res = BilevelStudy(BilevelConfig.load(path), tmp_path / "s", log=lambda *_: None).run()
    assert res.failed == 0 and res.computed == 5


def test_some_failures_are_penalised_and_the_study_goes_on(tmp_path):
    sys.path.insert(0, str(HERE))
    from bilevel_faults import fail_small_l1

    res = BilevelStudy(BilevelConfig.load(tiny_config(tmp_path)), tmp_path / "s", job_fn=fail_small_l1,
                       log=lambda *_: None).run()
    assert 0 < res.failed < res.computed


# ------------------------------------------------------------------------------------------ issue 20 item 6: counters
def test_run_counters_add_up_on_a_fresh_run_and_a_full_resume(finished, tmp_path, capsys):
    from design_loop.run import main

    path, res = finished
    assert res.replayed == 0 and res.computed + res.cached == res.proposed + res.references
    assert res.n_designs == res.proposed + res.references  # 4 + 1 distinct designs
    copy_study(finished, tmp_path / "s")
    assert main(["--config", str(path), "--out", str(tmp_path / "s")]) == 0
    out = capsys.readouterr().out
    assert f"the optimiser proposed {res.proposed} ({res.proposed} replayed from the store, 0 evaluated now)" in out
    assert f"inner evaluations (scripted): {res.references} = 0 computed + {res.references} read" in out
    assert "cost = -scripted-controller score" in out and "learned score" not in out


# ------------------------------------------------------------------------------------------ issue 20 item 6: stats
@pytest.mark.parametrize("pos", range(8))
def test_eight_designs_seven_tied_the_estimate_is_inside_its_ci(pos):
    a, b = np.arange(8.0)[::-1], np.zeros(8)
    b[pos] = 1.0
    for kind in ("spearman", "kendall"):
        r = rank_correlation(a, b, kind, n_boot=500)
        assert np.isfinite(r["value"])
        if np.isfinite(r["ci_low"]):
            assert r["ci_low"] <= r["value"] <= r["ci_high"], r
        else:
            assert r["ci_note"]
        assert r["n_undefined"] > 0.2 * 500 and "constant side" in r["ci_note"]


def test_ties_nearly_constant_and_the_chance_level_of_the_overlap():
    assert ties([0, 0, 0, 1, 2, 2]) == {"n": 6, "n_distinct": 3, "n_tied": 5, "largest_group": 3,
                                        "largest_value": 0.0}
    assert nearly_constant([0] * 7 + [1]) and nearly_constant([5.0, 5.0 + 1e-12, 5.0])
    assert not nearly_constant([0, 0, 1, 2, 3]) and not nearly_constant(np.arange(8.0))
    assert top_k_chance([0] * 7 + [1], 5) == 1.0  # every design counts as top-5: any pick overlaps fully
    assert top_k_chance(np.arange(10.0), 5) == 0.5


def _report_data(score: list[float], mode: str = "conditioned") -> dict:
    from design_loop.problems.srl_huo2025 import OBJECTIVE_NAMES

    designs = [{"x": [0.1 * i, 0.2, 0.3, 0.2, 0.1], "phi": 1.0 + i, "objectives": {n: float(i) for n in
                OBJECTIVE_NAMES}, "learned": s, "status": "ok", "scratch": None, "times_proposed": 1}
               for i, s in enumerate(score)]
    cfg = {"tasks": [{"task": "grasp_reach", "score": "success_rate", "weight": 1.0}], "objective": "learned",
           "inner": {"mode": mode, "episodes": 3}, "optimizer": {"name": "mscfa", "pop": 4, "iterations": 2, "seed": 0}}
    return {"study": "t", "store": "x", "config": cfg, "mode": mode, "designs": designs, "references": {},
            "n_proposed": len(designs), "n_inner_evaluations": len(designs), "n_inner_by_mode": {mode: len(designs)},
            "n_failed": 0}


def test_report_warns_about_ties_and_marks_overlap_and_regret_not_informative():
    from design_loop.report import analyse, markdown

    data = _report_data([1.0] + [0.0] * 7)  # the lowest-Phi design is the only success: regret 0, overlap 1
    an = analyse(data, n_boot=100)
    md = markdown(data, an)
    assert an["ties"]["score"]["n_tied"] == 7 and an["score_nearly_constant"]
    assert not an["top_k_informative"] and not an["regret"]["informative"]
    assert "## Warnings" in md and "ties: 7 of 8 designs share their learned score" in md
    assert "Top-5 overlap (Phi vs learned score): 1.00 (a random pick: 1.00), not informative" in md
    assert "Regret of choosing the static optimum: 0 (0 % of the learned score range), not informative" in md
    k = an["correlations"]["Phi"]["kendall"]
    assert not np.isfinite(k["ci_low"]) or k["ci_low"] <= k["value"] <= k["ci_high"]
    spread = analyse(_report_data([float(v) for v in np.arange(8.0)[::-1]]), n_boot=100)
    assert spread["top_k_informative"] and spread["regret"]["informative"] and not spread["warnings"]


def test_a_scripted_study_is_not_labelled_learned(finished, tmp_path):
    from design_loop.report import main

    assert main([str(finished[1].store_path), "--bootstrap", "50", "--out", str(tmp_path / "r")]) == 0
    md = (tmp_path / "r" / "report.md").read_text()
    assert "scripted-controller score" in md and "learned score" not in md
