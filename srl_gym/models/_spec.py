"""Small helpers over ``mujoco.MjSpec`` (checked against mujoco 4.0.1). Only ``srl_gym.models`` uses them."""

from __future__ import annotations

import mujoco
import numpy as np

# Collision bits: the world (floor, props) collides with the human and the SRL; the human and the
# SRL do not collide with themselves or with each other (documented in docs/paper_mapping.md).
WORLD_CONTYPE, WORLD_CONAFFINITY = 1, 1
HUMAN_CONTYPE, HUMAN_CONAFFINITY = 2, 1
SRL_CONTYPE, SRL_CONAFFINITY = 4, 1

GEOM = mujoco.mjtGeom


def new_spec(name: str, timestep: float) -> mujoco.MjSpec:
    """An empty spec with the suite's conventions: radians, ``timestep`` [s], the implicit-fast integrator."""
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.degree = False
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    return spec


def set_inertial(body: mujoco.MjsBody, mass: float, com: np.ndarray, inertia: np.ndarray) -> None:
    """Give ``body`` an explicit inertial: mass [kg], CoM [m] and 3x3 (or diagonal) inertia about the CoM."""
    I = np.asarray(inertia, dtype=float)
    if I.ndim == 1:
        I = np.diag(I)
    body.explicitinertial = True
    body.mass = float(mass)
    body.ipos = np.asarray(com, dtype=float)
    body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]


def add_visual_geom(body: mujoco.MjsBody, name: str, contype: int, conaffinity: int, **kw) -> mujoco.MjsGeom:
    """A named, massless geom (masses come from the explicit inertials)."""
    g = body.add_geom(name=name, **kw)
    g.mass = 0.0
    g.density = 0.0
    g.contype = contype
    g.conaffinity = conaffinity
    return g


def quat_axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation by ``angle`` about unit ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return np.array([np.cos(angle / 2), *(np.sin(angle / 2) * a)])
