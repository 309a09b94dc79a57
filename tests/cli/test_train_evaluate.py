"""python -m srl_gym.train / srl_gym.evaluate as a user runs them."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from srl_gym import evaluate, train

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "ppo"
    assert train.main(["--env", "srl_gym/GraspReach-v0", "--algo", "ppo", "--total-timesteps", "2048", "--seed", "0",
                       "--out", str(out), "--no-progress", "--eval-episodes", "2", "--eval-freq", "1024"]) == 0
    return out


def test_train_writes_the_run_folder(ppo_run):
    for name in ("model.zip", "vecnormalize.pkl", "config.yaml", "versions.json", "metrics.json"):
        assert (ppo_run / name).stat().st_size > 0, name
    assert list((ppo_run / "tb").rglob("events.out.tfevents*")), "TensorBoard events"
    m = json.loads((ppo_run / "metrics.json").read_text())
    assert {"success_rate", "return_mean", "return_std", "emg_change_pct", "train_wall_time_s"} <= set(m)
    curve = np.load(ppo_run / "eval" / "evaluations.npz")
    assert list(curve["timesteps"]) == [1024, 2048] and curve["successes"].shape == (2, 2)
    emg = np.load(ppo_run / "eval" / "emg.npz")  # EMG reduction logged by the EvalCallback
    assert list(emg["timesteps"]) == [1024, 2048] and np.all(np.isfinite(emg["emg_change_pct"]))
    assert np.all(emg["emg_change_pct"] > -100.0)


def test_evaluate_run_json_and_other_design(ppo_run, capsys):
    assert evaluate.main([str(ppo_run), "--episodes", "2", "--design", "huo2025_baseline", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert {"env", "design", "episodes", "success_rate", "return_mean", "return_std", "emg_change_pct"} <= set(rep)
    assert rep["design"] == [0.25, 0.25, 0.25, 0.25, 0.0] and rep["episodes"] == 2


def test_same_seed_same_evaluation(ppo_run, tmp_path):
    again = tmp_path / "again"
    assert train.main(["--env", "srl_gym/GraspReach-v0", "--algo", "ppo", "--total-timesteps", "2048", "--seed", "0",
                       "--out", str(again), "--no-progress", "--eval-episodes", "2"]) == 0
    a = json.loads((ppo_run / "metrics.json").read_text())
    b = json.loads((again / "metrics.json").read_text())
    assert a["returns"] == b["returns"]


def test_sac_tiny_budget(tmp_path, capsys):
    out = tmp_path / "sac"
    assert train.main(["--env", "srl_gym/Bracing-v0", "--algo", "sac", "--total-timesteps", "300", "--seed", "1",
                       "--out", str(out), "--no-progress", "--eval-episodes", "1"]) == 0
    capsys.readouterr()
    assert evaluate.main([str(out), "--episodes", "1", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["success_rate"] is None  # Bracing-v0 defines no success criterion: reported as null, not 0
    assert rep["tau_h_sq_mean"] > 0


@pytest.mark.parametrize("args, words", [
    (["--env", "srl_gym/GraspRech-v0"], ["unknown env id", "did you mean 'srl_gym/GraspReach-v0'"]),
    (["--algo", "ppo2"], ["unknown --algo", "ppo2"]),
    (["--env-kwargs", "lift_hieght=0.1"], ["--env-kwargs", "lift_hieght"]),
    (["--env-kwargs", "lift_height=-1"], ["lift_height"]),
    (["--eval-freq", "0"], ["--eval-freq", ">= 1"]),
    (["--total-timesteps", "0"], ["--total-timesteps", ">= 1"]),
])
def test_bad_options_fail_before_anything_is_created(tmp_path, capsys, args, words):
    out = tmp_path / "never"
    assert train.main([*args, "--out", str(out), "--no-progress"]) != 0
    err = capsys.readouterr().err
    for w in words:
        assert w in err
    assert not out.exists()


def test_bad_config_key_and_string_number(tmp_path, capsys):
    cfg = tmp_path / "ppo.yaml"
    cfg.write_text("default:\n  n_envs: 1\n  n_timesteps: 10\n  hyperparameters: {learning_rat: 0.001}\n")
    assert train.main(["--config", str(cfg), "--out", str(tmp_path / "x")]) == 2
    assert "did you mean 'learning_rate'" in capsys.readouterr().err
    cfg.write_text("default:\n  n_envs: 1\n  n_timesteps: 10\n  hyperparameters: {learning_rate: 3e-4}\n")
    assert train.main(["--config", str(cfg), "--out", str(tmp_path / "x")]) == 2
    assert "3.0e-4" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_non_numeric_option_is_rejected(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "srl_gym.train", "--total-timesteps", "lots", "--out", str(tmp_path / "y")]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, timeout=120)
    assert r.returncode != 0 and "--total-timesteps" in r.stderr and "lots" in r.stderr
    assert not (tmp_path / "y").exists()


def test_scripted_controller_and_video(tmp_path, capsys):
    video = tmp_path / "bracing.mp4"
    plot = tmp_path / "bracing.png"
    assert evaluate.main(["--controller", "scripted", "--env", "srl_gym/Bracing-v0", "--episodes", "1", "--video",
                          str(video), "--plot", str(plot), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["algo"] == "scripted" and rep["tau_h_sq_mean"] < 2097.0
    assert video.stat().st_size > 1000 and plot.stat().st_size > 10_000
    assert evaluate.main(["--controller", "scripted", "--env", "srl_gym/Nope-v0"]) == 2


def test_undefined_emg_change_prints_both_levels():
    from srl_gym.assistance import format_change

    assert format_change(-12.34) == "-12.3%"
    assert format_change(None) == "n/a"
    assert format_change(None, 0.0243, 0.0004, "unassisted") == "2.4% MVC (unassisted 0.0%)"


def test_grasp_reach_report_shows_the_cost_of_wearing_the_srl(capsys):
    """Standing still needs almost no hip extensor activity unassisted (below 0.5 % MVC, so no % change); the report
    prints both levels instead of n/a, and the hamstrings' level with the SRL's mass is above the unassisted one."""
    assert evaluate.main(["--controller", "scripted", "--env", "srl_gym/GraspReach-v0", "--episodes", "1"]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if "EMG proxy, % vs unassisted" in x)
    assert "n/a" not in line
    level, ref = (float(v) for v in line.split("hamstrings_r ")[1].split("%)")[0].split("% MVC (unassisted "))
    assert level > ref + 0.5


def test_external_code_paths():
    """How other RL code uses the envs: gym.make after import, module-prefixed ids, SB3 make_vec_env."""
    import gymnasium as gym
    from stable_baselines3.common.env_util import make_vec_env

    import srl_gym  # noqa: F401

    env = gym.make("srl_gym/GraspReach-v0")
    env.reset(seed=0)
    venv = make_vec_env("srl_gym/Bracing-v0", n_envs=2, seed=0)
    assert venv.reset().shape[0] == 2
    code = "import gymnasium as gym; e = gym.make('srl_gym:srl_gym/Bracing-v0'); print(e.reset(seed=0)[0].shape)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0 and "(63,)" in r.stdout


def test_a_second_run_into_the_same_folder_is_refused(ppo_run, capsys):
    """Issue #19 item 1: training again into a folder that holds a run (e.g. with another --design) replaces
    nothing unless --overwrite is given."""
    before = (ppo_run / "model.zip").read_bytes()
    cfg_before = (ppo_run / "config.yaml").read_text()
    assert train.main(["--env", "srl_gym/GraspReach-v0", "--algo", "ppo", "--total-timesteps", "64", "--seed", "0",
                       "--design", "huo2025_baseline", "--out", str(ppo_run), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert str(ppo_run) in err and "--overwrite" in err and len(err.splitlines()) == 1
    assert (ppo_run / "model.zip").read_bytes() == before and (ppo_run / "config.yaml").read_text() == cfg_before


def test_evaluate_refuses_env_beside_a_run_folder(ppo_run, capsys):
    assert evaluate.main([str(ppo_run), "--env", "srl_gym/Bracing-v0", "--episodes", "1"]) == 2
    assert "--env srl_gym/Bracing-v0" in capsys.readouterr().err


def test_vector_path_in_worker_processes_trains_as_in_one_process(tmp_path):
    """--vec-path srl --vec-env subproc splits the copies over one process per core; the copies' trajectories,
    hence the trained policy and its evaluation, are those of the one-process vector path."""
    returns = []
    for vec_env in ("dummy", "subproc"):
        out = tmp_path / vec_env
        assert train.main(["--env", "srl_gym/SitToStand-v0", "--vec-path", "srl", "--vec-env", vec_env, "--n-envs",
                           "4", "-n", "1024", "-params", "n_steps:256", "batch_size:256", "--seed", "3", "--out",
                           str(out), "--no-progress", "--eval-episodes", "2", "--eval-freq", "-1"]) == 0
        returns.append(json.loads((out / "metrics.json").read_text())["returns"])
    assert returns[0] == returns[1]
