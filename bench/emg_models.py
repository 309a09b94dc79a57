"""Per-solve cost of the two EMG proxy models, side by side in one run.

Run: ``.venv/bin/python bench/emg_models.py`` (``--steps``, ``--repeats``, ``--load``). For both legs (8 joints) and
one arm (5 joints) replays a smooth joint trajectory (``trajectory``: every joint +/- 15 % of its range about 35 % of
it at 0.5 Hz, torques up to ``--load`` = 25 % of the human's strength), one warm-started call per step (as an env
step does), and prints per call:
  - ``musculoskeletal``: ``make_emg_proxy(human, "musculoskeletal", joints)`` (MyoLeg / MyoArm geometry + QP),
    and the geometry alone,
  - ``torque_share``: ``make_emg_proxy(human, "torque_share", joints)`` (the same torques),
  - the ratio musculoskeletal / torque_share (target: one musculoskeletal solve <= 0.3 ms),
  - the env pair: assisted + unassisted solve at the same posture (the second from ``twin()``, which reuses the
    geometry), both models.
Each figure is the best of ``--repeats`` passes over the trajectory in CPU time of the benchmark process.

Then, per env that offers ``emg_model="musculoskeletal"`` (SitToStand, GaitFollow, WELiBotAssist), in the same run:
the env step time with random actions under each model and their ratio (issue 18's target: <= 1.3; ``--rounds``
alternating rounds, the median round printed, every round's ratio below it), where the time goes (the EMG step
under each model, MuJoCo's geometry calls on the musculoskeletal model inside it, and the ratio those calls alone
would give over a torque-share step: the floor of any implementation on MuJoCo's exact muscle paths), and the scripted
controller's % change vs unassisted of the papers' muscles under each model (``--episodes`` seeded episodes).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from srl_gym.emg import make_emg_proxy
from srl_gym.human import make_human

LIMBS = {
    "both legs": tuple(j + s for s in ("_r", "_l") for j in ("hip_flex", "hip_abd", "knee_flex", "ankle_flex")),
    "right arm": tuple(j + "_r" for j in ("shoulder_flex", "shoulder_abd", "shoulder_rot", "elbow_flex",
                                            "wrist_flex")),
}


def trajectory(human, joints, steps: int, load: float = 0.25, freq: float = 0.5):
    """Every joint oscillating about 35 % of its range (+/- 15 % of the range at ``freq`` Hz, 20 ms steps: the arm
    between hanging and a forward reach, away from srl_gym's shoulder singularity at 90 deg abduction) with torques
    up to ``load`` x the weaker direction's strength."""
    t = np.arange(steps)[:, None] * 0.02
    lo = np.array([human.joints[j].range[0] for j in joints])
    hi = np.array([human.joints[j].range[1] for j in joints])
    mid, amp = lo + 0.35 * (hi - lo), 0.15 * (hi - lo)
    ph = np.arange(len(joints))
    q = mid + amp * np.sin(2 * np.pi * freq * t + ph)
    qd = amp * 2 * np.pi * freq * np.cos(2 * np.pi * freq * t + ph)
    cap = np.array([min(human.joints[j].torque_limits) for j in joints])
    tau = load * cap * np.sin(2 * np.pi * 0.7 * freq * t + 0.7 * ph)
    return q, qd, tau


def best_time(fn, repeats: int) -> float:
    """Best of ``repeats`` runs of ``fn`` in CPU seconds of this process (``time.process_time``: on a shared
    machine the wall clock also counts other processes' time slices; with the machine to itself both agree)."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def bench_limb(human, label: str, joints: tuple[str, ...], n: int, repeats: int, load: float) -> None:
    q, qd, tau = trajectory(human, joints, n, load)
    ms = make_emg_proxy(human, "musculoskeletal", joints)
    ms_ref = ms.twin()
    ts = make_emg_proxy(human, "torque_share", joints)
    ts_ref = ts.twin()
    part = next(iter(ms.parts.values()))

    def run(proxy, ref=None):
        def go():
            proxy.reset()
            if ref is not None:
                ref.reset()
            for i in range(n):
                proxy.activations(tau[i], q[i], qd[i])
                if ref is not None:
                    ref.activations(0.8 * tau[i], q[i], qd[i])
        return go

    def run_geom():
        for i in range(n):
            part._geometry_one(q[i], qd[i])

    t_ms, t_geom, t_ts = (best_time(f, repeats) / n for f in (run(ms), run_geom, run(ts)))
    t_msp, t_tsp = (best_time(f, repeats) / n for f in (run(ms, ms_ref), run(ts, ts_ref)))
    ms.reset()
    reserve_steps = sum(bool(np.any(ms.activations(tau[i], q[i], qd[i])[1] != 0)) for i in range(n))
    print(f"{label:10s} {'musculoskeletal':16s} {t_ms * 1e6:14.1f}   "
          f"{len(part.myo_muscles)} muscles; geometry alone {t_geom * 1e6:.1f} us; "
          f"target <= 300 us: {'met' if t_ms <= 300e-6 else 'NOT met'}; steps with a reserve: {reserve_steps}/{n}")
    print(f"{label:10s} {'torque_share':16s} {t_ts * 1e6:14.1f}   {len(ts.muscle_names)} groups, all human joints")
    print(f"{label:10s} {'ratio ms/ts':16s} {t_ms / t_ts:14.2f}")
    print(f"{label:10s} {'env pair ms':16s} {t_msp * 1e6:14.1f}   assisted + unassisted (twin, shared geometry)")
    print(f"{label:10s} {'env pair ts':16s} {t_tsp * 1e6:14.1f}   ratio {t_msp / t_tsp:.2f}")


ENV_MUSCLES = {"srl_gym/SitToStand-v0": ("vastus_lateralis_r",),
               "srl_gym/GaitFollow-v0": ("soleus_r", "soleus_l", "medial_gastrocnemius_r", "medial_gastrocnemius_l"),
               "srl_gym/WELiBotAssist-v0": ("biceps_brachii_r", "anterior_deltoid_r", "infraspinatus_r")}


GEOMETRY_CALLS = ("mj_kinematics", "mj_comPos", "mj_tendon", "mj_jacBody")


def env_step_us(env_id: str, model: str, steps: int) -> tuple[float, float, float]:
    """Wall time per env step [us] with random actions (after a 50-step warm-up), and of it the time inside the
    env's EMG step (``EMGPair.activations``) and inside MuJoCo's geometry calls on the musculoskeletal model
    (`GEOMETRY_CALLS`: the floor of that model's step, whatever the Python around them costs) [us per step]. The
    timers wrap the calls only in the second pass, so the first pass's figure is untimed."""
    import gymnasium as gym
    import mujoco

    env = gym.make(env_id, emg_model=model)
    pair = env.unwrapped.emg
    myo = {id(p.model) for p in getattr(pair.assisted, "parts", {}).values()}
    acts = [env.action_space.sample() for _ in range(steps + 50)]

    def run(timed: bool) -> float:
        env.reset(seed=0)
        for a in acts[:50]:
            *_, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        t0 = time.perf_counter()
        for a in acts[50:]:
            *_, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        return (time.perf_counter() - t0) / steps * 1e6

    step = run(False)
    spent = {"emg": 0.0, "geometry": 0.0}
    solve, saved = pair.activations, {n: getattr(mujoco, n) for n in GEOMETRY_CALLS}

    def timed_solve(*args):
        t0 = time.perf_counter()
        out = solve(*args)
        spent["emg"] += time.perf_counter() - t0
        return out

    def timed_call(fn):
        def call(m, d, *args):
            t0 = time.perf_counter()
            out = fn(m, d, *args)
            if id(m) in myo:
                spent["geometry"] += time.perf_counter() - t0
            return out
        return call

    pair.activations = timed_solve
    for n, fn in saved.items():
        setattr(mujoco, n, timed_call(fn))
    try:
        run(True)
    finally:
        del pair.activations
        for n, fn in saved.items():
            setattr(mujoco, n, fn)
    return step, spent["emg"] / steps * 1e6, spent["geometry"] / steps * 1e6


def scripted_change(env_id: str, model: str, episodes: int) -> dict:
    """Step-weighted % change vs unassisted of the scripted controller over seeded episodes (`srl_gym.rollout`)."""
    import gymnasium as gym

    from srl_gym.policy import scripted_controller
    from srl_gym.rollout import run_episodes

    env = gym.make(env_id, emg_model=model)
    ctrl = scripted_controller(env)

    def policy(obs):
        return ctrl.predict(obs, deterministic=True)[0]

    policy.reset = getattr(ctrl, "reset", lambda: None)
    rep = run_episodes(env, policy, episodes, seed=1_000_000)
    return rep.get("emg_change_pct", {})


def bench_envs(steps: int, episodes: int, rounds: int = 3) -> None:
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")
    import srl_gym  # noqa: F401

    print(f"\n{'env':26s} {'torque_share':>13s} {'musculoskel.':>13s} {'ratio':>6s}   scripted controller, "
          f"% vs unassisted ({episodes} episodes): torque_share / musculoskeletal")
    for env_id, muscles in ENV_MUSCLES.items():
        pairs = [(env_step_us(env_id, "torque_share", steps), env_step_us(env_id, "musculoskeletal", steps))
                 for _ in range(rounds)]  # alternating, so a slow spell of the machine hits both models
        pairs.sort(key=lambda tm: tm[1][0] / tm[0][0])
        ratios = [m[0] / t[0] for t, m in pairs]
        (ts, ts_emg, _), (ms, ms_emg, ms_geom) = pairs[len(pairs) // 2]  # the median round
        ch = {m: scripted_change(env_id, m, episodes) for m in ("torque_share", "musculoskeletal")}

        def fmt(v):
            return "n/a" if v is None else f"{v:+.1f}"

        cells = ", ".join(f"{k} {fmt(ch['torque_share'].get(k))} / {fmt(ch['musculoskeletal'].get(k))}"
                          for k in muscles)
        print(f"{env_id:26s} {ts:10.0f} us {ms:10.0f} us {ms / ts:6.2f}   {cells}")
        print(f"{'':26s} ratio per round ({rounds} alternating rounds): "
              f"{', '.join(f'{r:.2f}' for r in ratios)}")
        # where the budget goes (median round, timed pass): the step without its EMG solve is the same for both
        floor = (ts - ts_emg + ms_geom) / ts
        print(f"{'':26s} EMG step torque_share {ts_emg:.0f} us, musculoskeletal {ms_emg:.0f} us, of which MuJoCo's "
              f"geometry calls {ms_geom:.0f} us; the 1.3 budget allows a musculoskeletal EMG step of "
              f"{ts_emg + 0.3 * ts:.0f} us; MuJoCo's calls alone give {floor:.2f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--load", type=float, default=0.25, help="peak torque as a fraction of the human's strength")
    ap.add_argument("--env-steps", type=int, default=600, help="random-action steps per env and model")
    ap.add_argument("--episodes", type=int, default=3, help="scripted-controller episodes per env and model")
    ap.add_argument("--no-envs", action="store_true", help="only the per-solve rows")
    ap.add_argument("--rounds", type=int, default=3, help="alternating torque-share / musculoskeletal env timings")
    args = ap.parse_args(argv)
    human = make_human()
    print(f"{'limb':10s} {'model':16s} {'per call [us]':>14s}   notes (CPU time per call, best of {args.repeats})")
    for label, joints in LIMBS.items():
        bench_limb(human, label, joints, args.steps, args.repeats, args.load)
    if not args.no_envs:
        bench_envs(args.env_steps, args.episodes, args.rounds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
