"""Training through the single-agent view and the joint (both agents) PPO of `srl_gym.train --multiagent`."""

import json

import numpy as np
import pytest

from srl_gym.train import main


def _joint_run(out):
    assert main(["--multiagent", "--task", "sit_to_stand", "--total-timesteps", "1024", "--rounds", "2",
                 "--eval-episodes", "1", "--seed", "3", "--out", str(out)]) == 0
    return json.loads((out / "metrics.json").read_text())


def test_joint_training_saves_both_policies_that_reload_and_evaluate(tmp_path, capsys):
    from stable_baselines3 import PPO

    from srl_gym.multiagent.joint_train import evaluate_pair

    m = _joint_run(tmp_path)
    assert "policies saved in" in capsys.readouterr().out and len(m["rounds"]) == 2
    srl, human = PPO.load(tmp_path / "srl.zip"), PPO.load(tmp_path / "human.zip")
    assert srl.observation_space.shape == (19,) and human.observation_space.shape == (17,)
    again = evaluate_pair("sit_to_stand", srl, human, 1, 3 + 20_000)
    assert again["return_srl"] == pytest.approx(m["final"]["return_srl"])


@pytest.mark.slow
def test_joint_training_repeats_with_the_seed(tmp_path):
    a, b = _joint_run(tmp_path / "a"), _joint_run(tmp_path / "b")
    assert a["final"] == b["final"] and a["rounds"] == b["rounds"]


def test_joint_training_rejects_bad_options(tmp_path, capsys):
    assert main(["--multiagent", "--task", "hop", "--total-timesteps", "100", "--out", str(tmp_path / "x")]) == 2
    assert "valid tasks: sit_to_stand, gait, handover" in capsys.readouterr().err
    assert main(["--multiagent", "--human-start", "tired", "--total-timesteps", "100", "--out", str(tmp_path)]) == 2
    assert "healthy, weak, delayed, noisy, lazy" in capsys.readouterr().err
    assert main(["--multiagent", "--algo", "sac", "--total-timesteps", "100", "--out", str(tmp_path)]) == 2


@pytest.mark.slow
def test_ppo_smoke_run_of_the_srl_against_the_scripted_human_reloads_and_evaluates(tmp_path):
    from srl_gym.evaluate import evaluate_run

    out = tmp_path / "run"
    assert main(["--env", "srl_gym/HumanSRL-SitToStand-v0", "--total-timesteps", "5000", "--eval-freq", "100000",
                 "--eval-episodes", "2", "--out", str(out), "--no-progress"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    # SB3 trains whole rollouts: the run reports what was asked and what it trained (at least that)
    assert m["train_steps_requested"] == 5000 and m["train_steps"] >= 5000
    assert m["episodes"] == 2 and np.isfinite(m["return_mean"])
    again = evaluate_run(out, episodes=2)
    assert again["return_mean"] == pytest.approx(m["return_mean"])
    assert again["design"] is not None
