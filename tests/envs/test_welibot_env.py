"""WELiBotAssist-v0: the paper's motions, the scripted IK+PD controller, EMG RMS/MAV and repeatability."""

import json

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from agents.scripted import WELiBotPDAgent
from srl_gym import evaluate
from srl_gym.envs.welibot import MOTIONS, emg_rms, motion_duration, repeatability, trapezoid_profile


def rollout(env, policy, seed, motion, actions=None):
    """The last step's info with the episode's metrics (``emg_mav_unassisted`` among them)."""
    obs, _ = env.reset(seed=seed, options={"motion": motion})
    infos = []
    while True:
        a = policy(obs)
        if actions is not None:
            actions.append(a)
        obs, r, term, trunc, info = env.step(a)
        infos.append(info)
        if term or trunc:
            return {**info, **env.unwrapped.episode_metrics(infos)}


def test_trapezoid_profile_matches_the_papers_limits():
    d = float(np.linalg.norm(np.subtract(*MOTIONS["assist"])))
    T = motion_duration(d)
    assert 1.6 < T < 1.8  # the paper: "about 1.67 s"
    t = np.linspace(0, T + 0.2, 20001)
    s, v, a = trapezoid_profile(d, t)
    assert np.isclose(s[-1], d) and v.max() <= 0.3 + 1e-12 and np.abs(a).max() <= 0.5 + 1e-12
    np.testing.assert_allclose(np.gradient(s, t), v, atol=1e-3)
    s2, v2, _ = trapezoid_profile(0.05, t)  # short move: triangular, never at v_max
    assert np.isclose(s2[-1], 0.05) and v2.max() < 0.3


def test_emg_rms_window_eq45():
    dt = 0.01
    np.testing.assert_allclose(emg_rms(np.full(100, 0.2), dt), 0.2)
    t = np.arange(400) * dt
    x = 0.5 * np.sin(2 * np.pi * 10 * t)  # 3 full periods per 300 ms window
    assert abs(emg_rms(x, dt)[200] - 0.5 / np.sqrt(2)) < 0.01


def test_repeatability_eq46():
    D = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    assert repeatability(D) == 0.0
    D = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    assert np.isclose(repeatability(D), np.sqrt(2.0))
    with pytest.raises(ValueError, match="repeatability needs"):
        repeatability(np.zeros((1, 3)))


@pytest.mark.parametrize("motion", list(MOTIONS))
def test_scripted_pd_tracks_within_5mm_and_lowers_biceps(motion):
    env = gym.make("srl_gym/WELiBotAssist-v0")
    agent = WELiBotPDAgent(env)
    actions = []
    info = rollout(env, lambda o: agent.predict(o)[0], 0, motion, actions)
    assert info["tracking_rms"] < 0.005 and info["is_success"]
    # no chatter: a limit cycle of the 100 Hz PD would shake the arm and inflate the unassisted reference
    assert np.abs(np.diff(np.array(actions), axis=0)).mean() < 0.05
    assert info["emg_mav"]["biceps_brachii_r"] < 0.8 * info["emg_mav_unassisted"]["biceps_brachii_r"]
    start, end = (np.array(p) for p in MOTIONS[motion])
    np.testing.assert_allclose(info["displacement"], end - start, atol=0.006)
    # without the robot the relying human sags off the path and works harder than the unassisted reference
    idle = rollout(env, lambda o: np.zeros(3, dtype=np.float32), 0, motion)
    assert idle["tracking_rms"] > 2 * info["tracking_rms"] and not idle["is_success"]
    assert idle["emg_mav"]["biceps_brachii_r"] > info["emg_mav"]["biceps_brachii_r"]


def test_a_fully_self_driven_human_gets_little_relief():
    env = gym.make("srl_gym/WELiBotAssist-v0", human_effort=1.0)
    agent = WELiBotPDAgent(env)
    info = rollout(env, lambda o: agent.predict(o)[0], 0, "rising")
    relying = gym.make("srl_gym/WELiBotAssist-v0", human_effort=0.3)
    info2 = rollout(relying, lambda o: WELiBotPDAgent(relying).predict(o)[0], 0, "rising")
    change = info["emg_mav"]["biceps_brachii_r"] / info["emg_mav_unassisted"]["biceps_brachii_r"]
    change2 = info2["emg_mav"]["biceps_brachii_r"] / info2["emg_mav_unassisted"]["biceps_brachii_r"]
    assert change2 < change


@pytest.mark.parametrize("kw, words", [
    ({"human_effort": 1.5}, ["human_effort", "[0, 1]", "1.5"]),
    ({"motion": "jump"}, ["motion", "jump", "circumferential"]),
    ({"side": "middle"}, ["side", "middle"]),
])
def test_bad_kwargs_fail_clearly(kw, words):
    with pytest.raises(ValueError) as e:
        gym.make("srl_gym/WELiBotAssist-v0", **kw)
    for w in words:
        assert w in str(e.value)


def test_evaluate_cli_prints_emg_change_and_repeatability_per_motion(capsys):
    assert evaluate.main(["--controller", "scripted", "--env", "srl_gym/WELiBotAssist-v0", "--episodes", "3",
                          "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert set(rep["variants"]) == {f"motion={m}" for m in ("circumferential", "rising", "reaching", "combined",
                                                           "assist")}
    for sub in rep["variants"].values():
        assert sub["success_rate"] == 1.0
        assert 0.0 < sub["repeatability_mm"] < 2.0
        assert sub["emg_mav_change_pct"]["biceps_brachii_r"] < -20.0
    assert evaluate.main(["--controller", "scripted", "--env", "srl_gym/WELiBotAssist-v0", "--episodes", "2"]) == 0
    out = capsys.readouterr().out
    assert "repeatability R" in out and "motion=rising" in out and "biceps_brachii_r" in out


@pytest.mark.parametrize("dt", [0.01, 0.005, 0.3])
def test_online_eq45_equals_the_batch_over_the_record_so_far(dt):
    """The per-sample update (O(window)): its MAV equals eq. 45's moving RMS of the motion's record, averaged, at every
    length (also past the buffer's first growth at 256 samples) and stays there after the motion; its trailing RMS
    equals the RMS of the last window's samples."""
    from srl_gym.emg_window import EMGWindows

    a = np.random.default_rng(0).random((400, 3))
    motion = 300
    win = EMGWindows(3, dt)
    size = max(int(round(0.3 / dt)), 1)
    for n in range(1, 401):
        rms, mav = win.append(a[n - 1], in_motion=n <= motion)
        np.testing.assert_allclose(rms, np.sqrt((a[max(n - size, 0):n] ** 2).mean(axis=0)), rtol=1e-12)
        if n % 7 == 0 or n in (1, 2, 255, 256, 257, 300, 301, 400):
            np.testing.assert_allclose(mav, emg_rms(a[:min(n, motion)], dt).mean(axis=0), rtol=1e-12, atol=1e-14)
    assert len(win) == 400 and win.motion_samples == motion
    with pytest.raises(ValueError, match="motion's samples come first"):
        win.append(a[0], in_motion=True)
    with pytest.raises(ValueError, match="3 channels"):
        win.append(np.zeros(4), in_motion=False)


def test_unassisted_mav_from_the_episode_records_equals_the_per_step_one():
    """The default unassisted_emg="episode" computes the unassisted MAV (eq. 45 over the motion) in episode_metrics
    from the steps' records; "step" computes it every step: the same numbers, and the same trajectory."""
    got = {}
    for mode in ("episode", "step"):
        env = gym.make("srl_gym/WELiBotAssist-v0", unassisted_emg=mode)
        agent = WELiBotPDAgent(env)
        got[mode] = rollout(env, lambda o, agent=agent: agent.predict(o)[0], 4, "rising")
    ep, st = got["episode"], got["step"]
    assert "emg_mav_unassisted" in st and "emg_rms_unassisted" in st and "unassisted_state" not in st
    assert "emg_rms_unassisted" not in ep and "emg_unassisted" not in ep and "unassisted_state" in ep
    np.testing.assert_array_equal(ep["p"], st["p"])
    assert ep["emg_mav"] == st["emg_mav"]
    ref = np.array(list(st["emg_mav_unassisted"].values()))
    assert ref.min() > 0.0
    np.testing.assert_allclose(list(ep["emg_mav_unassisted"].values()), ref, rtol=1e-6, atol=1e-9)
    assert ep["emg_mav_unassisted"].keys() == st["emg_mav_unassisted"].keys()
