"""``python -m srl_gym.evaluate`` on damaged run folders (issue #19 item 10) and its options (issue #20 item 3).

A damaged file of a run folder is one line on stderr naming the file and what is wrong, exit code 1; a usage error
exit code 2; no traceback unless --debug. Each case corrupts a copy of one tiny real run."""

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from srl_gym import evaluate, train

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("evalerr") / "ppo"
    assert train.main(["--env", "srl_gym/Bracing-v0", "--algo", "ppo", "--total-timesteps", "512", "--seed", "0",
                       "--out", str(out), "--no-progress", "--eval-episodes", "1"]) == 0
    assert (out / "vecnormalize.npz").is_file()
    return out


# ------------------------------------------------------------------------------------------ corruptions
def _truncate(p: Path):
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _empty(p: Path):
    p.write_bytes(b"")


def _zip_without_data(p: Path):
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("readme.txt", "not a model")


def _damaged_weights(p: Path):
    src = p.read_bytes()
    tmp = p.with_suffix(".src.zip")
    tmp.write_bytes(src)
    with zipfile.ZipFile(tmp) as zin, zipfile.ZipFile(p, "w") as zout:
        for name in zin.namelist():
            zout.writestr(name, b"\x80\x02garbage" if name == "policy.pth" else zin.read(name))
    tmp.unlink()


def _garbage(p: Path):
    p.write_bytes(bytes(range(256)) * 4)


def _nan_statistics(p: Path):
    with np.load(p) as z:
        d = {k: z[k] for k in z.files}
    d["obs_var"] = np.full_like(d["obs_var"], np.nan)
    np.savez(p, **d)


def _pickle_only(p: Path):  # p: vecnormalize.pkl; the arrays removed so the pickle is what --trust loads
    (p.parent / "vecnormalize.npz").unlink()
    p.write_bytes(b"this is not a pickle\n")


def _edit(old: str, new: str):
    def edit(p: Path):
        text = p.read_text()
        assert old in text, old
        p.write_text(text.replace(old, new))
    return edit


def _text(content: str):
    return lambda p: p.write_text(content)


# (id, file, corruption, extra args, words the one line must hold)
DAMAGED = [
    ("model-empty", "model.zip", _empty, [], ["empty file"]),
    ("model-truncated", "model.zip", _truncate, [], ["not a model saved by SB3", "truncated"]),
    ("model-foreign-zip", "model.zip", _zip_without_data, [], ["'data'", "not a model saved by SB3"]),
    ("model-damaged-weights", "model.zip", _damaged_weights, [], ["weights", "damaged"]),
    ("norm-garbage", "vecnormalize.npz", _garbage, [], ["not an .npz archive"]),
    ("norm-empty", "vecnormalize.npz", _empty, [], ["empty file"]),
    ("norm-nan", "vecnormalize.npz", _nan_statistics, [], ["non-finite obs_var"]),
    ("pkl-garbage-trusted", "vecnormalize.pkl", _pickle_only, ["--trust"], ["not a VecNormalize pickle"]),
    ("config-bad-yaml", "config.yaml", _text("env: [srl_gym/Bracing-v0\nalgo: ppo\n"), [],
     ["not valid YAML", "line 2"]),
    ("config-empty", "config.yaml", _text(""), [], ["empty file"]),
    ("config-list", "config.yaml", _text("- env\n- algo\n"), [], ["mapping", "a list"]),
    ("config-no-algo", "config.yaml", _edit("algo: ppo\n", ""), [], ["no 'algo' key"]),
    ("config-unknown-algo", "config.yaml", _edit("algo: ppo", "algo: dqn"), [], ["'dqn'", "ppo, sac, td3"]),
    ("config-unknown-env", "config.yaml", _edit("env: srl_gym/Bracing-v0", "env: srl_gym/Bracng-v0"), [],
     ["'srl_gym/Bracng-v0'", "did you mean 'srl_gym/Bracing-v0'"]),
    ("config-env-kwargs-type", "config.yaml", _edit("env_kwargs: {}", "env_kwargs: [1, 2]"), [],
     ["env_kwargs must be a mapping"]),
    ("config-env-kwargs-rejected", "config.yaml", _edit("env_kwargs: {}", "env_kwargs: {profle: aircraft}"), [],
     ["env_kwargs", "profle"]),
    ("config-sac-on-ppo-zip", "config.yaml", _edit("algo: ppo", "algo: sac"), [],
     ["model.zip", "holds a PPO model", "algo: sac"]),
    ("config-td3-on-ppo-zip", "config.yaml", _edit("algo: ppo", "algo: td3"), [],
     ["model.zip", "holds a PPO model", "algo: td3"]),
]


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{err}"
    assert "Traceback" not in err
    assert lines[0].startswith("error: ")
    return lines[0]


@pytest.mark.parametrize("name, file, corrupt, extra, words", DAMAGED, ids=[c[0] for c in DAMAGED])
def test_a_damaged_file_is_one_line_naming_it_with_exit_code_1(run, tmp_path, capsys, name, file, corrupt, extra,
                                                               words):
    bad = tmp_path / name
    shutil.copytree(run, bad)
    corrupt(bad / file)
    capsys.readouterr()
    assert evaluate.main([str(bad), "--episodes", "1", *extra]) == 1
    out, err = capsys.readouterr()
    line = _one_error_line(err)
    named = "model.zip" if "on-ppo-zip" in name else file  # an algo mismatch is the model's, found beside its config
    assert str(bad / named) in line
    for w in words:
        assert w in line
    assert out == ""


@pytest.mark.parametrize("args, words", [
    (["{missing}"], ["no such run folder"]),
    (["{tmp}"], ["is not a run folder"]),
    (["{run}", "--episodes", "0"], ["--episodes", ">= 1"]),
    (["{run}", "--episodes", "many"], ["--episodes", "'many'"]),
    (["{run}", "--deterministic", "--stochastic"], ["--stochastic", "--deterministic"]),
    (["{run}", "--video", "{tmp}"], ["--video", "is a folder"]),
    (["{run}", "--env", "srl_gym/GraspReach-v0"], ["--env srl_gym/GraspReach-v0"]),
    (["--controller", "scripted", "--env", "srl_gym/Bracing-v0", "--stochastic"], ["--stochastic", "scripted"]),
])
def test_usage_errors_are_one_line_with_exit_code_2(run, tmp_path, capsys, args, words):
    fill = {"run": str(run), "tmp": str(tmp_path), "missing": str(tmp_path / "nope")}
    capsys.readouterr()
    assert evaluate.main([a.format(**fill) for a in args]) == 2
    line = _one_error_line(capsys.readouterr().err)
    for w in words:
        assert w in line


def _cli(*args, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    return subprocess.run([sys.executable, "-m", "srl_gym.evaluate", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=300)


def test_the_command_line_prints_no_traceback_unless_debug(run, tmp_path):
    """As a user runs it: ``python -m srl_gym.evaluate`` on a broken config.yaml and a PPO zip under algo: sac."""
    broken = tmp_path / "broken"
    shutil.copytree(run, broken)
    (broken / "config.yaml").write_text("env: srl_gym/Bracing-v0\nalgo: ppo\n  policy: MlpPolicy\n")
    r = _cli(broken, "--episodes", "1", cwd=tmp_path)
    assert r.returncode == 1, r.stderr
    assert str(broken / "config.yaml") in _one_error_line(r.stderr) and r.stdout == ""
    sac = tmp_path / "sac"
    shutil.copytree(run, sac)
    _edit("algo: ppo", "algo: sac")(sac / "config.yaml")
    r = _cli(sac, "--episodes", "1", cwd=tmp_path)
    assert r.returncode == 1 and "holds a PPO model" in _one_error_line(r.stderr)
    r = _cli(sac, "--episodes", "1", "--debug", cwd=tmp_path)
    assert r.returncode == 1 and "Traceback" in r.stderr and "RunFileError" in r.stderr


def test_deterministic_by_default_stochastic_on_request_and_reproducible(run, capsys):
    def returns(*extra):
        capsys.readouterr()
        assert evaluate.main([str(run), "--episodes", "2", "--json", *extra]) == 0
        rep = json.loads(capsys.readouterr().out)
        return rep["deterministic"], rep["returns"]

    default, explicit = returns(), returns("--deterministic")
    assert default == explicit and default[0] is True
    stoch = returns("--stochastic")
    assert stoch[0] is False and stoch[1] != default[1]
    assert returns("--stochastic") == stoch  # sampling is seeded with --seed
    assert returns("--stochastic", "--seed", "7")[1] != stoch[1]


def test_every_written_file_is_printed(run, tmp_path, capsys):
    video, plot, rep = tmp_path / "out" / "v.mp4", tmp_path / "out" / "p.png", tmp_path / "out" / "r.json"
    capsys.readouterr()
    assert evaluate.main([str(run), "--episodes", "1", "--video", str(video), "--plot", str(plot),
                          "--json-file", str(rep)]) == 0
    out = capsys.readouterr().out.splitlines()
    for kind, path in (("video", video), ("plot", plot), ("json", rep)):
        assert f"wrote {kind}: {path}" in out and path.stat().st_size > 0
    saved = json.loads(rep.read_text())
    assert saved["episodes"] == 1 and saved["files"] == {"video": str(video), "plot": str(plot), "json": str(rep)}
    # with --json stdout stays one JSON object and the paths go to stderr
    assert evaluate.main([str(run), "--episodes", "1", "--json", "--json-file", str(rep)]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["files"] == {"json": str(rep)} and err.strip() == f"wrote json: {rep}"


def test_help_explains_episodes_and_the_action_mode(capsys):
    assert evaluate.main(["--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--episodes N number of evaluation episodes" in text
    assert "--stochastic" in text and "--deterministic" in text and "--debug" in text


@pytest.mark.parametrize("module, argv", [("srl_gym.train", ["--env", "srl_gym/Bracing-v0", "--design", "0.1,abc"]),
                                          ("srl_gym.pretrained", ["score", "no_such_agent"]),
                                          ("srl_gym.demo", ["--design", "1,2"]),
                                          ("srl_gym.env_options", ["--check", "/no/such/README.md"])])
def test_every_cli_errs_in_one_line_and_shows_the_traceback_with_debug(module, argv, tmp_path):
    """One error style for every CLI (issue 19 item 10): one stderr line, no traceback; --debug shows it."""
    env = {**os.environ, "MUJOCO_GL": "egl"}
    r = subprocess.run([sys.executable, "-m", module, *argv], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode in (1, 2), r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip() and "WARN" not in ln and "logger.warn" not in ln]
    assert len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in r.stderr, r.stderr
    r = subprocess.run([sys.executable, "-m", module, "--debug", *argv], capture_output=True, text=True, env=env,
                       cwd=tmp_path)
    assert "Traceback" in r.stderr


def test_train_with_an_invalid_hyperparameter_writes_nothing(tmp_path):
    """Issue 19 item 10: SB3's own check of a hyperparameter fails before config.yaml / versions.json are written."""
    conf = tmp_path / "bad.yaml"
    conf.write_text("srl_gym/Bracing-v0:\n  n_timesteps: 1000\n  policy: MlpPolicy\n  n_steps: -5\n")
    env = {**os.environ, "MUJOCO_GL": "egl"}
    r = subprocess.run([sys.executable, "-m", "srl_gym.train", "--env", "srl_gym/Bracing-v0", "--config", str(conf),
                        "--out", str(tmp_path / "run")], capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "n_steps" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "run").exists()
