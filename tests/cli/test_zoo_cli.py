"""rl-baselines3-zoo's command line and config format in ``python -m srl_gym.train`` (issue #20 item 2, #19 item 1):
-n, -params, -conf, -tb, -f, -i, --resume, honest step counters and help defaults (issue #20 item 5)."""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from srl_gym import train

ROOT = Path(__file__).resolve().parents[2]
ENV = "srl_gym/Bracing-v0"  # the fastest id to train (about 700 steps/s on one core)
FAST = ["--no-progress", "--eval-episodes", "1", "--eval-freq", "1024"]


def steps_of(model_zip: Path) -> int:
    with zipfile.ZipFile(model_zip) as z:
        return int(json.loads(z.read("data"))["num_timesteps"])


@pytest.fixture(scope="module")
def zoo_run(tmp_path_factory):
    """The CLI as an rl-zoo user types it, in a subprocess: 2,048 steps, rollouts of 256 x 2 envs."""
    tmp = tmp_path_factory.mktemp("zoo")
    cmd = [sys.executable, "-m", "srl_gym.train", "--algo", "ppo", "--env", ENV, "-n", "2048", "-params",
           "n_steps:256", "batch_size:128", "policy_kwargs:dict(net_arch=[32, 32])", "-f", str(tmp / "logs"),
           "-tb", str(tmp / "tb"), "--seed", "3", "--vec-env", "dummy", "--n-eval-envs", "1", *FAST]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp, timeout=300,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr
    return tmp, tmp / "logs" / "ppo" / "srl_gym-Bracing-v0_1", r.stdout


def test_zoo_flags_train_into_the_zoo_layout(zoo_run):
    tmp, run, stdout = zoo_run
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    assert cfg["n_timesteps"] == 2048 and cfg["seed"] == 3
    assert cfg["hyperparameters"]["n_steps"] == 256 and cfg["hyperparameters"]["batch_size"] == 128
    assert cfg["policy_kwargs"] == {"net_arch": [32, 32]}
    assert cfg["hyperparameters"]["gamma"] == 0.95  # the rest of the shipped Bracing entry stays
    assert steps_of(run / "model.zip") == 2048 == json.loads((run / "metrics.json").read_text())["train_steps"]
    assert "2048 steps trained" in stdout and str(run) in stdout
    assert list((tmp / "tb" / "srl_gym-Bracing-v0" / "PPO_1").glob("events.out.tfevents*"))
    assert not (run / "tb").exists()


def test_log_folder_takes_the_next_free_number(zoo_run):
    tmp, run, _ = zoo_run
    before = (run / "model.zip").read_bytes()
    assert train.main(["--env", ENV, "-n", "512", "-params", "n_steps:256", "-f", str(tmp / "logs"), *FAST]) == 0
    assert (tmp / "logs" / "ppo" / "srl_gym-Bracing-v0_2" / "model.zip").is_file()
    assert (run / "model.zip").read_bytes() == before


def test_trained_agent_and_resume_continue_the_step_counter(zoo_run, tmp_path, capsys):
    _, run, _ = zoo_run
    src_steps = steps_of(run / "model.zip")
    src_model = (run / "model.zip").read_bytes()
    new = tmp_path / "more"
    assert train.main(["-i", str(run), "--out", str(new), "-n", "1024", *FAST]) == 0
    assert steps_of(new / "model.zip") == src_steps + 1024
    assert (run / "model.zip").read_bytes() == src_model  # the source run is untouched
    cfg = yaml.safe_load((new / "config.yaml").read_text())
    assert cfg["hyperparameters"]["n_steps"] == 256 and cfg["policy_kwargs"] == {"net_arch": [32, 32]}
    curve = np.load(new / "eval" / "evaluations.npz")  # the evaluation curve goes on from the source's
    assert list(curve["timesteps"]) == [1024, 2048, 3072]
    capsys.readouterr()
    assert train.main(["--out", str(new), "--resume", "-n", "512", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert steps_of(new / "model.zip") == src_steps + 1024 + 512
    assert "512 steps trained" in out and "3072 -> 3584" in out
    m = json.loads((new / "metrics.json").read_text())
    assert m["train_steps"] == 3584 and [s["steps_after"] for s in m["sessions"]] == [2048, 3072, 3584]
    # the same TensorBoard run, its step axis continued
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tb = Path(cfg["tensorboard_log"]) / "srl_gym-Bracing-v0" / "PPO_1"
    steps = []
    for f in sorted(tb.glob("events.out.tfevents*")):
        ea = EventAccumulator(str(f))
        ea.Reload()
        steps += [e.step for e in ea.Scalars("time/fps")]
    assert max(steps) == 3584 and 2048 in steps


def test_resume_refuses_a_changed_config(zoo_run, tmp_path, capsys):
    _, run, _ = zoo_run
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(run, copy)
    model, cfg = (copy / "model.zip").read_bytes(), (copy / "config.yaml").read_text()
    assert train.main(["--out", str(copy), "--resume", "-n", "512", "-params", "n_steps:128", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "hyperparameters.n_steps: 256 -> 128" in err and "-i" in err
    assert train.main(["--out", str(copy), "--resume", "--env", "srl_gym/SitToStand-v0", "--no-progress"]) == 2
    assert "--env" in capsys.readouterr().err
    assert (copy / "model.zip").read_bytes() == model and (copy / "config.yaml").read_text() == cfg
    # all steps of the config trained: --resume without -n says how to go on
    assert train.main(["--out", str(copy), "--resume", "--no-progress"]) == 2
    assert "give -n N" in capsys.readouterr().err


def test_a_new_run_names_overwrite_and_resume(zoo_run, capsys):
    _, run, _ = zoo_run
    assert train.main(["--env", ENV, "-n", "512", "--out", str(run), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--overwrite" in err and "--resume" in err


def test_resume_of_an_empty_folder_is_refused(tmp_path, capsys):
    assert train.main(["--out", str(tmp_path / "none"), "--resume"]) == 2
    assert "holds no run" in capsys.readouterr().err
    assert not (tmp_path / "none").exists()


@pytest.mark.parametrize("value, words", [
    ("policy_kwargs:dict(activation_fn=nn.ReLU)", ["policy_kwargs", "nn.ReLU", "not allowed"]),
    ("learning_rate:__import__('pathlib').Path('{marker}').touch()", ["learning_rate", "not allowed"]),
    ("n_steps:[1, 2", ["n_steps", "not a Python literal"]),
    ("learning_rate:fast", ["learning_rate must be a number"]),
    ("learning_rate:lin_0.001", ["schedules"]),
    ("normalize:true", ["write True"]),
    ("n_stepz:256", ["'n_stepz'", "did you mean 'n_steps'"]),
    ("n_steps", ["key:value"]),
])
def test_bad_params_value_one_line_nothing_written(tmp_path, capsys, value, words):
    marker = tmp_path / "ran"
    out = tmp_path / "never"
    assert train.main(["--env", ENV, "-params", value.format(marker=marker), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for w in words:
        assert w in err
    assert not out.exists() and not marker.exists()


def test_params_literals():
    p = train.parse_hyperparams(["learning_rate:0.0003", "n_steps:512", "policy_kwargs:dict(net_arch=[64, 64])",
                                 "normalize:{'norm_obs': True, 'norm_reward': False}", "target_kl:None",
                                 "policy:MlpPolicy", "clip_range:-1", "x:(1, 'a')"])
    assert p == {"learning_rate": 0.0003, "n_steps": 512, "policy_kwargs": {"net_arch": [64, 64]},
                 "normalize": {"norm_obs": True, "norm_reward": False}, "target_kl": None, "policy": "MlpPolicy",
                 "clip_range": -1, "x": (1, "a")}


ZOO_YAML = """
srl_gym/Bracing-v0:
  n_timesteps: !!float 1e3
  policy: 'MlpPolicy'
  n_envs: 2
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper: null
  frame_stack: null
  n_steps: 256
  batch_size: 128
  learning_rate: !!float 3e-4
  gamma: 0.95
  policy_kwargs: "dict(net_arch=[16, 16])"
"""


def test_zoo_yaml_trains(tmp_path, capsys):
    conf = tmp_path / "ppo.yml"
    conf.write_text(ZOO_YAML)
    out = tmp_path / "run"
    assert train.main(["--algo", "ppo", "--env", ENV, "-conf", str(conf), "--out", str(out), *FAST]) == 0
    assert "1024 steps trained" in capsys.readouterr().out  # 1000 requested, whole rollouts of 512
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["n_timesteps"] == 1000 and cfg["policy_kwargs"] == {"net_arch": [16, 16]}
    assert cfg["hyperparameters"] == {"n_steps": 256, "batch_size": 128, "learning_rate": 3e-4, "gamma": 0.95}
    assert cfg["normalize"] is True and cfg["normalize_kwargs"] == {"norm_obs": True, "norm_reward": False}
    with np.load(out / "vecnormalize.npz") as z:
        assert not bool(z["norm_reward"]) and bool(z["norm_obs"])
    assert json.loads((out / "metrics.json").read_text())["train_steps"] == 1024


def test_shipped_zoo_yaml_matches_the_srl_gym_entry():
    zoo = train.load_train_config("ppo", "srl_gym/GraspReach-v0", ROOT / "configs/train/zoo_grasp_reach.yml")
    ours = train.load_train_config("ppo", "srl_gym/GraspReach-v0")
    for key in ("n_envs", "policy", "normalize", "policy_kwargs", "hyperparameters"):
        assert zoo[key] == ours[key], key
    assert int(zoo["n_timesteps"]) == ours["n_timesteps"]


@pytest.mark.parametrize("line", ["frame_stack: 4", "callback: my.module.Callback",
                                  "env_wrapper: gymnasium.wrappers.TimeLimit", "vec_env_wrapper: x.Y",
                                  "noise_type: normal"])
def test_unsupported_zoo_keys_are_refused_by_name(tmp_path, capsys, line):
    conf = tmp_path / "ppo.yml"
    conf.write_text(f"{ENV}:\n  n_timesteps: 1000\n  {line}\n")
    assert train.main(["--env", ENV, "-conf", str(conf), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    key = line.split(":")[0]
    assert len(err.splitlines()) == 1 and f"'{key}'" in err and "not supported" in err and "did you mean" not in err
    assert not (tmp_path / "x").exists()


def test_zoo_residual_wrapper_is_the_residual_option(tmp_path):
    conf = tmp_path / "ppo.yml"
    conf.write_text(f"{ENV}:\n  n_timesteps: 1000\n  env_wrapper:\n    - srl_gym.wrappers.Residual: {{scale: 0.2}}\n")
    args = train.build_parser().parse_args(["--env", ENV, "-conf", str(conf)])
    assert train.build_config(args).residual == 0.2


def test_step_count_printed_is_the_one_trained(tmp_path, capsys):
    """Issue #20 item 5: -n 100 with rollouts of 256 x 2 trains 512 steps and says so."""
    out = tmp_path / "tiny"
    assert train.main(["--env", ENV, "-n", "100", "-params", "n_steps:256", "--out", str(out), *FAST]) == 0
    text = capsys.readouterr().out
    assert "512 steps trained" in text and "100 requested" in text and "100 steps trained" not in text
    assert "100 steps requested, 512 will be trained" in text  # said before training too
    assert steps_of(out / "model.zip") == 512 == json.loads((out / "metrics.json").read_text())["train_steps"]


def test_help_shows_each_default_once(capsys):
    with pytest.raises(SystemExit):
        train.main(["--help"])
    text = capsys.readouterr().out
    assert "(default: None)" not in text and "(default: [])" not in text
    blocks, cur = [], ""
    for line in text.splitlines():
        if line.startswith("  -"):
            blocks.append(cur)
            cur = ""
        cur += line + " "
    blocks.append(cur)
    for b in blocks:
        assert b.count("default") <= 1, b
    for flag in ("-n N, --n-timesteps N", "-params", "--conf-file", "--tensorboard-log", "--log-folder", "--progress",
                 "--trained-agent", "--eval-freq", "--eval-episodes", "--n-eval-envs", "--seed", "--vec-env",
                 "--resume"):
        assert flag in text, flag


def test_ctrl_c_saves_the_run_and_resume_goes_on(tmp_path):
    """Ctrl-C during training: one line, the model and statistics saved with the steps trained so far, and --resume
    continues from them (issue #19: Ctrl-C stops cleanly with one line)."""
    import signal
    import time

    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "srl_gym.train", "--env", ENV, "-n", "200000", "-params", "n_steps:256",
           "--out", str(out), *FAST]
    # the output goes to files, not pipes: unread pipes could fill and block the run before the interrupt. SIGINT as
    # in a terminal: a test run from a background job (``cmd &`` without job control) inherits SIGINT ignored, which
    # the child would keep (Python installs its KeyboardInterrupt handler only over the default disposition)
    with open(tmp_path / "stdout.txt", "w") as fo, open(tmp_path / "stderr.txt", "w") as fe:
        p = subprocess.Popen(cmd, stdout=fo, stderr=fe, text=True, cwd=tmp_path, env=env,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        try:
            # inside model.learn with steps trained: the first evaluation (after 1,024 steps) has been written (a
            # fixed delay after the logger's first file is not enough where the first env step compiles the numba
            # kernels)
            deadline = time.monotonic() + 120
            while not (out / "eval" / "evaluations.npz").is_file() and time.monotonic() < deadline:
                time.sleep(0.2)
            time.sleep(0.5)
            evaluated = (out / "eval" / "evaluations.npz").is_file()
            p.send_signal(signal.SIGINT)
            try:
                p.wait(timeout=60)
            except subprocess.TimeoutExpired:  # say what the run was doing
                p.kill()
                raise AssertionError(f"no exit 60 s after Ctrl-C (first evaluation written: {evaluated}); stderr:\n"
                                     f"{(tmp_path / 'stderr.txt').read_text()[-3000:]}\nstdout:\n"
                                     f"{(tmp_path / 'stdout.txt').read_text()[-3000:]}") from None
        finally:
            p.kill()
    err = (tmp_path / "stderr.txt").read_text()
    assert p.returncode == 130, err
    assert len(err.strip().splitlines()) == 1 and "interrupted" in err and "--resume" in err
    done = steps_of(out / "model.zip")
    assert 0 < done < 200_000
    assert json.loads((out / "metrics.json").read_text())["interrupted"] is True
    assert (out / "vecnormalize.npz").is_file()
    assert train.main(["--out", str(out), "--resume", "-n", "512", "--no-progress", "--eval-episodes", "1"]) == 0
    assert steps_of(out / "model.zip") == done + 512
