"""The vector path (`srl_gym.vector`): copies are the single-agent envs, same-step autoreset, SB3 adapter."""

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from srl_gym.vector import SRLVectorEnv, make_sb3_vec_env


@pytest.mark.parametrize("env_id", ["srl_gym/SitToStand-v0", "srl_gym/GraspReach-v0", "srl_gym/WELiBotAssist-v0"])
def test_each_copy_is_the_single_env_with_its_seed(env_id):
    vec = SRLVectorEnv(env_id, 3)
    obs, _ = vec.reset(seed=10)
    singles = [gym.make(env_id) for _ in range(3)]
    ref = [e.reset(seed=10 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.array(ref))
    rng = np.random.default_rng(1)
    for _ in range(25):
        a = rng.uniform(-1, 1, vec.action_space.shape).astype(np.float32)
        obs, rew, term, trunc, info = vec.step(a)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(a[i])
            np.testing.assert_allclose(obs[i], o, rtol=1e-9, atol=1e-9)
            assert rew[i] == pytest.approx(r, rel=1e-9, abs=1e-9)
    assert {k for k in info["emg"] if not k.startswith("_")} == set(singles[0].unwrapped.emg.muscles)
    assert info["emg"][singles[0].unwrapped.emg.muscles[0]].shape == (3,)


def test_same_step_autoreset_at_the_registered_limit_and_the_sb3_adapter():
    limit = gym.spec("srl_gym/Bracing-v0").max_episode_steps
    vec = SRLVectorEnv("srl_gym/Bracing-v0", 2)
    vec.reset(seed=0)
    zero = np.zeros(vec.action_space.shape, dtype=np.float32)
    for k in range(limit):
        obs, rew, term, trunc, info = vec.step(zero)
        assert trunc.all() == (k == limit - 1)
    assert info["_final_obs"].all() and info["final_obs"][0].shape == vec.single_observation_space.shape
    assert not np.array_equal(obs[0], info["final_obs"][0])  # the new episode's first observation
    sb = make_sb3_vec_env("srl_gym/Bracing-v0", 2, seed=0)
    sb.reset()
    for _ in range(limit):
        _, _, dones, infos = sb.step(np.zeros((2,) + sb.action_space.shape, dtype=np.float32))
    assert dones.all() and all(i["TimeLimit.truncated"] and "terminal_observation" in i for i in infos)


def test_sb3_ppo_trains_on_the_vector_path():
    from stable_baselines3 import PPO

    sb = make_sb3_vec_env("srl_gym/SitToStand-v0", 2, seed=0)
    model = PPO("MlpPolicy", sb, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(64)
    assert model.num_timesteps == 64
    with pytest.raises(ValueError, match="num_envs"):
        SRLVectorEnv("srl_gym/SitToStand-v0", 0)
    with pytest.raises(ValueError, match="not a single-agent"):
        SRLVectorEnv("srl_gym/HumanSRL-SitToStand-v0", 2)


def test_threaded_physics_gives_the_serial_trajectories():
    """physics_threads=2 steps the copies' physics in parallel; each copy's result is the one-thread result."""
    from srl_gym.vector import SRLVectorEnv

    runs = []
    for threads in (1, 2):
        venv = SRLVectorEnv("srl_gym/SitToStand-v0", 4, physics_threads=threads)
        obs, _ = venv.reset(seed=7)
        rng = np.random.default_rng(0)
        trace = [obs]
        for _ in range(40):
            obs, *_ = venv.step(rng.uniform(-1, 1, (4, 3)).astype(np.float32))
            trace.append(obs)
        venv.close()
        runs.append(np.array(trace))
    np.testing.assert_array_equal(runs[0], runs[1])


def _trace(vec, steps: int, seed: int = 0):
    obs = vec.reset()
    rng = np.random.default_rng(seed)
    trace, rews, dones, terminal = [obs], [], [], []
    for _ in range(steps):
        obs, rew, done, infos = vec.step(rng.uniform(-1, 1, (vec.num_envs,) + vec.action_space.shape)
                                         .astype(np.float32))
        trace.append(obs)
        rews.append(rew)
        dones.append(done)
        terminal += [(i, f["terminal_observation"]) for i, f in enumerate(infos) if "terminal_observation" in f]
    return np.array(trace), np.array(rews), np.array(dones), terminal


def test_worker_processes_give_the_one_process_trajectories():
    """Copies split over worker processes (SB3ProcessVecEnv) are seeded seed + i and stepped exactly as in one
    process, through the episode ends (same-step resets, terminal observations)."""
    limit = gym.spec("srl_gym/Bracing-v0").max_episode_steps
    runs, attrs = [], []
    for workers in (1, 2, 3):
        vec = make_sb3_vec_env("srl_gym/Bracing-v0", 5, seed=4, workers=workers)
        runs.append(_trace(vec, limit + 5))
        # routed to the right copies and returned in the order asked
        attrs.append((vec.get_attr("tau_h", [4, 0, 2]), vec.env_method("unassisted_state", indices=[3, 1])))
        if workers == 3:
            assert [b - a for a, b in vec.blocks] == [2, 1, 2]
        vec.close()
    for other, attr in zip(runs[1:], attrs[1:]):
        for a, b in zip(runs[0][:3], other[:3]):
            np.testing.assert_array_equal(a, b)
        assert [i for i, _ in runs[0][3]] == [i for i, _ in other[3]] == list(range(5))
        for (_, a), (_, b) in zip(runs[0][3], other[3]):
            np.testing.assert_array_equal(a, b)
        for a, b in zip(attrs[0][0] + attrs[0][1], attr[0] + attr[1]):
            np.testing.assert_array_equal(a, b)
    assert not np.array_equal(attrs[0][0][0], attrs[0][0][1])  # copies 4 and 0 differ: the order is checked


def test_worker_errors_are_raised_and_the_env_stays_usable():
    vec = make_sb3_vec_env("srl_gym/SitToStand-v0", 4, seed=0, workers=2)
    vec.reset()
    bad = np.zeros((4, 3), dtype=np.float32)
    bad[3] = np.nan
    with pytest.raises(ValueError, match="action contains NaN"):
        vec.step(bad)
    with pytest.raises(AttributeError, match="no_such_attribute"):
        vec.get_attr("no_such_attribute")
    obs, rew, done, infos = vec.step(np.zeros((4, 3), dtype=np.float32))  # every worker's reply was read
    assert obs.shape == (4,) + vec.observation_space.shape and len(infos) == 4
    vec.close()
    with pytest.raises(ValueError, match=r"workers must be in \[1, 2\]"):
        make_sb3_vec_env("srl_gym/SitToStand-v0", 2, workers=3)


def test_ppo_trains_on_worker_processes():
    from stable_baselines3 import PPO

    vec = make_sb3_vec_env("srl_gym/SitToStand-v0", 4, seed=0, workers=2)
    model = PPO("MlpPolicy", vec, n_steps=16, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(64)
    assert model.num_timesteps == 64
    vec.close()


def test_auto_physics_threads_are_chosen_at_the_first_step_from_the_reset_state(capfd):
    """physics_threads=None is decided at the first step by timing copy 0's reset state (no scratch steps of an
    unassembled default state at construction: WELiBot's closed loop printed MuJoCo's bad-QACC warning), and the
    light models keep one thread."""
    for env_id in ("srl_gym/WELiBotAssist-v0", "srl_gym/SitToStand-v0"):
        venv = SRLVectorEnv(env_id, 4)
        assert venv.physics_threads is None
        venv.reset(seed=0)
        venv.step(np.zeros((4,) + venv.single_action_space.shape, dtype=np.float32))
        assert venv.physics_threads == 1
        venv.close()
    out, err = capfd.readouterr()
    assert "WARNING" not in out + err


def test_bad_actions_name_the_shape_or_the_copies_and_leave_the_copies_unstepped():
    venv = SRLVectorEnv("srl_gym/SitToStand-v0", 3)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(3, 3\), got \(2, 3\)"):
        venv.step(np.zeros((2, 3), dtype=np.float32))
    bad = np.zeros((3, 3), dtype=np.float32)
    bad[1, 2] = np.inf
    with pytest.raises(ValueError, match=r"copies \[1\]: action contains NaN or inf"):
        venv.step(bad)
    assert all(e.data.time == 0.0 for e in venv.envs)  # nothing was stepped
    venv.step(np.zeros((3, 3), dtype=np.float32))
    assert all(e.data.time > 0.0 for e in venv.envs)
    venv.close()
