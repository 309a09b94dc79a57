"""N copies of one srl-gym task in one process, stepped together (one action check, one array per output).

``SRLVectorEnv(env_id, num_envs, **env_kwargs)`` is a ``gymnasium.vector.VectorEnv``: it steps each copy's physics,
then solves each copy's EMG proxy from its own warm start (one compiled call per copy), and writes
observations, rewards and flags into preallocated arrays. Episodes end at the id's registered step limit
(truncation) or when a copy terminates; finished copies are
reset in the same step (``autoreset_mode = SAME_STEP``: the last observation and info are in
``infos["final_obs"]`` / ``infos["final_info"]``, as Gymnasium's ``SyncVectorEnv`` does in that mode).

``SB3VecEnv(vector_env)`` is the thin adapter for Stable-Baselines3 (``VecEnv``: ``terminal_observation`` and
``TimeLimit.truncated`` in each info). ``SB3ProcessVecEnv(env_id, n, workers)`` splits the copies over worker
processes, each an ``SRLVectorEnv`` of its block (one pipe round trip per worker and step, not per copy as in SB3's
``SubprocVecEnv``). ``make_sb3_vec_env(env_id, n, seed, workers=1, **kwargs)`` builds either.

The copies are the single-agent env classes themselves, so every copy's trajectory is that env's (the EMG solve
agrees with the per-copy solve to its tolerance, 1e-8 of the torque); copy i is seeded ``seed + i``.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from srl_gym.envs.base import DIVERGENCE_REWARD, checked_actions, physics_diverged


class SRLVectorEnv(VectorEnv):
    """``num_envs`` copies of ``env_id`` (an srl-gym single-agent id) stepped together; see the module docstring."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, env_id: str, num_envs: int, physics_threads: int | None = None, **env_kwargs):
        from srl_gym.envs.base import SRLEnv, check_number

        check_number("SRLVectorEnv", "num_envs", num_envs, 1, 4096, integer=True)
        self._pool = None
        self._physics_threads_arg = physics_threads
        if physics_threads is not None:
            check_number("SRLVectorEnv", "physics_threads", physics_threads, 1, 64, integer=True)
        self.env_id = env_id
        self.spec_max_steps = gym.spec(env_id).max_episode_steps
        self.envs = [gym.make(env_id, **env_kwargs).unwrapped for _ in range(int(num_envs))]
        if not isinstance(self.envs[0], SRLEnv):
            raise ValueError(f"SRLVectorEnv: {env_id} is not a single-agent srl-gym task env "
                             f"({type(self.envs[0]).__name__}); use gymnasium.vector.SyncVectorEnv")
        self.num_envs = int(num_envs)
        e0 = self.envs[0]
        self.single_observation_space = e0.observation_space
        self.single_action_space = e0.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._obs = np.zeros((self.num_envs,) + self.single_observation_space.shape, dtype=np.float64)
        self._rew = np.zeros(self.num_envs)
        self._term = np.zeros(self.num_envs, dtype=bool)
        self._trunc = np.zeros(self.num_envs, dtype=bool)
        self._steps = np.zeros(self.num_envs, dtype=int)
        #: threads stepping the copies' physics; None (auto) is decided at the first step (`_auto_threads`)
        self.physics_threads = int(self._physics_threads_arg) if self._physics_threads_arg is not None else None
        # each copy's warm-started EMG step is one compiled call (`srl_gym.envs.base.EMGPair`): cheaper than gathering
        # the copies' torques into one batch (tested equal to the single env's activations)
        self._has_emg = e0.emg is not None

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        seeds = ([None] * self.num_envs if seed is None else
                 [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed))
        infos: list[dict] = []
        for i, (env, s) in enumerate(zip(self.envs, seeds)):
            obs, info = env.reset(seed=s, options=options)
            self._obs[i] = obs
            infos.append(info)
        self._steps[:] = 0
        return self._obs.copy(), self._stack_infos(infos)

    def _stack_infos(self, infos: list[dict]) -> dict:
        out: dict[str, Any] = {}
        for i, info in enumerate(infos):
            out = self._add_info(out, info, i)
        return out

    def step(self, actions):
        obs, rew, term, trunc, infos, final = self.step_list(actions)
        out = self._stack_infos(infos)
        if final:
            mask = np.zeros(self.num_envs, dtype=bool)
            final_obs = np.empty(self.num_envs, dtype=object)
            final_info = np.empty(self.num_envs, dtype=object)
            for i, (o, info) in final.items():
                mask[i], final_obs[i], final_info[i] = True, o, info
            out["final_obs"], out["_final_obs"] = final_obs, mask
            out["final_info"], out["_final_info"] = final_info, mask.copy()
        return obs, rew, term, trunc, out

    def step_list(self, actions):
        """One step of every copy: (obs, rewards, terminated, truncated, infos as a list, {i: (final obs, final
        info)} of the copies that ended and were reset)."""
        n = self.num_envs
        acts = checked_actions(self.env_id, self.single_action_space, n, actions)
        alive = []
        infos: list[dict] = [{} for _ in range(n)]
        for env, a in zip(self.envs, acts):
            env._control(a)
        self._step_physics()
        for i, env in enumerate(self.envs):
            a = acts[i]
            if physics_diverged(env.data, counts=env.physics.warning_counts):
                self._obs[i] = np.nan_to_num(env._get_obs(), nan=0.0, posinf=0.0, neginf=0.0)
                self._rew[i], self._term[i] = DIVERGENCE_REWARD, True
                infos[i] = {"physics_diverged": True, "reward_diverged": DIVERGENCE_REWARD}
                continue
            env._after_step()
            alive.append((i, a))
        if self._has_emg:
            for i, _ in alive:
                self.envs[i]._solve_emg()
        for i, a in alive:
            env = self.envs[i]
            reward, terms = env._get_rew(a)
            info = terms
            info["physics_diverged"] = False
            info.update(env._get_info())
            info.update(env._emg_info())
            self._obs[i] = env._get_obs()
            self._rew[i], self._term[i] = reward, env._terminated()
            infos[i] = info
        self._steps += 1
        self._trunc[:] = (self._steps >= self.spec_max_steps) & ~self._term if self.spec_max_steps else False
        obs = self._obs.copy()
        final = {}
        for i in np.flatnonzero(self._term | self._trunc).tolist():
            final[i] = (obs[i].copy(), infos[i])
            obs[i], infos[i] = self.envs[i].reset()
            self._obs[i] = obs[i]
            self._steps[i] = 0
        return obs, self._rew.copy(), self._term.copy(), self._trunc.copy(), infos, final

    #: an env step's physics must cost at least this [s] for threads to pay (their hand-offs cost ~50 us per step)
    THREADED_PHYSICS_S = 150e-6

    def _auto_threads(self, env) -> int:
        """2 physics threads where a copy's physics step is heavy enough (GraspReach: ~450 us) and there are 2
        cores, else 1 (the light sagittal models, 40-90 us: the hand-offs cost more than the parallel physics saves;
        bench/env_throughput.py prints both). Timed at the first step on a scratch copy of copy 0's data (its reset
        state, so the scratch steps are the task's), the fastest of 3 env steps after an untimed one: one timing on
        a noisy machine picked 2 threads for GaitFollow or WELiBot now and then."""
        import time

        if (os.cpu_count() or 1) < 2 or self.num_envs < 2:
            return 1
        m = env.physics.model
        data = mujoco.MjData(m)
        mujoco.mj_copyData(data, m, env.physics.data)
        mujoco.mj_step(m, data, nstep=env.frame_skip)
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            mujoco.mj_step(m, data, nstep=env.frame_skip)
            best = min(best, time.perf_counter() - t0)
        return 2 if best >= self.THREADED_PHYSICS_S else 1

    def _step_physics(self) -> None:
        """Every copy's ``frame_skip`` physics steps: in ``physics_threads`` threads (MuJoCo releases the GIL in
        ``mj_step``, and each copy has its own model and data, so the result is the serial one bit for bit)."""
        if self.physics_threads is None:
            self.physics_threads = self._auto_threads(self.envs[0])
        if self.physics_threads == 1:
            for env in self.envs:
                env.physics.step(env.frame_skip)
            return
        if self._pool is None:
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(self.physics_threads, thread_name_prefix="srl-physics")
            k = self.physics_threads
            self._chunks = [self.envs[j::k] for j in range(k)]

        def run(chunk):
            for env in chunk:
                mujoco.mj_step(env.physics.model, env.physics.data, nstep=env.frame_skip)

        for f in [self._pool.submit(run, c) for c in self._chunks]:
            f.result()

    def episode_metrics(self, infos: list[dict]) -> dict:
        """The task's end-of-episode metrics (`srl_gym.envs.base.SRLEnv.episode_metrics`)."""
        return self.envs[0].episode_metrics(infos)

    def close_extras(self, **kwargs):
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        for env in self.envs:
            env.close()


def _sb3_vec_env_base():
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    return VecEnv


class SB3VecEnv(_sb3_vec_env_base()):
    """Stable-Baselines3 ``VecEnv`` over an :class:`SRLVectorEnv` (same-step resets, SB3's info conventions)."""

    def __init__(self, venv: SRLVectorEnv):
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions = None
        self._seeds: list[int | None] = [None] * venv.num_envs

    def reset(self):
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        obs = []
        infos = []
        for i, env in enumerate(self.venv.envs):
            o, info = env.reset(seed=None if seeds is None else seeds[i],
                                options=self._options[i] if self._options[i] else None)
            obs.append(o)
            infos.append(info)
        self.venv._obs[:] = np.array(obs)
        self.venv._steps[:] = 0
        self._seeds = [None] * self.num_envs
        self._reset_options()
        self.reset_infos = infos
        return self.venv._obs.copy()

    def seed(self, seed: int | None = None):
        if seed is None:
            seed = int(np.random.default_rng().integers(0, 2**31 - 1))
        self._seeds = [seed + i for i in range(self.num_envs)]
        return self._seeds

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rew, term, trunc, infos, final = self.venv.step_list(self._actions)
        for i, (o, info) in final.items():
            infos[i] = {**info, "terminal_observation": o, "TimeLimit.truncated": bool(trunc[i] and not term[i])}
        return obs, rew.astype(np.float32), term | trunc, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices=None):
        return [getattr(self.venv.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for i in self._get_indices(indices):
            setattr(self.venv.envs[i], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        return [getattr(self.venv.envs[i], method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]

    def get_images(self):
        return [env.render() for env in self.venv.envs]


def _vector_worker(remote, parent_remote, env_id: str, n_envs: int, physics_threads: int | None,
                   env_kwargs: dict) -> None:
    """One worker process of :class:`SB3ProcessVecEnv`: an :class:`SB3VecEnv` of its block of copies, driven by
    commands over ``remote``. An exception in a command is sent back (type name, message) and the worker goes on."""
    parent_remote.close()
    vec = None
    while True:
        try:
            cmd, data = remote.recv()
        except (EOFError, KeyboardInterrupt):
            break
        try:
            if cmd == "init":
                vec = SB3VecEnv(SRLVectorEnv(env_id, n_envs, physics_threads=physics_threads, **env_kwargs))
                out = (vec.observation_space, vec.action_space)
            elif cmd == "step":
                vec.step_async(data)
                out = vec.step_wait()
            elif cmd == "reset":
                vec._seeds, vec._options = data
                out = (vec.reset(), vec.reset_infos)
            elif cmd == "get_attr":
                out = vec.get_attr(*data)
            elif cmd == "set_attr":
                out = vec.set_attr(*data)
            elif cmd == "env_method":
                name, args, kwargs, idx = data
                out = vec.env_method(name, *args, indices=idx, **kwargs)
            elif cmd == "get_images":
                out = vec.get_images()
            elif cmd == "close":
                if vec is not None:
                    vec.close()
                remote.send(("ok", None))
                remote.close()
                break
            else:
                raise ValueError(f"unknown command {cmd!r}")
            remote.send(("ok", out))
        except Exception as exc:  # noqa: BLE001 - reported to the parent, which raises it
            remote.send(("error", (type(exc).__name__, str(exc))))


class SB3ProcessVecEnv(_sb3_vec_env_base()):
    """Stable-Baselines3 ``VecEnv`` of ``n_envs`` copies split over ``workers`` processes, each an
    :class:`SRLVectorEnv` of its block (copies ``[start, stop)``; EMG of the block solved together), so the copies
    use every core without one pipe round trip per copy (SubprocVecEnv's cost). Copy i is seeded ``seed + i`` as on
    the one-process path, so the trajectories do not depend on ``workers``. An error in a worker (a bad action, an
    unknown attribute) is raised here with the worker's message."""

    def __init__(self, env_id: str, n_envs: int, workers: int = 2, start_method: str = "spawn", **env_kwargs):
        import multiprocessing as mp

        from srl_gym.envs.base import check_number

        check_number("SB3ProcessVecEnv", "n_envs", n_envs, 1, 4096, integer=True)
        check_number("SB3ProcessVecEnv", "workers", workers, 1, int(n_envs), integer=True)
        n, k = int(n_envs), int(workers)
        edges = [round(i * n / k) for i in range(k + 1)]
        self.blocks = [(edges[i], edges[i + 1]) for i in range(k)]
        ctx = mp.get_context(start_method)
        self.remotes, self.processes = [], []
        self.closed = False
        for a, b in self.blocks:
            remote, work = ctx.Pipe()
            proc = ctx.Process(target=_vector_worker, args=(work, remote, env_id, b - a, 1, env_kwargs),
                               daemon=True)
            proc.start()
            work.close()
            self.remotes.append(remote)
            self.processes.append(proc)
        spaces = self._call_all("init", [None] * k)
        super().__init__(n, *spaces[0])
        self.env_id = env_id
        self._seeds: list[int | None] = [None] * n
        self._actions = None

    def _receive_all(self, remotes) -> list:
        """Every worker's reply (all are read, so no reply is left in a pipe), or the first worker error raised as
        its own type (ValueError, AttributeError, TypeError, KeyError; RuntimeError otherwise)."""
        replies = [remote.recv() for remote in remotes]
        for status, out in replies:
            if status == "error":
                name, msg = out
                exc = {"ValueError": ValueError, "AttributeError": AttributeError, "TypeError": TypeError,
                       "KeyError": KeyError}.get(name, RuntimeError)
                raise exc(f"SB3ProcessVecEnv worker: {msg}" if exc is not RuntimeError else f"{name}: {msg}")
        return [out for _, out in replies]

    def _call_all(self, cmd: str, data: list) -> list:
        for remote, d in zip(self.remotes, data):
            remote.send((cmd, d))
        return self._receive_all(self.remotes)

    def _route(self, indices) -> list[tuple[int, list[int], list[int]]]:
        """(worker, positions in ``indices``, local copy indices) for every worker holding some of ``indices``."""
        out = []
        idx = list(self._get_indices(indices))
        for w, (a, b) in enumerate(self.blocks):
            pos = [p for p, i in enumerate(idx) if a <= i < b]
            if pos:
                out.append((w, pos, [idx[p] - a for p in pos]))
        return out

    def _gather(self, cmd: str, make_data, indices) -> list:
        routes = self._route(indices)
        for w, _, local in routes:
            self.remotes[w].send((cmd, make_data(local)))
        result = [None] * sum(len(p) for _, p, _ in routes)
        for (_, pos, _), values in zip(routes, self._receive_all([self.remotes[w] for w, _, _ in routes])):
            for p, v in zip(pos, values):
                result[p] = v
        return result

    def reset(self):
        data = [(self._seeds[a:b], self._options[a:b]) for a, b in self.blocks]
        out = self._call_all("reset", data)
        self._seeds = [None] * self.num_envs
        self._reset_options()
        self.reset_infos = [i for _, infos in out for i in infos]
        return np.concatenate([o for o, _ in out])

    def seed(self, seed: int | None = None):
        if seed is None:
            seed = int(np.random.default_rng().integers(0, 2**31 - 1))
        self._seeds = [seed + i for i in range(self.num_envs)]
        return self._seeds

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions)
        for remote, (a, b) in zip(self.remotes, self.blocks):
            remote.send(("step", actions[a:b]))

    def step_wait(self):
        out = self._receive_all(self.remotes)
        obs = np.concatenate([o[0] for o in out])
        rew = np.concatenate([o[1] for o in out])
        dones = np.concatenate([o[2] for o in out])
        return obs, rew, dones, [i for o in out for i in o[3]]

    def close(self) -> None:
        if self.closed:
            return
        for remote in self.remotes:
            try:
                remote.send(("close", None))
                remote.recv()
            except (BrokenPipeError, EOFError):
                pass
        for proc in self.processes:
            proc.join(timeout=10)
        self.closed = True

    def get_attr(self, attr_name: str, indices=None):
        return self._gather("get_attr", lambda local: (attr_name, local), indices)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        routes = self._route(indices)
        for w, _, local in routes:
            self.remotes[w].send(("set_attr", (attr_name, value, local)))
        self._receive_all([self.remotes[w] for w, _, _ in routes])

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        return self._gather("env_method", lambda local: (method_name, method_args, method_kwargs, local), indices)

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]

    def get_images(self):
        return [img for imgs in self._call_all("get_images", [None] * len(self.remotes)) for img in imgs]


def make_sb3_vec_env(env_id: str, n_envs: int, seed: int | None = None, workers: int = 1,
                     **env_kwargs) -> SB3VecEnv | SB3ProcessVecEnv:
    """An SB3 ``VecEnv`` of ``n_envs`` copies, seeded ``seed + i`` at the first reset: one process
    (:class:`SB3VecEnv`) or, with ``workers`` > 1, that many processes of nearly equal blocks
    (:class:`SB3ProcessVecEnv`; the same trajectories)."""
    if workers == 1:
        vec = SB3VecEnv(SRLVectorEnv(env_id, n_envs, **env_kwargs))
    else:
        vec = SB3ProcessVecEnv(env_id, n_envs, workers=workers, **env_kwargs)
    if seed is not None:
        vec.seed(seed)
    return vec
