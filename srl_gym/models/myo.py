"""MyoSuite musculoskeletal models from the installed ``myo-sim`` package, pruned for static optimisation.

Used by :mod:`srl_gym.musculoskeletal` (the musculoskeletal EMG proxy); checked against myo-sim 0.2.3 and
mujoco 4.0.1. Everything comes from the installed package's XML files at run time (nothing is downloaded).

Pruning keeps the kinematic tree, the equality constraints (the knee's and the shoulder girdle's coupled
coordinates) and the wrapping geometry unchanged, so muscle lengths and moment arms are those of the full
model; it only drops what static optimisation never reads: muscles (and their tendons) that cross none of the
coordinates the proxy uses, passive ligament tendons, sensors, contact pairs/excludes, and the sites no kept
tendon's path uses (MyoLeg keeps 324 of 1,060, MyoArm 362 of 1,169: ``mj_kinematics`` places every site, so
this more than halves its cost per solve). Every kept muscle's parameters (``gainprm``, ``lengthrange``) are
copied unchanged, and the pruned model's tendon lengths and Jacobians are checked equal to those before the
site pruning at a few postures.

Deleting ~800 sites one by one from an ``MjSpec`` takes seconds, so a pruned model is written once to an on-disk
cache (MuJoCo's binary MJB format) and loaded from there by later processes: ``$SRL_GYM_CACHE/myo`` (default
``~/.cache/srl_gym/myo``; ``SRL_GYM_CACHE=off`` disables it). The file name carries a hash of the mujoco and
myo-sim versions, the model name, the coordinates and this module's source, so any change rebuilds it; an
unreadable or unwritable cache only costs the rebuild.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import tempfile
import warnings
from pathlib import Path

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


CACHE_ENV = "SRL_GYM_CACHE"


def model_cache_dir() -> Path | None:
    """Where pruned models are cached (``$SRL_GYM_CACHE/myo``, default ``~/.cache/srl_gym/myo``), or None when
    ``SRL_GYM_CACHE=off``."""
    root = os.environ.get(CACHE_ENV, "")
    if root.lower() == "off":
        return None
    return Path(root or Path.home() / ".cache" / "srl_gym") / "myo"


def _cache_path(name: str, coordinates: tuple[str, ...]) -> Path | None:
    folder = model_cache_dir()
    if folder is None:
        return None
    h = hashlib.sha256()
    for part in (mujoco.__version__, myo_sim_version(), name, "|".join(coordinates)):
        h.update(part.encode() + b"\0")
    h.update(Path(__file__).read_bytes())
    return folder / f"{name}-{h.hexdigest()[:24]}.mjb"


@functools.lru_cache(maxsize=8)
def load_myo_model(name: str, coordinates: tuple[str, ...]) -> mujoco.MjModel:
    """The MyoSuite model ``name`` (a ``myo_sim.load`` registry name, e.g. ``"myolegs"``, ``"myoarm_r"``) with
    only the muscles that cross one of ``coordinates`` (MyoSuite joint names) or a coordinate coupled to one by an
    equality constraint, and only the sites their paths use. Built once per machine (on-disk cache, see the module
    docstring), loaded once per process and shared (read-only; every user makes its own ``MjData``)."""
    path = _cache_path(name, coordinates)
    if path is not None and path.is_file():
        try:
            return mujoco.MjModel.from_binary_path(str(path))
        except Exception:  # a truncated or foreign file: rebuild it
            pass
    model = _build_myo_model(name, coordinates)
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".mjb.tmp")
            os.close(fd)
            mujoco.mj_saveModel(model, tmp, None)
            os.replace(tmp, path)  # atomic: a concurrent reader sees the old file or the whole new one
        except OSError:
            pass
    return model


def _used_sites(model: mujoco.MjModel) -> set[int]:
    """Sites on a tendon path: wrap points and the side sites of wrapping geoms."""
    used = set()
    for i in range(model.nwrap):
        t = int(model.wrap_type[i])
        if t == mujoco.mjtWrap.mjWRAP_SITE:
            used.add(int(model.wrap_objid[i]))
        elif t in (mujoco.mjtWrap.mjWRAP_SPHERE, mujoco.mjtWrap.mjWRAP_CYLINDER) and model.wrap_prm[i] >= 0:
            used.add(int(model.wrap_prm[i]))
    return used


def _tendon_state(model: mujoco.MjModel, n_postures: int = 4) -> list[tuple[np.ndarray, np.ndarray]]:
    """(ten_length, ten_J) at a few fixed postures spread over the hinge ranges."""
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    hinge = np.flatnonzero((model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE) & model.jnt_limited)
    out = []
    for _ in range(n_postures):
        data.qpos[:] = model.qpos0
        lo, hi = model.jnt_range[hinge, 0], model.jnt_range[hinge, 1]
        data.qpos[model.jnt_qposadr[hinge]] = lo + rng.uniform(0.2, 0.8, len(hinge)) * (hi - lo)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_tendon(model, data)
        out.append((data.ten_length.copy(), data.ten_J.copy()))
    return out


def _build_myo_model(name: str, coordinates: tuple[str, ...]) -> mujoco.MjModel:
    """Compile and prune ``name`` (see :func:`load_myo_model`)."""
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
    # the sites no kept tendon uses (markers, the pruned muscles' path points): mj_kinematics places every site
    used = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i) for i in _used_sites(model)}
    if model.neq and np.any(model.eq_objtype == mujoco.mjtObj.mjOBJ_SITE):
        used |= {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, int(i))
                 for k in np.flatnonzero(model.eq_objtype == mujoco.mjtObj.mjOBJ_SITE)
                 for i in (model.eq_obj1id[k], model.eq_obj2id[k]) if i >= 0}
    before = _tendon_state(model)
    for site in [s for s in spec.sites if s.name and s.name not in used]:
        spec.delete(site)
    pruned = _compile(spec)
    for (l0, j0), (l1, j1) in zip(before, _tendon_state(pruned)):
        if not (np.array_equal(l0, l1) and np.array_equal(j0, j1)):
            raise ConfigError(f"pruning the sites of the myo-sim model {name!r} changed its tendon paths")
    return pruned
