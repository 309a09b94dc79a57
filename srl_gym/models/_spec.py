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


def add_room(spec: mujoco.MjSpec, floor_size: tuple[float, float] = (3.0, 3.0), contype: int = 0,
             conaffinity: int = 0, floor_z: float = 0.0, track_com: bool = False, **floor_kw) -> mujoco.MjsGeom:
    """The look every scene shares (issue 20 item 8): a gradient sky, a checkered floor plane named ``floor``
    (``contype``/``conaffinity`` and ``floor_kw`` as the scene's physics needs; 0/0 = only drawn) and a key and a fill
    light (the key light follows the model's CoM with ``track_com``). Nothing here has mass."""
    spec.add_texture(name="floor_tex", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=[0.82, 0.82, 0.80],
                     rgb2=[0.68, 0.70, 0.72], width=512, height=512)
    spec.add_texture(name="sky_tex", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.75, 0.82, 0.9],
                     rgb2=[0.25, 0.3, 0.38], width=256, height=256)
    mat = spec.add_material(name="floor_mat", texrepeat=[8, 8], reflectance=0.05)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor_tex"
    wb = spec.worldbody
    floor = add_visual_geom(wb, "floor", contype, conaffinity, type=mujoco.mjtGeom.mjGEOM_PLANE,
                            size=[floor_size[0], floor_size[1], 0.1], material="floor_mat", pos=[0, 0, floor_z],
                            **floor_kw)
    key = dict(mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM) if track_com else {}
    wb.add_light(name="key", pos=[1.5, -2.0, 3.5], dir=[-0.4, 0.5, -1.0], diffuse=[0.8, 0.8, 0.8],
                 castshadow=True, **key)
    wb.add_light(name="fill", pos=[-2.0, 2.0, 3.0], dir=[0.5, -0.5, -1.0], diffuse=[0.35, 0.35, 0.35],
                 castshadow=False)
    return floor
