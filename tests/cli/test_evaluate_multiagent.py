"""`python -m srl_gym.evaluate RUN` on a `train --multiagent` run folder (issue 20 item 3): both policies loaded
without unpickling, evaluated together; the training's own final evaluation is reproduced on its seeds."""

import json
import os
import subprocess
import sys

import pytest


@pytest.fixture(scope="module")
def ma_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ma") / "run"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    r = subprocess.run([sys.executable, "-m", "srl_gym.train", "--multiagent", "--task", "sit_to_stand",
                        "--total-timesteps", "1024", "--rounds", "1", "--seed", "3", "--out", str(out)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    return out


def test_multiagent_run_folder_is_evaluated_and_reproduces_its_final_evaluation(ma_run):
    final = json.loads((ma_run / "metrics.json").read_text())["final"]
    env = {**os.environ, "MUJOCO_GL": "egl"}
    # train_joint evaluates on seeds seed + 20,000 + e
    r = subprocess.run([sys.executable, "-m", "srl_gym.evaluate", str(ma_run), "--episodes", str(final["episodes"]),
                        "--seed", str(3 + 20_000), "--json"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["multiagent"] and rep["task"] == "sit_to_stand"
    for k in ("success_rate", "return_human", "return_srl", "emg_unassisted_mean"):
        assert rep[k] == pytest.approx(final[k], rel=1e-9, abs=1e-12), k


def test_single_agent_flags_are_refused_for_a_multiagent_run(ma_run):
    env = {**os.environ, "MUJOCO_GL": "egl"}
    r = subprocess.run([sys.executable, "-m", "srl_gym.evaluate", str(ma_run), "--design", "huo2025_optimal"],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "--design does not apply to a multi-agent run" in r.stderr
