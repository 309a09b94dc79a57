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
    obs, _ = env.reset(seed=seed, options={"motion": motion})
    while True:
        a = policy(obs)
        if actions is not None:
            actions.append(a)
        obs, r, term, trunc, info = env.step(a)
        if term or trunc:
            return info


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
def test_running_emg_mav_equals_the_batch_eq45_over_the_record_so_far(dt):
    """The per-step MAV update (O(window)) equals eq. 45's moving RMS of the whole record, averaged, at every length
    (also past its buffer's first growth at 256 samples)."""
    from srl_gym.envs.welibot import RunningMAV, emg_rms

    a = np.random.default_rng(0).random((300, 3))
    mav = RunningMAV(3, dt)
    for n in range(1, 301):
        got = mav.append(a[n - 1])
        if n % 7 == 0 or n in (1, 2, 255, 256, 257, 300):
            np.testing.assert_allclose(got, emg_rms(a[:n], dt).mean(axis=0), rtol=1e-12, atol=1e-14)


def test_trailing_rms_equals_the_rms_of_the_last_window():
    from srl_gym.envs.welibot import TrailingRMS

    x = np.random.default_rng(1).random((100, 2, 3))
    rms = TrailingRMS(30, (2, 3))
    for n in range(1, 101):
        got = rms.append(x[n - 1])
        np.testing.assert_allclose(got, np.sqrt((x[max(n - 30, 0):n] ** 2).mean(axis=0)), rtol=1e-10)
