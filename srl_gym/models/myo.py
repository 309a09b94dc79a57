"""MyoSuite musculoskeletal models from the installed ``myo-sim`` package, pruned for static optimisation.

Used by :mod:`srl_gym.musculoskeletal` (the musculoskeletal EMG proxy); checked against myo-sim 0.2.3 and
mujoco 4.0.1. Everything comes from the installed package's XML files at run time (nothing is downloaded).

Pruning keeps the kinematic tree, the equality constraints (the knee's and the shoulder girdle's coupled
coordinates) and the wrapping geometry unchanged, so muscle lengths and moment arms are those of the full
model; it only drops what static optimisation never reads: muscles (and their tendons) that cross none of the
coordinates the proxy uses, passive ligament tendons, sensors and contact pairs/excludes. Every kept muscle's
parameters (``gainprm``, ``lengthrange``) are copied unchanged.
"""

from __future__ import annotations

import contextlib
import functools
import warnings

import mujoco
import numpy as np

from srl_gym.errors import ConfigError


def _myo_sim():
    try:
        import myo_sim
    except ImportError as exc:  # a dependency of srl-gym; only a broken install lacks it
        raise ConfigError("the musculoskeletal EMG model needs the 'myo-sim' package: pip install myo-sim") from exc
    return myo_sim


def myo_sim_version() -> str:
    return str(_myo_sim().__version__)


@contextlib.contextmanager
def _quiet():
    """myo-sim attaches sub-specs with an empty prefix: MuJoCo warns (C handler and a UserWarning) that such a spec
    may not save to XML correctly, which does not concern a model that is only compiled."""
    prev = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: None)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*empty prefix.*", category=UserWarning)
            yield
    finally:
        mujoco.set_mju_user_warning(prev)


def _load_spec(name: str) -> mujoco.MjSpec:
    myo_sim = _myo_sim()
    with _quiet():
        try:
            return myo_sim.load_spec(name)
        except ValueError as exc:
            raise ConfigError(f"myo-sim has no model {name!r}: {exc}") from exc


def _compile(spec: mujoco.MjSpec) -> mujoco.MjModel:
    with _quiet():
        return spec.compile()


def _crossing_muscles(model: mujoco.MjModel, dofs: set[int], n_postures: int = 8, tol: float = 1e-6) -> set[str]:
    """Muscles whose length changes with one of ``dofs`` (|dL/dq| > ``tol`` m/rad at one of a few fixed postures
    spread over the joint ranges). The tendon Jacobian's sparsity pattern cannot tell: it spans every ancestor
    dof of the path's bodies."""
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    rows = np.repeat(np.arange(model.ntendon), model.ten_J_rownnz)
    cols = np.array(sorted(dofs))
    crossing = np.zeros(model.ntendon, dtype=bool)
    hinge = np.flatnonzero((model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE) & model.jnt_limited)
    for _ in range(n_postures):
        data.qpos[:] = model.qpos0
        lo, hi = model.jnt_range[hinge, 0], model.jnt_range[hinge, 1]
        data.qpos[model.jnt_qposadr[hinge]] = lo + rng.uniform(0.2, 0.8, len(hinge)) * (hi - lo)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_tendon(model, data)
        J = np.zeros((model.ntendon, model.nv))
        J[rows, model.ten_J_colind] = data.ten_J
        crossing |= (np.abs(J[:, cols]) > tol).any(axis=1)
    out = set()
    for u in range(model.nu):
        if model.actuator_trntype[u] == mujoco.mjtTrn.mjTRN_TENDON and crossing[model.actuator_trnid[u, 0]]:
            out.add(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, u))
    return out


@functools.lru_cache(maxsize=8)
def load_myo_model(name: str, coordinates: tuple[str, ...]) -> mujoco.MjModel:
    """The MyoSuite model ``name`` (a ``myo_sim.load`` registry name, e.g. ``"myolegs"``, ``"myoarm_r"``) with
    only the muscles that cross one of ``coordinates`` (MyoSuite joint names) or a coordinate coupled to one by an
    equality constraint. Compiled once per process and shared (read-only; every user makes its own ``MjData``)."""
    spec = _load_spec(name)
    full = _compile(spec)
    jid = {}
    for c in coordinates:
        j = mujoco.mj_name2id(full, mujoco.mjtObj.mjOBJ_JOINT, c)
        if j < 0:
            raise ConfigError(f"myo-sim model {name!r} has no joint {c!r}")
        jid[c] = j
    used = set(jid.values())
    for e in range(full.neq):  # coordinates driven by a used one (knee translations, patella, scapula)
        if full.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT and full.eq_obj2id[e] in used:
            used.add(int(full.eq_obj1id[e]))
    dofs = {int(full.jnt_dofadr[j]) for j in used}
    keep = _crossing_muscles(full, dofs)
    for a in list(spec.actuators):
        if a.name not in keep:
            spec.delete(a)
    kept_tendons = {a.target for a in spec.actuators}
    for t in list(spec.tendons):
        if t.name not in kept_tendons:
            spec.delete(t)
    for seq in (spec.sensors, spec.pairs, spec.excludes):
        for el in list(seq):
            spec.delete(el)
    model = _compile(spec)
    # the kept muscles must be bit-for-bit those of the full model (pruning touches no parameter)
    for u in range(model.nu):
        n = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, u)
        f = mujoco.mj_name2id(full, mujoco.mjtObj.mjOBJ_ACTUATOR, n)
        if not (np.array_equal(model.actuator_gainprm[u], full.actuator_gainprm[f])
                and np.array_equal(model.actuator_lengthrange[u], full.actuator_lengthrange[f])):
            raise ConfigError(f"pruning the myo-sim model {name!r} changed the parameters of muscle {n!r}")
    return model
