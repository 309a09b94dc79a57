"""human_srl_v0 (PettingZoo), the scripted-human library and the single-agent views."""

import warnings

import gymnasium as gym
import numpy as np
import pytest

import srl_gym  # noqa: F401
from agents.human import HUMAN_POLICIES, TrackingHuman, make_human_policy
from srl_gym.multiagent import human_srl_v0
from srl_gym.multiagent.tasks import TASKS

TASK_NAMES = list(TASKS)
VIEW_IDS = {"sit_to_stand": "srl_gym/HumanSRL-SitToStand-v0", "gait": "srl_gym/HumanSRL-Gait-v0",
            "handover": "srl_gym/HumanSRL-Handover-v0"}
#: api_test recommendations this env cannot follow by design: the issue names the agents "human" and "srl", their
#: spaces are heterogeneous on purpose, and continuous MuJoCo observations are unbounded (as Gymnasium's are).
AEC_RECOMMENDATIONS = ("We recommend agents to be named", "Agents have different observation space sizes",
                       "Observations are different shapes", "Agent's minimum observation space value is -infinity",
                       "Agent's maximum observation space value is infinity")


@pytest.mark.parametrize("task", TASK_NAMES)
def test_parallel_api_test_with_warnings_as_errors(task):
    from pettingzoo.test import parallel_api_test

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(human_srl_v0.parallel_env(task=task), num_cycles=1000)


@pytest.mark.parametrize("task", TASK_NAMES)
def test_aec_api_test_only_warns_about_the_deliberate_choices(task):
    from pettingzoo.test import api_test

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        api_test(human_srl_v0.env(task=task), num_cycles=1000)
    other = {str(w.message) for w in caught if not str(w.message).startswith(AEC_RECOMMENDATIONS)}
    assert not other


@pytest.mark.parametrize("task", TASK_NAMES)
def test_spaces_are_cached_heterogeneous_and_metadata_complete(task):
    env = human_srl_v0.parallel_env(task=task)
    assert env.possible_agents == ["human", "srl"] and env.agents == []
    for a in env.possible_agents:
        assert env.observation_space(a) is env.observation_space(a)
        assert env.action_space(a) is env.action_space(a)
    assert env.observation_space("human").shape != env.observation_space("srl").shape
    assert env.metadata["name"] == "human_srl_v0" and env.metadata["render_fps"] == round(1 / env.dt)
    obs, infos = env.reset(seed=0)
    assert env.agents == ["human", "srl"] and set(obs) == set(infos) == {"human", "srl"}
    for a in env.agents:
        assert env.observation_space(a).contains(obs[a])
    with pytest.raises(ValueError, match=r"unknown agent 'robot'.*\['human', 'srl'\]"):
        env.observation_space("robot")


def test_unknown_task_lists_the_valid_ones():
    with pytest.raises(ValueError,
                       match=r"unknown task 'handoff'; did you mean 'handover'\?.*sit_to_stand, gait, handover"):
        human_srl_v0.parallel_env(task="handoff")
    with pytest.raises(ValueError, match="valid tasks"):
        human_srl_v0.env(task="gait_follow_xyz")


def test_bad_input_gives_clear_errors():
    env = human_srl_v0.parallel_env(task="sit_to_stand")
    with pytest.raises(RuntimeError, match="call reset"):
        env.step({"human": np.zeros(3), "srl": np.zeros(3)})
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"missing \['srl'\]"):
        env.step({"human": np.zeros(3)})
    with pytest.raises(ValueError, match=r"human_srl_v0\[sit_to_stand\] human: action contains NaN"):
        env.step({"human": np.array([0.0, np.nan, 0.0]), "srl": np.zeros(3)})
    with pytest.raises(ValueError, match=r"srl: action must have shape \(3,\)"):
        env.step({"human": np.zeros(3), "srl": np.zeros(5)})
    with pytest.raises(ValueError, match="assist_weight must be a finite number >= 0, got -1"):
        human_srl_v0.parallel_env(task="sit_to_stand", assist_weight=-1)
    with pytest.raises(ValueError, match="render_mode 'human' is not one of"):
        human_srl_v0.parallel_env(task="handover", render_mode="human")


def _rollout(env, seed, n=200):
    obs, infos = env.reset(seed=seed)
    for a in env.possible_agents:
        env.action_space(a).seed(seed)
    out = [(obs, infos)]
    for _ in range(n):
        if not env.agents:
            obs, infos = env.reset()
            out.append((obs, infos))
            continue
        out.append(env.step({a: env.action_space(a).sample() for a in env.agents}))
    return out


def _same(x, y) -> bool:
    if isinstance(x, dict):
        return isinstance(y, dict) and x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    if isinstance(x, (tuple, list)):
        return len(x) == len(y) and all(_same(a, b) for a, b in zip(x, y))
    if isinstance(x, np.ndarray):
        return np.array_equal(x, y)
    return x == y


@pytest.mark.parametrize("task", TASK_NAMES)
def test_same_seed_same_observations_rewards_ends_and_infos_over_200_steps(task):
    a = _rollout(human_srl_v0.parallel_env(task=task), 7)
    b = _rollout(human_srl_v0.parallel_env(task=task), 7)
    c = _rollout(human_srl_v0.parallel_env(task=task), 8)
    assert len(a) == 201 and all(_same(x, y) for x, y in zip(a, b))
    assert not all(_same(x, y) for x, y in zip(a, c))


@pytest.mark.parametrize("task", TASK_NAMES)
@pytest.mark.parametrize("shared", [False, True])
def test_rewards_are_the_sums_of_their_terms(task, shared):
    env = human_srl_v0.parallel_env(task=task, shared_reward=shared)
    obs, _ = env.reset(seed=1)
    human, srl = make_human_policy("healthy", env), env.scripted_srl()
    for _ in range(60):
        obs, rew, _, _, info = env.step({"human": human.predict(obs["human"])[0], "srl": srl.predict(obs["srl"])[0]})
        for a in env.possible_agents:
            total = 0.0
            for k, v in info[a].items():
                if k.startswith("reward_"):
                    total += v
            assert rew[a] == total
        i_s = info["srl"]
        emg = np.mean(list(i_s["emg"].values()))
        emg_u = np.mean(list(i_s["emg_unassisted"].values()))
        assert i_s["reward_assist"] == pytest.approx(emg_u - emg)
        assert i_s["reward_task"] == pytest.approx(sum(i_s["task_terms"].values()))
        assert info["human"]["reward_effort"] == pytest.approx(-emg)
        if shared:
            assert rew["human"] == rew["srl"]
        else:
            assert set(info["human"]) & {"reward_assist", "reward_task"} == set()


def test_same_physics_as_the_sit_to_stand_env_with_its_built_in_human():
    """The tracking human through the human agent's action reproduces SitToStand-v0's own human. Not to round-off:
    on the first step the built-in human computes its torque after the SRL's contact placement, the human agent
    before it (it acts on the observation); the episodes then agree to 0.01 rad (measured 0.0066)."""
    from agents.scripted import STSSupportAgent

    env = human_srl_v0.parallel_env(task="sit_to_stand", strength=0.6)
    single = gym.make("srl_gym/SitToStand-v0", strength=0.6).unwrapped
    obs, _ = env.reset(seed=3)
    o1, _ = single.reset(seed=3)
    np.testing.assert_array_equal(obs["srl"], o1)
    human, srl, srl1 = TrackingHuman(env), env.scripted_srl(), STSSupportAgent(single)
    for _ in range(350):
        obs, _, _, _, info = env.step({"human": human.predict(obs["human"])[0], "srl": srl.predict(obs["srl"])[0]})
        o1, r1, _, _, info1 = single.step(srl1.predict(o1)[0])
        np.testing.assert_allclose(obs["srl"], o1, atol=0.01)
    assert info["srl"]["is_success"] and info1["is_success"]
    np.testing.assert_allclose(list(info["srl"]["emg"].values()), list(info1["emg"].values()), atol=0.02)


def test_same_physics_as_the_gait_env_with_its_built_in_human():
    """The tracking human through the human agent's action is GaitFollow-v0's own human: same torques to round-off
    (the action is the built-in torque divided by the strength limit and multiplied back)."""
    from agents.scripted import GaitReplayAgent

    env = human_srl_v0.parallel_env(task="gait", strength=0.6)
    single = gym.make("srl_gym/GaitFollow-v0", strength=0.6).unwrapped
    obs, _ = env.reset(seed=3)
    o1, _ = single.reset(seed=3)
    np.testing.assert_array_equal(obs["srl"], o1)
    human, srl, srl1 = TrackingHuman(env), env.scripted_srl(), GaitReplayAgent(single)
    for _ in range(300):
        obs, _, _, _, info = env.step({"human": human.predict(obs["human"])[0], "srl": srl.predict(obs["srl"])[0]})
        o1, r1, _, _, info1 = single.step(srl1.predict(o1)[0])
        np.testing.assert_allclose(obs["srl"], o1, atol=1e-6)
    assert info["srl"]["is_success"] and info1["is_success"]
    assert info["srl"]["stance_overlap"] == pytest.approx(info1["stance_overlap"], abs=0.01)


def test_same_physics_as_the_handover_env_with_its_built_in_human():
    """Driven by the same SRL actions, the human agent's tracking action (float64) gives the built-in human's torque
    to round-off (1e-13 N m) and the same trajectory until the grasp's contacts amplify that round-off; both runs
    hand the object over."""
    from agents.scripted import HandoverSRLAgent
    from srl_gym.envs.handover import HandoverEnv

    env = human_srl_v0.parallel_env(task="handover")
    single = HandoverEnv()
    obs, _ = env.reset(seed=2)
    o1, _ = single.reset(seed=2)
    srl = env.scripted_srl()
    for _ in range(80):
        a = srl.predict(obs["srl"])[0]
        tau = single.human_control()
        kw = env.task.step_kwargs(env.task.tracking_action())
        np.testing.assert_allclose(kw["human_torque"], tau, rtol=0, atol=1e-12)
        obs, *_ = env.step({"human": env.task.tracking_action(), "srl": a})
        o1, *_ = single.step(a)
        np.testing.assert_allclose(obs["srl"], o1, rtol=0, atol=1e-9)
    srl1 = HandoverSRLAgent(single)
    srl1.phase, srl1.t_phase, srl1.q_des, srl1.q_cmd, srl1.q_plan = (srl.phase, srl.t_phase, srl.q_des, srl.q_cmd,
                                                                    srl.q_plan)
    srl1.integral, srl1._line = srl.integral.copy(), srl._line
    for _ in range(420):
        o1, _, term, _, info1 = single.step(srl1.predict(o1)[0])
        if info1["is_success"] or term:
            break
    assert info1["is_success"]


def test_human_action_maps_to_torque_within_its_strength():
    env = human_srl_v0.parallel_env(task="handover")
    env.reset(seed=0)
    t = env.task
    kw = t.step_kwargs(np.concatenate([np.ones(21), [1.0]]))
    np.testing.assert_array_equal(kw["human_torque"], t.upper)
    assert kw["human_grip"] == 1.0
    kw = t.step_kwargs(np.concatenate([-2.0 * np.ones(21), [-1.0]]))  # beyond the box: saturates at the strength
    np.testing.assert_array_equal(kw["human_torque"], t.lower)
    assert kw["human_grip"] == 0.0


# ------------------------------------------------------------------------------ scripted humans
def test_scripted_humans_predict_like_sb3_and_validate():
    env = human_srl_v0.parallel_env(task="sit_to_stand")
    obs, _ = env.reset(seed=0)
    for name in HUMAN_POLICIES:
        p = make_human_policy(name, env, seed=0)
        a, state = p.predict(obs["human"])
        ab, _ = p.predict(obs["human"][None], episode_start=np.array([True]))
        assert state is None and a.shape == (3,) and ab.shape == (1, 3) and env.action_space("human").contains(a)
    with pytest.raises(ValueError, match="unknown scripted human 'sleepy'.*healthy, weak, delayed, noisy, lazy"):
        make_human_policy("sleepy", env)
    with pytest.raises(ValueError, match=r"strength must be in \(0, 1\], got 0"):
        make_human_policy("weak", env, strength=0.0)
    with pytest.raises(ValueError, match="side must be 'right' or 'left'"):
        make_human_policy("weak", env, side="middle")
    with pytest.raises(ValueError, match=r"effort must be in \[0, 1\], got 1.5"):
        make_human_policy("lazy", env, effort=1.5)
    with pytest.raises(ValueError, match=r"lag_s must be in \[0, 1\] s"):
        make_human_policy("delayed", env, lag_s=-0.1)


def _sts_episode(human: str, srl: str = "scripted", **kw):
    view = gym.make("srl_gym/HumanSRL-SitToStand-v0", human_policy=human, human_policy_kwargs=kw).unwrapped
    obs, _ = view.reset(seed=0)
    srl_policy = view.parallel.scripted_srl()
    stood, actions = False, []
    for _ in range(350):
        actions.append(view.partner.predict(view._partner_obs)[0])
        a = srl_policy.predict(obs)[0] if srl == "scripted" else np.zeros(3, np.float32)
        obs, _, term, trunc, info = view.step(a)
        stood = stood or info["is_success"]
    return stood, np.array(actions), view


def test_scripted_humans_behave_as_named():
    assert _sts_episode("healthy")[0] and _sts_episode("healthy", srl="none")[0]
    # the lazy human caps its effort: it rises with the SRL, not without it
    ok, actions, _ = _sts_episode("lazy")
    assert ok and np.abs(actions).max() <= 0.3 + 1e-7
    assert not _sts_episode("lazy", srl="none")[0]
    # the weak right leg: extension torque capped at (left + 0.3 right) / (left + right) of the healthy capacity
    _, actions, view = _sts_episode("weak", strength=0.3)
    lim = view.core._limits
    cap = (lim["left"][:, 1] + 0.3 * lim["right"][:, 1]) / (lim["left"][:, 1] + lim["right"][:, 1])
    assert np.all(np.abs(actions) <= cap + 1e-7)
    assert np.any(np.isclose(np.abs(actions), cap, atol=1e-6))  # the cap binds somewhere in the rise


@pytest.mark.parametrize("name", ["delayed", "noisy"])
def test_uncertain_humans_deviate_from_the_healthy_one_and_repeat_with_the_seed(name):
    def actions(human, seed):
        env = human_srl_v0.parallel_env(task="sit_to_stand")
        obs, _ = env.reset(seed=0)
        p = make_human_policy(human, env)
        p.reset(seed=seed)
        out = []
        for _ in range(120):
            a = p.predict(obs["human"])[0]
            out.append(a)
            obs, *_ = env.step({"human": a, "srl": np.zeros(3, np.float32)})
        return np.array(out)

    ref, a1, a2 = actions("healthy", 0), actions(name, 0), actions(name, 0)
    np.testing.assert_array_equal(a1, a2)
    assert np.abs(a1 - ref).max() > 0.01


# ------------------------------------------------------------------------------ single-agent view
@pytest.mark.parametrize("task", TASK_NAMES)
def test_single_agent_view_gives_the_parallel_env_trajectory(task):
    view = gym.make(VIEW_IDS[task], human_policy="noisy").unwrapped
    par = human_srl_v0.parallel_env(task=task)
    obs_v, _ = view.reset(seed=4)
    obs, _ = par.reset(seed=4)
    human = make_human_policy("noisy", par)
    human.reset(seed=int(np.random.default_rng(4).integers(2**31 - 1)))  # how the view seeds its human
    srl = par.scripted_srl()
    np.testing.assert_array_equal(obs_v, obs["srl"])
    for _ in range(150):
        a = srl.predict(obs["srl"])[0]
        obs, rew, term, trunc, info = par.step({"human": human.predict(obs["human"])[0], "srl": a})
        obs_v, r_v, term_v, trunc_v, info_v = view.step(a)
        np.testing.assert_array_equal(obs_v, obs["srl"])
        assert r_v == rew["srl"] and term_v == term["srl"] and trunc_v == trunc["srl"]
        assert _same(info_v, info["srl"])
        if term_v:
            break


def test_single_agent_view_can_expose_the_human():
    view = gym.make("srl_gym/HumanSRL-SitToStand-v0", agent="human").unwrapped
    assert view.observation_space.shape == (17,) and view.action_space.shape == (3,)
    obs, _ = view.reset(seed=0)
    human = TrackingHuman(view)
    for _ in range(350):
        obs, r, term, trunc, info = view.step(human.predict(obs)[0])
    assert trunc and info["is_success"] and set(info) >= {"reward_effort", "reward_progress", "reward_success"}
    with pytest.raises(ValueError, match="agent must be one of"):
        gym.make("srl_gym/HumanSRL-SitToStand-v0", agent="robot")
    with pytest.raises(ValueError, match="SRL partner must be 'scripted'"):
        gym.make("srl_gym/HumanSRL-SitToStand-v0", agent="human", partner="healthy")


def _handover_successes(seeds) -> int:
    env = human_srl_v0.parallel_env(task="handover")
    wins = 0
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        human, srl = make_human_policy("healthy", env), env.scripted_srl()
        while env.agents:
            obs, _, _, _, info = env.step({"human": human.predict(obs["human"])[0],
                                           "srl": srl.predict(obs["srl"])[0]})
            if info["srl"]["is_success"]:
                wins += 1
                break
    return wins


def test_handover_with_scripted_agents_succeeds_quick():
    assert _handover_successes(range(3)) == 3


def test_handover_report_measures_the_object_to_the_receiving_hand():
    """The handover's evaluation reports the object's distance to the receiving hand (in the hand at the end), not
    GraspReach's gripper-to-object distance, which grows once the SRL lets go."""
    from srl_gym.evaluate import evaluate_controller

    rep = evaluate_controller("srl_gym/HumanSRL-Handover-v0", 1)
    assert rep["success_rate"] == 1.0 and "distance_final" not in rep and "distance_mean" not in rep
    assert rep["object_to_hand_final"] < 0.15 < rep["object_to_hand_mean"]


@pytest.mark.slow
def test_handover_with_scripted_agents_succeeds_80_percent_of_50_seeds():
    assert _handover_successes(range(50)) >= 40


def test_view_passes_the_body_config_through_and_rejects_a_wrong_task():
    view = gym.make("srl_gym/HumanSRL-SitToStand-v0", human="hemiparetic_right", human_policy="weak").unwrapped
    assert view.core.human.config.impaired_side == "right" and type(view.partner).__name__ == "WeakHuman"
    with pytest.raises(ValueError, match="is the 'sit_to_stand' task; got task='handover'"):
        gym.make("srl_gym/HumanSRL-SitToStand-v0", task="handover")


def test_action_torque_maps_equal_their_numpy_form_and_invert():
    """The compiled maps give numpy's where/clip form bit for bit (edges: +-0, beyond +-1, NaN) and invert each
    other inside the strength box."""
    from srl_gym.multiagent.tasks import action_from_torque, torque_from_action

    rng = np.random.default_rng(0)
    lower, upper = -rng.uniform(50, 300, 6), rng.uniform(50, 300, 6)
    for _ in range(50):
        a = rng.uniform(-1.5, 1.5, 6)
        a[:2] = (-0.0, 0.0) if rng.random() < 0.5 else (np.nan, -1.0)
        c = np.minimum(np.maximum(a, -1.0), 1.0)
        np.testing.assert_array_equal(torque_from_action(a, lower, upper), np.where(c >= 0, c * upper, -c * lower))
        tau = a * 300.0
        want = np.minimum(np.maximum(np.where(tau >= 0, tau / upper, -tau / lower), -1.0), 1.0)
        np.testing.assert_array_equal(action_from_torque(tau, lower, upper), want)
    a = rng.uniform(-1.0, 1.0, 6)
    np.testing.assert_allclose(action_from_torque(torque_from_action(a, lower, upper), lower, upper), a, rtol=1e-14)
