"""Offscreen rendering helpers (headless: ``MUJOCO_GL=egl`` with Mesa, or ``osmesa``)."""

from __future__ import annotations

import os
import sys


def ensure_headless_gl() -> None:
    """Pick EGL for offscreen rendering when no display is available and the user chose nothing.

    Must run before ``mujoco`` is imported for the first time to take effect.
    """
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY") and sys.platform.startswith("linux"):
        os.environ["MUJOCO_GL"] = "egl"
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


def render_cameras(model, data, cameras, width: int = 480, height: int = 480):
    """RGB images (height, width, 3) uint8 of ``data`` from each named camera, as a list."""
    import mujoco

    images = []
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        for cam in cameras:
            renderer.update_scene(data, camera=cam)
            images.append(renderer.render().copy())
    return images
