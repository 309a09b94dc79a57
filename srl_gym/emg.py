"""EMG proxy: human joint torques -> activations (fraction of maximal voluntary contraction, 0..1) of
named muscle groups (``configs/human/muscles.yaml``).

This is a proxy for comparing conditions (with / without the SRL), not a musculoskeletal model.
Assumptions: each group's torque capacity about a joint is a share of that joint's MVC torque (times
the side's strength factor) in the direction the group acts, so all agonists at activation 1 give the
MVC torque; activations solve the static optimisation

    min sum_m a_m^2   subject to   M a = tau,  a >= 0        (M[j, m] = torque of group m at joint j)

(the classic "min sum of squared activations" criterion, e.g. Crowninshield & Brand 1981), then are
clipped at 1 (a torque the muscles cannot produce saturates). The solution is a = max(0, M^T lam)
where lam maximises the concave dual lam^T tau - 1/2 ||max(0, M^T lam)||^2 - rho/2 ||lam||^2 (a tiny
ridge rho: the torque equality then holds to rho ||lam||, below 1e-3 N m, and Newton steps stay
well conditioned when few groups are active); a semismooth Newton iteration on lam with backtracking,
warm-started from the previous call, converges in a few steps (an active-set method; no generic solver
per env step). The right- and left-side groups are suffixed ``_r`` / ``_l`` (a left
``erector_spinae_l`` bends the trunk left: its sign on the midline bending and rotation joints is
mirrored).
"""

from __future__ import annotations

import math
import os

import numpy as np

from srl_gym.config import load_yaml, resolve_config_path
from srl_gym.emg_kernels import torque_share_select, torque_share_step
from srl_gym.errors import ConfigError
from srl_gym.fastmath import clip
from srl_gym.human import SIDE_SUFFIX, SIDES, TRUNK_JOINTS, Human

_MIRRORED_MIDLINE = ("lumbar_bend", "lumbar_rot")  # a left-side muscle acts in the opposite direction


def muscle_component(M: np.ndarray, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(joint indices, muscle indices) of the joints and muscles coupled to ``joints`` through M's sparsity: the
    connected component of the joint-muscle graph. The static optimisation separates over components, so solving a
    component alone gives exactly the full problem's activations when the other joints' torques are zero."""
    J = set(int(j) for j in joints)
    while True:
        mus = np.flatnonzero((M[sorted(J)] != 0).any(axis=0))
        grown = set(np.flatnonzero((M[:, mus] != 0).any(axis=1)).tolist()) | J
        if grown == J:
            return np.array(sorted(J)), mus
        J = grown


class EMGProxy:
    """Muscle-group activations from the joint torques of one :class:`Human`.

    ``joints`` (names of ``human.joints``) restricts the proxy to those joints and every muscle coupled to them
    (:func:`muscle_component`): ``joint_names`` / ``muscle_names`` are then that component's, ``activations`` takes
    its torques, and the activations equal the full proxy's for the same torques (zero elsewhere)."""

    def __init__(self, human: Human, table: str | os.PathLike = "muscles", joints: tuple[str, ...] | None = None):
        data = load_yaml(resolve_config_path(table, "human"))
        self.joint_names = tuple(human.joints)
        jidx = {n: i for i, n in enumerate(self.joint_names)}
        cols, names = [], []

        def column(spec: dict, side: str | None, name: str) -> np.ndarray:
            col = np.zeros(len(self.joint_names))
            for base, pair in spec.items():
                if not (isinstance(pair, list) and len(pair) == 2 and pair[0] in (-1, 1) and 0 < pair[1] <= 1):
                    raise ConfigError(f"{table}: {name}.{base} must be [sign (+1/-1), share in (0, 1]], got {pair!r}")
                sign, share = pair
                midline = base in TRUNK_JOINTS
                jn = base if midline or side is None else base + SIDE_SUFFIX[side]
                if jn not in jidx:
                    raise ConfigError(f"{table}: muscle {name} acts on unknown joint {base!r}")
                if midline and side == "left" and base in _MIRRORED_MIDLINE:
                    sign = -sign
                j = human.joints[jn]
                mvc = j.torque_limits[1] if sign > 0 else j.torque_limits[0]
                col[jidx[jn]] = sign * share * mvc
            return col

        for name, spec in (data.get("per_side") or {}).items():
            for side in SIDES:
                names.append(name + SIDE_SUFFIX[side])
                cols.append(column(spec, side, name))
        for name, spec in (data.get("midline") or {}).items():
            names.append(name)
            cols.append(column(spec, None, name))
        self.muscle_names = tuple(names)
        self.M = np.stack(cols, axis=1)  # (n_joints, n_muscles)  [N m per unit activation]
        for j, jn in enumerate(self.joint_names):
            if not (self.M[j] > 0).any() or not (self.M[j] < 0).any():
                raise ConfigError(f"{table}: joint {jn} needs muscles acting in both directions")
        # a small ridge on the dual Hessian (the soft-equality form of the problem: the torque residual
        # stays below 1e-6 of the torque) keeps Newton steps well conditioned when few groups are active; it is the
        # whole body's, also for a restricted proxy, so that both solve the same problem
        self._ridge = 1e-7 * float(np.trace(self.M @ self.M.T)) / len(self.M)
        if joints is not None:
            unknown = [j for j in joints if j not in jidx]
            if unknown or not joints:
                raise ValueError(f"EMGProxy: joints must be a non-empty subset of the human's joints "
                                 f"{list(self.joint_names)}, got unknown {unknown or list(joints)}")
            rows, mus = muscle_component(self.M, np.array([jidx[j] for j in joints]))
            self.joint_names = tuple(self.joint_names[i] for i in rows)
            self.muscle_names = tuple(self.muscle_names[m] for m in mus)
            self.M = self.M[np.ix_(rows, mus)]
        self.M = np.ascontiguousarray(self.M)
        self._lam = np.zeros(len(self.joint_names))
        self._active = np.zeros(self.M.shape[1], dtype=bool)  # the last solve's active set {M^T lam >= 0}
        self._has_active = False  # False until the first single solve after a reset (a cold start)
        self._outer = np.einsum("jm,km->mjk", self.M, self.M).reshape(self.M.shape[1], -1)

    def index(self, name: str) -> int:
        return self.muscle_names.index(name)

    def reset(self) -> None:
        """Forget the warm start (call at an episode start: the next single solve starts cold, so a reseeded episode
        repeats bit for bit)."""
        self._lam = np.zeros(len(self.joint_names))
        self._has_active = False

    def torque_vector(self, torques: dict[str, float]) -> np.ndarray:
        """The proxy's joint-torque vector with ``torques`` (joint name -> N m) filled in and zero elsewhere."""
        tau = np.zeros(len(self.joint_names))
        for k, v in torques.items():
            tau[self.joint_names.index(k)] = v
        return tau

    def activations(self, tau: np.ndarray, tol: float = 1e-8, max_iter: int = 50) -> np.ndarray:
        """Activations (..., n_muscles) in [0, 1] for joint torques tau (..., n_joints) [N m].

        A single torque vector warm-starts from the previous call (env steps); a batch (offline
        analysis over time) is solved in one vectorised iteration.
        """
        return np.minimum(self._unclipped(tau, tol, max_iter), 1.0)

    def step_activations(self, tau: np.ndarray, tol: float = 1e-8, max_iter: int = 50) -> np.ndarray:
        """:meth:`activations` of one finite 1-D float torque vector (the env step's path: only its length and
        finiteness are checked)."""
        if len(tau) != len(self.M):  # the compiled solve reads len(M) torques: a shorter vector must not pass
            raise ValueError(f"expected {len(self.M)} joint torques, got {len(tau)}")
        if not math.isfinite(float(tau.sum())):
            raise ValueError("joint torques contain NaN or inf")
        return clip(self._single(tau, tol, max_iter), 0.0, 1.0)

    def step_selected(self, tau: np.ndarray, cols: np.ndarray, full: np.ndarray, mus: np.ndarray,
                      tol: float = 1e-8, max_iter: int = 50) -> np.ndarray:
        """:meth:`step_activations` of the joint vector ``full`` with ``tau`` at ``cols`` (int64; ``full``'s other
        entries zero), restricted to the muscles ``mus`` (int64), in one compiled call
        (`srl_gym.emg_kernels.torque_share_select`; the same values)."""
        tau = np.asarray(tau, dtype=np.float64)
        if tau.shape != (len(cols),):
            raise ValueError(f"expected {len(cols)} joint torques, got shape {tau.shape}")
        try:
            a = torque_share_select(self.M, tau, cols, full, mus, self._lam, self._active, self._has_active,
                                    self._ridge, tol, max_iter)
        except ValueError as e:
            raise ValueError(f"{e}: {np.asarray(tau).tolist()}") from None
        self._has_active = True
        return a

    def _single(self, tau: np.ndarray, tol: float, max_iter: int) -> np.ndarray:
        """M^T lam of one torque vector, warm-started from the previous single solve's dual point and active set
        (`srl_gym.emg_kernels.torque_share_step`: active-set steps, else the safeguarded Newton iteration); the
        new dual point and active set are kept for the next call."""
        z = torque_share_step(self.M, tau, self._lam, self._active, self._has_active, self._ridge, tol, max_iter)
        self._has_active = True
        return z

    def _unclipped(self, tau: np.ndarray, tol: float = 1e-8, max_iter: int = 50) -> np.ndarray:
        """The static-optimisation activations before the clip at 1 (a group above 1 is asked for more than its
        share of the MVC torque)."""
        tau = np.asarray(tau, dtype=float)
        if tau.ndim == 0:
            raise ValueError(f"expected {len(self.joint_names)} joint torques, got a scalar")
        if tau.shape[-1] != len(self.joint_names):
            raise ValueError(f"expected {len(self.joint_names)} joint torques, got {tau.shape[-1]}")
        if not np.isfinite(tau).all():
            raise ValueError("joint torques contain NaN or inf")
        if tau.ndim == 1:
            return np.maximum(self._single(tau, tol, max_iter), 0.0)
        T = tau.reshape(-1, tau.shape[-1])
        lam = self._solve(T, np.zeros_like(T), tol, max_iter)
        a = np.maximum(lam @ self.M, 0.0)
        return a.reshape(tau.shape[:-1] + (len(self.muscle_names),))

    def _solve(self, T: np.ndarray, lam: np.ndarray, tol: float, max_iter: int) -> np.ndarray:
        """Semismooth Newton ascent on the dual with backtracking, batched over the rows of T that have
        not converged."""
        M, MT = self.M, self.M.T
        J = len(M)
        eye = self._ridge * np.eye(J)
        scale = tol * np.maximum(np.abs(T).max(axis=1), 1.0)
        lam = lam.copy()
        rows = np.arange(len(T))
        for _ in range(max_iter):
            Tr, lr = T[rows], lam[rows]
            z = lr @ M
            a = np.maximum(z, 0.0)
            g = Tr - a @ MT - self._ridge * lr
            open_ = np.abs(g).max(axis=1) > scale[rows]
            if not open_.any():
                break
            rows, Tr, lr, z, a, g = rows[open_], Tr[open_], lr[open_], z[open_], a[open_], g[open_]
            # H = M diag(active) M^T per row: one product with the outer products of M's columns
            H = ((z >= 0).astype(float) @ self._outer).reshape(len(rows), J, J) + eye  # z = 0 counts as active
            step = np.linalg.solve(H, g[..., None])[..., 0]
            r = self._ridge
            d0 = np.einsum("nj,nj->n", lr, Tr) - 0.5 * np.einsum("nm,nm->n", a, a) - 0.5 * r * np.einsum(
                "nj,nj->n", lr, lr)
            t = np.ones(len(rows))
            for _ in range(40):  # backtracking on the concave dual (full steps almost always pass)
                cand = lr + t[:, None] * step
                ac = np.maximum(cand @ M, 0.0)
                d1 = (np.einsum("nj,nj->n", cand, Tr) - 0.5 * np.einsum("nm,nm->n", ac, ac)
                      - 0.5 * r * np.einsum("nj,nj->n", cand, cand))
                bad = d1 < d0 - 1e-12 * np.abs(d0)
                if not bad.any():
                    break
                t = np.where(bad, 0.5 * t, t)
            stalled = t < 1e-9  # no ascent left at round-off level: the row is at its optimum
            lam[rows] = np.where(stalled[:, None], lr, lr + t[:, None] * step)
            scale[rows[stalled]] = np.inf
        return lam

    def as_dict(self, a: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.muscle_names, a)}


# ------------------------------------------------------------------------------ the common EMG-model contract
EMG_MODELS = ("torque_share", "musculoskeletal")


def _as_joint_list(human: Human, joints) -> tuple[str, ...] | None:
    if joints is None:
        return None
    joints = (joints,) if isinstance(joints, str) else tuple(joints)
    for j in joints:
        if j not in human.joints:
            raise ValueError(f"unknown human joint {j!r}; allowed: {', '.join(human.joints)}")
    if len(set(joints)) != len(joints):
        raise ValueError(f"joints must not repeat, got {list(joints)}")
    return joints


class TorqueShareEMG:
    """The torque-share proxy (:class:`EMGProxy`) behind the contract of :func:`make_emg_proxy`.

    ``activations(tau, q=None, qd=None) -> (a, reserve)``: ``tau`` holds the torques of ``joint_names`` (the
    other human joints get zero torque); ``q``/``qd`` are accepted for the common contract and ignored (the
    model has no posture dependence). ``reserve`` [N m] is the torque the saturated groups would have had to
    add above their MVC share (M (a_unclipped - a)), zero when no group saturates."""

    model = "torque_share"

    def __init__(self, human: Human, joints=None, table: str | os.PathLike = "muscles"):
        self.human = human
        self.proxy = EMGProxy(human, table)
        self._table = table
        self.joint_names = _as_joint_list(human, joints) or self.proxy.joint_names
        self._idx = np.array([self.proxy.joint_names.index(j) for j in self.joint_names])
        self.muscle_names = self.proxy.muscle_names

    def activations(self, tau, q=None, qd=None) -> tuple[np.ndarray, np.ndarray]:
        tau = np.asarray(tau, dtype=float)
        J = len(self.joint_names)
        if tau.ndim == 0 or tau.shape[-1] != J:
            raise ValueError(f"tau must have shape (..., {J}) for the joints {', '.join(self.joint_names)}; "
                             f"got shape {tau.shape}")
        for name, x in (("q", q), ("qd", qd)):
            if x is not None and np.shape(x) != tau.shape:
                raise ValueError(f"{name} must have the shape of tau {tau.shape}, got {np.shape(x)}")
        full = np.zeros(tau.shape[:-1] + (len(self.proxy.joint_names),))
        full[..., self._idx] = tau
        raw = self.proxy._unclipped(full)
        a = np.minimum(raw, 1.0)
        reserve = ((raw - a) @ self.proxy.M.T)[..., self._idx]
        return a, reserve

    def reset(self) -> None:
        self.proxy.reset()

    def twin(self) -> TorqueShareEMG:
        """A second proxy of the same model with its own warm start (e.g. for the unassisted reference)."""
        return TorqueShareEMG(self.human, self.joint_names, self._table)

    def index(self, name: str) -> int:
        return self.muscle_names.index(name)

    def as_dict(self, a: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.muscle_names, a)}


def make_emg_proxy(human: Human, model: str = "torque_share", joints=None, **kwargs):
    """The EMG proxy the envs use: ``model`` = ``"torque_share"`` (fixed shares of joint MVC, :class:`EMGProxy`)
    or ``"musculoskeletal"`` (static optimisation over MyoSuite's MyoLeg / MyoArm geometry,
    :mod:`srl_gym.musculoskeletal`). ``joints``: the human joints whose torques (and angles, velocities) the
    caller passes, in its order (default: every joint the model covers).

    Both return an object with ``joint_names``, ``muscle_names``, ``index(name)``, ``as_dict(a)``, ``reset()``,
    ``twin()`` and ``activations(tau, q=None, qd=None) -> (a, reserve)`` for one sample (warm-started) or a batch
    ``(..., n_joints)``; the musculoskeletal model needs ``q`` [rad] and uses ``qd`` [rad/s] for its
    force-velocity curve when given. Muscle keys are shared where both models have the muscle."""
    if model == "torque_share":
        return TorqueShareEMG(human, joints, **kwargs)
    if model == "musculoskeletal":
        from srl_gym.musculoskeletal import MusculoskeletalProxy

        return MusculoskeletalProxy(human, _as_joint_list(human, joints), **kwargs)
    raise ValueError(f"emg model = {model!r}; allowed: {', '.join(EMG_MODELS)}")
