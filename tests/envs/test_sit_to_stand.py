"""SitToStand-v0: the strength-limited human, bracing contact selection and the statics support controller."""

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from agents.scripted import STSSupportAgent
from srl_gym.envs.human_kernels import split_sides
from srl_gym.human_motion import sts_motion, sts_reference

LIM_STRONG = np.array([[-200.0, 100.0]] * 3)
LIM_WEAK = np.array([[-20.0, 10.0]] * 3)


def episode(strength=None, design="huo2025_optimal", with_srl=True, controller=None, seed=0, **kw):
    env = gym.make("srl_gym/SitToStand-v0", design=design, strength=strength, with_srl=with_srl, **kw)
    obs, _ = env.reset(seed=seed)
    agent = STSSupportAgent(env, contact=controller) if controller else None
    vl = []
    while True:
        a = agent.predict(obs)[0] if agent else np.zeros(3, dtype=np.float32)
        obs, r, term, trunc, info = env.step(a)
        vl.append(0.5 * (info["emg"]["vastus_lateralis_r"] + info["emg"]["vastus_lateralis_l"]))
        if term or trunc:
            return info, float(np.mean(vl))


def test_split_sides_equal_then_limited_by_strength_and_share():
    r, l = split_sides(np.array([-100.0, 50.0, -30.0]), LIM_STRONG, LIM_STRONG)
    np.testing.assert_allclose(r, [-50, 50 / 2, -15])
    np.testing.assert_allclose(r, l)
    r, l = split_sides(np.array([-300.0, 50.0, -10.0]), LIM_WEAK, LIM_STRONG)
    assert r[0] == -20.0 and np.isclose(l[0], -20.0 * 0.7 / 0.3)  # the strong leg: at most 70 % of the total
    assert r[1] == 10.0 and np.isclose(l[1], 0.7 / 0.3 * 10.0)
    np.testing.assert_allclose([r[2], l[2]], [-5.0, -5.0])  # within both legs' strength: equal shares


def test_reference_starts_seated_ends_standing_smoothly():
    ref = sts_reference(sts_motion(), 0.01)
    assert np.all(ref.q[-1] == 0) and ref.q[0, 1] > np.deg2rad(90)
    assert 0.2 < ref.seat_off_time < ref.end_time
    assert np.abs(ref.qd[[0, -1]]).max() < 1e-9  # at rest when seated and when standing
    assert np.abs(np.diff(ref.qd, axis=0)).max() < 0.5  # C1: no velocity jumps (< 50 rad/s^2 on a 10 ms grid)


def test_healthy_and_moderately_weak_humans_rise_alone_a_very_weak_one_does_not():
    for strength in (1.0, 0.4):  # 0.4: the healthy leg takes up to 70 % of the load (split_sides)
        info, _ = episode(strength=strength, with_srl=False)
        assert info["is_success"] and info["standing"]
    for seed in range(3):
        info, _ = episode(strength=0.16, with_srl=False, seed=seed)
        assert not info["is_success"]


def test_statics_controller_rescues_a_very_weak_human_on_the_optimal_design():
    for seed in range(3):  # the lowest strength it rescues on every seed: 0.16 (docs/paper_mapping.md)
        info, _ = episode(strength=0.16, controller="statics", seed=seed)
        assert info["braced"] and info["is_success"]


def test_srl_support_lowers_the_vastus_proxy():
    _, alone = episode(strength=1.0, with_srl=False)
    _, passive = episode(strength=1.0)  # braced, no torque: the worn SRL only adds mass
    _, optimal = episode(strength=1.0, controller="statics")
    _, baseline = episode(strength=1.0, design="huo2025_baseline", controller="design")
    assert optimal < alone and baseline < alone and optimal < passive
    # measured (docs/paper_mapping.md): alone 0.0945, optimal 0.0822 (-13 %), baseline 0.0673 (-29 %)


def test_contact_selection_maps_the_first_action_and_reports_unreachable():
    env = gym.make("srl_gym/SitToStand-v0", design="huo2025_optimal")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([-1.0, 0.0, 0.0], dtype=np.float32))
    assert info["contact_c"] == -0.5
    env = gym.make("srl_gym/SitToStand-v0", design=[0.1, 0.1, 0.1, 0.1, 0.0])  # a 0.4 m leg cannot reach the floor
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1.0, 0.0, 0.0], dtype=np.float32))
    assert info["contact_c"] == 0.5 and not info["braced"]


@pytest.mark.parametrize("kw, words", [
    ({"strength": 0.0}, ["strength", "(0, 1]"]),
    ({"chair_height": 0.9}, ["chair_height", "0.9", "[0.2, 0.8]"]),
    ({"contact_range": (0.5, -0.5)}, ["contact_range"]),
])
def test_bad_options_fail_clearly(kw, words):
    with pytest.raises(ValueError) as e:
        gym.make("srl_gym/SitToStand-v0", **kw)
    for w in words:
        assert w in str(e.value)


def test_assistance_report_and_evaluate_cli_compare_with_no_srl(capsys):
    import json

    from srl_gym import evaluate

    rep = evaluate.assistance_report("srl_gym/SitToStand-v0", designs=("huo2025_optimal",), n_episodes=1)
    d = rep["designs"]["huo2025_optimal"]
    # computed, in a window around the measured -13.1 % (3 episodes; docs/paper_mapping.md), not the paper's -25.1
    assert -20.0 < d["emg_change_vs_no_device_pct"]["vastus_lateralis_r"] < -8.0
    assert "thigh_emg_change_pct" in rep["paper"]  # the paper's number is printed beside ours
    assert set(d["grf_peak_change_vs_no_device_pct"]) == {"right", "left"}
    # the rectus femoris hardly works without the SRL (0.05 % MVC): its % change is undefined, the table shows levels
    assert d["no_device"]["emg_mean"]["rectus_femoris_r"] < 0.005 and d["emg_change_vs_no_device_pct"][
        "rectus_femoris_r"] is None
    assert "% MVC (no SRL " in evaluate.format_assistance_table(rep)
    assert evaluate.main(["--env", "srl_gym/SitToStand-v0", "--controller", "scripted", "--design", "huo2025_optimal",
                          "--episodes", "1", "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    assert cli["emg_change_vs_no_device_pct"] == d["emg_change_vs_no_device_pct"]  # same numbers both ways
    with pytest.raises(evaluate.ConfigError, match="no no-device variant"):
        evaluate.assistance_report("srl_gym/Bracing-v0")


def test_the_fixed_foot_can_hold_the_human_down_and_a_resting_foot_lifts_off():
    """Huo §IV-E fixes the SRL foot rigidly to its plate: on the bi-level study's worst design ([0.1, 0.164, 0.223,
    0.1], braced at c = -0.5 m, where the statics controller braced before it checked the reach along the rise) the
    pin pulls the foot down (> 1,000 N at its peak) and holds the human in the chair (vastus +1,460 % in the study);
    ``info["brace_force"]`` shows it. With brace_release_bw=0.1 (a foot resting on the plate) the foot lifts off at
    the first step whose pull exceeds 0.1 body weights, as the legs take the load before seat-off (the pin's
    activation transient, ~0.07 body weights on the first braced step, stays below it), and the human stands. On
    Huo's optimum the pin only pushes."""
    design = [0.1, 0.164, 0.223, 0.1, -0.5]
    bw = gym.make("srl_gym/SitToStand-v0").unwrapped.body_weight

    def run(design, contact="design", **kw):
        env = gym.make("srl_gym/SitToStand-v0", design=design, **kw)
        obs, _ = env.reset(seed=0)
        agent = STSSupportAgent(env, contact=contact)
        fz, released_at = [], None
        while True:
            obs, _, term, trunc, info = env.step(agent.predict(obs)[0])
            fz.append(info["brace_force"][1])
            if info["brace_released"] and released_at is None:
                released_at = env.unwrapped.k * env.unwrapped.dt
            if term or trunc:
                return info, np.array(fz), released_at

    info, fz, _ = run(design)
    assert info["braced"] and not info["brace_released"] and not info["is_success"] and fz.min() < -1000.0
    info, fz, released_at = run(design, brace_release_bw=0.1)
    assert info["brace_released"] and not info["braced"] and info["is_success"] and released_at > 0.5
    assert (fz < -0.1 * bw).sum() == 1  # the one step whose pull tripped the release; then the foot is free
    info, fz, _ = run("huo2025_optimal", contact="statics")
    assert info["braced"] and fz.max() > 50.0 and fz.min() >= -0.1 * bw
    with pytest.raises(ValueError, match=r"brace_release_bw must be in \[0, 10\]"):
        gym.make("srl_gym/SitToStand-v0", brace_release_bw=-1.0)


def test_statics_controller_braces_only_where_the_foot_stays_in_reach_over_the_rise():
    """``contact_reach``: the fraction of the reference rise a foot pinned now stays reachable. On the worst design no
    contact in range lasts the rise, so the statics controller leaves the SRL unbraced (the human stands, vastus
    above the no-SRL value: the SRL's mass only); on Huo's optimum the contact it picks lasts the whole rise. With
    a foot that lifts off under tension (``brace_release_bw``) it braces where the leg reaches now."""
    worst = [0.1, 0.164, 0.223, 0.1, 0.275]
    env = gym.make("srl_gym/SitToStand-v0", design=worst).unwrapped
    env.reset(seed=0)
    cs = np.linspace(*env.contact_range, 21)
    reach = env.contact_reaches(cs)
    assert reach.tolist() == [env.contact_reach(c) for c in cs]  # the batched form equals one contact at a time
    assert ((reach >= 0) & (reach < 1)).all() and (reach > 0).any() and (reach == 0).any()
    assert env.contact_reach(cs[int(np.argmax(reach))], samples=1) == 1.0  # reachable now: the first sample holds
    info, vastus = episode(design=worst, controller="statics")
    _, alone = episode(design=worst, with_srl=False)
    assert not info["braced"] and info["is_success"] and alone < vastus < 1.3 * alone
    info, _ = episode(design=worst, controller="statics", brace_release_bw=0.1)
    assert info["braced"] or info["brace_released"]
    env = gym.make("srl_gym/SitToStand-v0", design="huo2025_optimal").unwrapped
    env.reset(seed=0)
    c = STSSupportAgent(env, contact="statics").contact_offset()
    assert env.contact_reach(c) == 1.0
    q = env.physics.human.q.copy()  # the human-only model's kinematics at the current posture: the same placement
    np.testing.assert_allclose(env.contact_ik(c, posture=q), env.contact_ik(c), atol=1e-12)
    with pytest.raises(ValueError, match="samples"):
        env.contact_reach(c, samples=0)
