"""Untrusted run folders run no code (issue #19 item 11): SB3 keeps spaces, the policy class and schedules of a
model.zip as cloudpickle blobs and VecNormalize as a pickle; `srl_gym.evaluate` rebuilds the former from the run's
config and reads normalisation statistics only from vecnormalize.npz, so a crafted file creates nothing."""

import base64
import json
import os
import pickle
import shutil
import zipfile

import pytest

from srl_gym import evaluate, train


class _Payload:
    """Unpickling this creates the file ``path``."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("safe") / "ppo"
    assert train.main(["--env", "srl_gym/Bracing-v0", "--algo", "ppo", "--total-timesteps", "256", "--seed", "0",
                       "--out", str(out), "--no-progress", "--eval-episodes", "1"]) == 0
    return out


def _crafted_copy(run, dst, key, marker):
    """A copy of the run whose model.zip holds a pickled payload under ``key`` of its data JSON."""
    shutil.copytree(run, dst)
    src = dst / "model.zip"
    tmp = dst / "model.tmp.zip"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(tmp, "w") as zout:
        for item in zin.infolist():
            raw = zin.read(item.filename)
            if item.filename == "data":
                data = json.loads(raw)
                data[key] = {":type:": "<class 'object'>",
                             ":serialized:": base64.b64encode(pickle.dumps(_Payload(marker))).decode()}
                raw = json.dumps(data).encode()
            zout.writestr(item, raw)
    os.replace(tmp, src)
    return dst


def test_a_payload_in_a_known_field_is_never_unpickled(run, tmp_path, capsys):
    marker = tmp_path / "pwned_space"
    crafted = _crafted_copy(run, tmp_path / "known", "observation_space", marker)
    assert evaluate.main([str(crafted), "--episodes", "1", "--json"]) == 0  # rebuilt from the env
    assert json.loads(capsys.readouterr().out)["episodes"] == 1
    assert not marker.exists()


def test_a_payload_in_an_unknown_field_is_refused_in_one_line(run, tmp_path, capsys):
    marker = tmp_path / "pwned_extra"
    crafted = _crafted_copy(run, tmp_path / "unknown", "my_extra_object", marker)
    assert evaluate.main([str(crafted), "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "'my_extra_object'" in err and "--trust" in err and len(err.splitlines()) == 1
    assert not marker.exists()


def test_an_old_pickled_normalisation_is_refused_without_trust(run, tmp_path, capsys):
    crafted = tmp_path / "pkl_only"
    shutil.copytree(run, crafted)
    marker = tmp_path / "pwned_pkl"
    (crafted / "vecnormalize.npz").unlink()
    (crafted / "vecnormalize.pkl").write_bytes(pickle.dumps(_Payload(marker)))
    assert evaluate.main([str(crafted), "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert "vecnormalize.pkl" in err and "--trust" in err
    assert not marker.exists()
