"""FK throughput: 81 designs x 10,000 joint samples (Huo's population x num(W)), batched PoE vs loops.

Run: ``.venv/bin/python bench/kinematics.py`` (or ``make bench``). Prints points/s of
  (a) the batched PoE over all designs and samples at once (srl_gym.kinematics.forward_kinematics),
  (b) a Python loop over designs, vectorised over samples,
  (c) a single-design Python loop over points (one 4x4 product of exponentials per point),
and the ratios (a)/(b), (a)/(c), all measured side by side in this run. (c) runs on a subset of the
points (throughput is per point, so the ratio is unaffected) to keep the benchmark short.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from srl_gym.design import DESIGN_LB, DESIGN_UB
from srl_gym.human import make_human
from srl_gym.kinematics import forward_kinematics, srl_chain
from srl_gym.robot import SRLStructure


def _best_time(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _twist_exp(omega: np.ndarray, q: np.ndarray, theta: float) -> np.ndarray:
    """4x4 e^{xi theta} of a revolute twist (Huo eq. 6) by Rodrigues' formula."""
    K = np.array([[0, -omega[2], omega[1]], [omega[2], 0, -omega[0]], [-omega[1], omega[0], 0]])
    R = np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = (np.eye(3) - R) @ q
    return T


def per_point_loop(chain, d: int, theta: np.ndarray) -> np.ndarray:
    """Textbook PoE, one point at a time: g = e^{xi_1 th_1} ... e^{xi_n th_n} g(0)."""
    out = np.empty((theta.shape[0], 3))
    g0 = np.eye(4)
    g0[:3, 3] = chain.tool[d]
    for n, th in enumerate(theta):
        g = np.eye(4)
        for i in range(chain.n_joints):
            g = g @ _twist_exp(chain.omega[d, i], chain.point[d, i], th[i])
        out[n] = (g @ g0)[:3, 3]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=81)
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--loop-points", type=int, default=2_000, help="points timed in the per-point loop")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)

    rng = np.random.default_rng(0)
    human, structure = make_human(), SRLStructure.load()
    X = rng.uniform(DESIGN_LB, DESIGN_UB, size=(args.designs, 5))
    chain = srl_chain(X, structure, human, "upper")
    theta = chain.sample(args.samples, rng)  # common random numbers: the same samples for every design
    n_points = args.designs * args.samples

    batched = forward_kinematics(chain, theta)
    singles = [srl_chain(X[i : i + 1], structure, human, "upper") for i in range(args.designs)]
    looped = np.concatenate([forward_kinematics(c, theta) for c in singles])
    sub = theta[: args.loop_points]
    naive = per_point_loop(chain, 0, sub)
    err = max(np.abs(batched - looped).max(), np.abs(batched[0, : args.loop_points] - naive).max())

    t_batched = _best_time(lambda: forward_kinematics(chain, theta), args.repeats)
    t_designs = _best_time(lambda: [forward_kinematics(c, theta) for c in singles], args.repeats)
    t_points = _best_time(lambda: per_point_loop(chain, 0, sub), 1)

    r_a = n_points / t_batched
    r_b = n_points / t_designs
    r_c = args.loop_points / t_points
    print(f"FK of {args.designs} designs x {args.samples} samples = {n_points:,} points (max |diff| {err:.1e} m)")
    print(f"  (a) batched PoE, all designs at once : {r_a:14,.0f} points/s  ({t_batched * 1e3:8.1f} ms)")
    print(f"  (b) loop over designs, vectorised    : {r_b:14,.0f} points/s  ({t_designs * 1e3:8.1f} ms)")
    print(f"  (c) single-design loop over points   : {r_c:14,.0f} points/s  (on {args.loop_points} points)")
    print(f"  ratio (a)/(b) = {r_a / r_b:8.2f}")
    print(f"  ratio (a)/(c) = {r_a / r_c:8.1f}")
    return 0 if err < 1e-9 else 1


if __name__ == "__main__":
    raise SystemExit(main())
