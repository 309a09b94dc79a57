"""Bracing-v0: contact selection, torque-limited load sharing, the analytic agent."""

import gymnasium as gym
import numpy as np

import srl_gym  # noqa: F401
from agents.scripted import AnalyticBracingAgent

ENV_ID = "srl_gym/Bracing-v0"


def _episode(env, policy, seed=0):
    obs, _ = env.reset(seed=seed)
    total, info = 0.0, {}
    while True:
        a = policy(obs)
        obs, r, term, trunc, info = env.step(a)
        total += r
        if term or trunc:
            return total, info


def test_analytic_agent_reaches_parietti_table1_on_the_floor():
    env = gym.make(ENV_ID, profile="floor")
    agent = AnalyticBracingAgent(env)
    total, info = _episode(env, lambda o: agent.predict(o)[0])
    assert info["tau_h_sq"] <= 2097.0  # Parietti Table I, SRL column
    assert np.all(np.abs(info["tau_r"]) <= env.unwrapped.tau_max + 1e-9)
    assert info["contact"][1] == 0.0 and 0 < info["eta"] < 1
    rng = np.random.default_rng(0)
    rand_total, _ = _episode(gym.make(ENV_ID, profile="floor"), lambda o: rng.uniform(-1, 1, 4).astype(np.float32))
    assert total > rand_total


def test_contact_is_chosen_once_and_held():
    env = gym.make(ENV_ID, profile="aircraft")
    env.reset(seed=1)
    u = env.unwrapped
    _, _, _, _, info = env.step(np.array([1.0, 0, 0, 0], dtype=np.float32))
    first = info["contact"].copy()
    hand = u.model.body("srl/hand").id
    p0 = u.data.xpos[hand].copy()
    for _ in range(30):
        _, _, _, _, info = env.step(np.array([-1.0, 0.2, -0.2, 0.1], dtype=np.float32))
    np.testing.assert_array_equal(info["contact"], first)  # later a[0] is ignored
    assert np.linalg.norm(u.data.xpos[hand] - p0) < 0.02  # the grip holds


def test_tau_h_follows_parietti_eq12():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    u = env.unwrapped
    env.step(np.zeros(4, dtype=np.float32))
    tau_r = np.array([0.3, -0.2, 0.5]) * u.tau_max
    _, _, _, _, info = env.step(np.concatenate([[0.0], tau_r / u.tau_max]).astype(np.float32))
    from srl_gym.statics.bracing import external_load

    F = external_load(u.pm.mass_total, u.pm.d_w, u.posture[2], u.pm.g)
    expected = u.pm.J_H(u.posture).T @ (F - np.linalg.solve(u.J_R.T, tau_r))
    np.testing.assert_allclose(info["tau_h"], expected, atol=1e-9)


def test_bounded_least_squares_equals_scipy_bvls_without_scipy_in_the_env():
    """Parietti eqs. 12-14 under torque limits: the exact enumeration (`bounded_least_squares`) reaches the optimum
    of SciPy's BVLS (a test-only reference) on random problems whose free optimum breaks the limits."""
    from scipy.optimize import lsq_linear

    from srl_gym.statics.bracing import bounded_least_squares

    rng = np.random.default_rng(3)
    for _ in range(200):
        A, b = rng.normal(size=(3, 3)), 3.0 * rng.normal(size=3)
        hi = rng.uniform(0.1, 2.0, 3)
        x = bounded_least_squares(A, b, -hi, hi)
        y = lsq_linear(A, b, bounds=(-hi, hi), method="bvls", tol=1e-12).x
        assert np.all(np.abs(x) <= hi + 1e-12)
        assert np.sum((A @ x - b) ** 2) <= np.sum((A @ y - b) ** 2) + 1e-10
