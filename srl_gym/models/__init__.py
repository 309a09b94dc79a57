"""MuJoCo model builders: the only package that touches ``mujoco.MjSpec`` (checked against mujoco 4.0.1)."""

from srl_gym.models.scene import CAMERAS, TASKS, Scene, build_scene, make_scene, model_hash

__all__ = ["CAMERAS", "TASKS", "Scene", "build_scene", "make_scene", "model_hash"]
