"""The pruned MyoSuite models' on-disk cache (srl_gym.models.myo): built once, read back identical, rebuilt when the
file is damaged, skipped when disabled; the site pruning keeps every tendon path."""

import mujoco
import numpy as np
import pytest

from srl_gym.models import myo

LEG_COORDINATES = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")


def _paths(model):
    return myo._tendon_state(model, n_postures=3)


@pytest.fixture
def fresh(monkeypatch, tmp_path):
    monkeypatch.setenv(myo.CACHE_ENV, str(tmp_path))
    myo.load_myo_model.cache_clear()
    yield tmp_path
    myo.load_myo_model.cache_clear()


def test_built_once_then_read_back_identical_and_rebuilt_when_damaged(fresh):
    built = myo.load_myo_model("myolegs", LEG_COORDINATES)
    files = list((fresh / "myo").glob("myolegs-*.mjb"))
    assert len(files) == 1 and files[0].stat().st_size > 0
    assert not list((fresh / "myo").glob("*.tmp"))  # written atomically: no temporary file left behind
    myo.load_myo_model.cache_clear()
    read = myo.load_myo_model("myolegs", LEG_COORDINATES)
    assert read is not built and (read.nsite, read.ntendon, read.nu) == (built.nsite, built.ntendon, built.nu)
    for (l0, j0), (l1, j1) in zip(_paths(built), _paths(read)):
        assert np.array_equal(l0, l1) and np.array_equal(j0, j1)
    np.testing.assert_array_equal(read.actuator_gainprm, built.actuator_gainprm)
    files[0].write_bytes(b"not a model")
    myo.load_myo_model.cache_clear()
    again = myo.load_myo_model("myolegs", LEG_COORDINATES)
    assert again.nsite == built.nsite and files[0].stat().st_size > 100  # rebuilt and rewritten


def test_site_pruning_keeps_the_tendon_paths_and_drops_the_unused_sites(monkeypatch, fresh):
    monkeypatch.setenv(myo.CACHE_ENV, "off")
    assert myo.model_cache_dir() is None
    pruned = myo.load_myo_model("myolegs", LEG_COORDINATES)
    assert not (fresh / "myo").exists()  # the cache is off: nothing written
    assert myo._used_sites(pruned) == set(range(pruned.nsite))  # every site left is on a kept tendon's path
    full = myo._compile(myo._load_spec("myolegs"))
    assert pruned.nsite < full.nsite / 2
    # the kept tendons' lengths equal the full model's at the same posture (the full model has more tendons)
    names = [mujoco.mj_id2name(pruned, mujoco.mjtObj.mjOBJ_TENDON, t) for t in range(pruned.ntendon)]
    idx = [mujoco.mj_name2id(full, mujoco.mjtObj.mjOBJ_TENDON, n) for n in names]
    dp, df = mujoco.MjData(pruned), mujoco.MjData(full)
    for q in (0.3, 0.9):
        for m, d in ((pruned, dp), (full, df)):
            d.qpos[:] = m.qpos0
            for c in LEG_COORDINATES:
                j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, c)
                lo, hi = m.jnt_range[j]
                d.qpos[m.jnt_qposadr[j]] = lo + q * (hi - lo)
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_tendon(m, d)
        np.testing.assert_allclose(dp.ten_length, df.ten_length[idx], rtol=0, atol=1e-12)
