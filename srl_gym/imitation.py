"""Warm start from demonstrations (issue #15): behaviour cloning of the scripted controllers into an SB3 policy.

``imitation`` 1.0.1 does not fit the pinned stack (it requires gymnasium ~=0.29 and stable-baselines3 ~=2.2.1), so BC
is a short loop on SB3's own policy: maximise the log-likelihood of the expert's actions under
``policy.evaluate_actions`` (and fit the critic to the demonstrations' discounted, normalised returns, so that RL
starts from a value function that agrees with the cloned actor). The demonstrations also set the
``VecNormalize`` statistics RL continues from (observation mean/variance; the return variance the reward is scaled
by), so the cloned policy sees the same normalised inputs during RL.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np


@dataclass
class Demonstrations:
    """Expert steps: ``obs`` (n, d), ``actions`` (n, a), ``rewards`` (n,), ``dones`` (n,) (episode ends),
    ``episode_returns`` and ``episode_success`` per episode."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray
    episode_returns: np.ndarray
    episode_success: np.ndarray

    def __len__(self) -> int:
        return len(self.obs)

    def split(self, held_out: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Indices (train, held out) by whole episodes (a held-out episode's steps are all unseen)."""
        ends = np.flatnonzero(self.dones)
        starts = np.concatenate([[0], ends[:-1] + 1])
        episodes = rng.permutation(len(ends))
        k = max(1, int(round(held_out * len(ends)))) if held_out > 0 and len(ends) > 1 else 0
        val = np.concatenate([np.arange(starts[e], ends[e] + 1) for e in episodes[:k]]) if k else np.zeros(0, int)
        mask = np.ones(len(self.obs), bool)
        mask[val] = False
        return np.flatnonzero(mask), val


def _labelled_rollouts(env: gym.Env, expert, episodes: int, seed: int, act=None) -> Demonstrations:
    """Seeded episodes (seeds ``seed + e``) labelled with ``expert``'s action (SB3 ``predict()``, with ``reset()``)
    at every visited state; the env steps with ``act(obs, label)`` (default: the expert's own action)."""
    obs_l, act_l, rew_l, done_l, rets, succ = [], [], [], [], [], []
    for ep in range(int(episodes)):
        obs, _ = env.reset(seed=seed + ep)
        expert.reset()
        total = 0.0
        while True:
            raw = np.asarray(expert.predict(obs)[0], dtype=np.float32)
            label = np.clip(raw, -1.0, 1.0)
            a = raw if act is None else act(obs, label)
            obs_l.append(np.asarray(obs, dtype=np.float64))
            act_l.append(label)
            obs, r, term, trunc, info = env.step(a)
            rew_l.append(float(r))
            total += float(r)
            done_l.append(bool(term or trunc))
            if term or trunc:
                break
        rets.append(total)
        succ.append(bool(info.get("is_success", False)))
    return Demonstrations(np.array(obs_l), np.array(act_l), np.array(rew_l), np.array(done_l), np.array(rets),
                          np.array(succ))


def collect_demonstrations(env: gym.Env, controller, episodes: int, seed: int) -> Demonstrations:
    """Roll out ``controller`` (SB3 ``predict()``, with ``reset()``) for ``episodes`` seeded episodes."""
    from srl_gym.envs.base import check_number

    check_number("collect_demonstrations", "episodes", episodes, 1, 100_000, integer=True)
    return _labelled_rollouts(env, controller, episodes, seed)


def normalisation_from_demos(venv, demos: Demonstrations, gamma: float) -> None:
    """Set a ``VecNormalize``'s observation statistics and return variance from the demonstrations (its own update
    rules, in the demonstrations' order)."""
    venv.obs_rms.update(demos.obs)
    ret = 0.0
    returns = []
    for r, done in zip(demos.rewards, demos.dones):
        ret = ret * gamma + r
        returns.append(ret)
        if done:
            ret = 0.0
    venv.ret_rms.update(np.array(returns))


def discounted_returns(rewards: np.ndarray, dones: np.ndarray, gamma: float) -> np.ndarray:
    """Monte-Carlo returns G_t = sum_k gamma^k r_{t+k} within each episode."""
    G = np.zeros(len(rewards))
    g = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        g = rewards[t] + (0.0 if dones[t] else gamma * g)
        G[t] = g
    return G


def behaviour_clone(model, demos: Demonstrations, venv=None, epochs: int = 20, batch_size: int = 256,
                    learning_rate: float = 1e-3, held_out: float = 0.1, value_coef: float = 0.5, seed: int = 0,
                    log_std: float | None = -1.0, update_normalisation: bool = True) -> dict:
    """Fit ``model.policy`` (an SB3 actor-critic policy) to the demonstrations: minimise -log pi(a_expert | obs) +
    ``value_coef`` x MSE(V(obs), normalised discounted return), Adam, ``epochs`` passes. With a ``VecNormalize``
    ``venv`` its statistics are first set from the demonstrations (:func:`normalisation_from_demos`) and the
    policy is fitted on normalised observations. ``log_std`` (PPO's state-independent exploration) is reset after
    cloning, so RL explores around the cloned mean. Returns the negative log-likelihood and value loss on the
    training and held-out episodes, before and after."""
    import torch

    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    policy = model.policy
    gamma = float(getattr(model, "gamma", 0.99))
    obs, rew = demos.obs, demos.rewards
    if venv is not None and hasattr(venv, "obs_rms"):
        if update_normalisation:
            normalisation_from_demos(venv, demos, gamma)
        obs = venv.normalize_obs(obs)
        rew = venv.normalize_reward(rew) if venv.norm_reward else rew
    target_v = discounted_returns(rew, demos.dones, gamma)
    train, val = demos.split(held_out, rng)
    dev = policy.device
    O = torch.as_tensor(obs, dtype=torch.float32, device=dev)
    A = torch.as_tensor(demos.actions, dtype=torch.float32, device=dev)
    V = torch.as_tensor(target_v, dtype=torch.float32, device=dev)

    def losses(idx: np.ndarray) -> tuple[float, float]:
        if not len(idx):
            return float("nan"), float("nan")
        with torch.no_grad():
            values, logp, _ = policy.evaluate_actions(O[idx], A[idx])
            return float(-logp.mean()), float(torch.mean((values.flatten() - V[idx]) ** 2))

    before = {"train": losses(train), "held_out": losses(val)}
    opt = torch.optim.Adam(policy.parameters(), lr=learning_rate)
    policy.set_training_mode(True)
    for _ in range(int(epochs)):
        for b in np.array_split(rng.permutation(train), max(1, len(train) // batch_size)):
            values, logp, _ = policy.evaluate_actions(O[b], A[b])
            loss = -logp.mean() + value_coef * torch.mean((values.flatten() - V[b]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
    policy.set_training_mode(False)
    after = {"train": losses(train), "held_out": losses(val)}
    if log_std is not None and hasattr(policy, "log_std"):
        with torch.no_grad():
            policy.log_std.fill_(float(log_std))
    return {"nll_before": {k: v[0] for k, v in before.items()}, "nll_after": {k: v[0] for k, v in after.items()},
            "value_mse_before": {k: v[1] for k, v in before.items()},
            "value_mse_after": {k: v[1] for k, v in after.items()}, "steps": len(train), "held_out_steps": len(val),
            "demo_return_mean": float(demos.episode_returns.mean()),
            "demo_success_rate": float(demos.episode_success.mean())}


def concatenate(parts: list[Demonstrations]) -> Demonstrations:
    return Demonstrations(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                            ("obs", "actions", "rewards", "dones", "episode_returns", "episode_success")))


def collect_on_policy(env: gym.Env, policy, expert, episodes: int, seed: int, beta: float,
                      rng: np.random.Generator) -> Demonstrations:
    """DAgger's data: the states the mixture visits (the expert's action with probability ``beta`` per step, else
    ``policy(obs)``), each labelled with the expert's action. The expert (a stateful scripted controller) sees every
    observation of the episode, so its phase logic follows the visited trajectory."""
    return _labelled_rollouts(env, expert, episodes, seed,
                              act=lambda obs, label: label if rng.random() < beta else
                              np.asarray(policy(obs), dtype=np.float32))


def dagger(model, demos: Demonstrations, env: gym.Env, expert, venv=None, iterations: int = 3, episodes: int = 30,
           epochs: int = 20, seed: int = 0, log_std: float | None = -1.0) -> dict:
    """Behaviour cloning, then ``iterations`` DAgger rounds (Ross et al. 2011): roll out the current policy (mixed
    with the expert: beta = 0.5 in the first round, 0 after), label the visited states with the expert's actions,
    clone on everything collected so far (normalisation statistics from the demonstrations, kept). Returns each
    round's BC report and the success rate of each round's rollouts."""
    rng = np.random.default_rng(seed)
    data = demos
    rounds = [behaviour_clone(model, data, venv, epochs=epochs, seed=seed, log_std=None)]
    success = []
    normalise = venv is not None and hasattr(venv, "obs_rms")
    for k in range(int(iterations)):

        def policy(obs):
            return model.predict(venv.normalize_obs(obs) if normalise else obs, deterministic=True)[0]

        new = collect_on_policy(env, policy, expert, episodes, 3_000_000 + 1000 * k, 0.5 if k == 0 else 0.0, rng)
        success.append(float(new.episode_success.mean()))
        data = concatenate([data, new])
        rounds.append(behaviour_clone(model, data, venv, epochs=epochs, seed=seed + k + 1, log_std=None,
                                      update_normalisation=False))
    if log_std is not None and hasattr(model.policy, "log_std"):
        import torch

        with torch.no_grad():
            model.policy.log_std.fill_(float(log_std))
    return {"rounds": rounds, "rollout_success": success, "steps": len(data)}
