"""``python -m srl_gym.gallery``: one rendered frame of every registered id, side by side (issue 20 item 8).

Each env runs its scripted controller (`srl_gym.policy.scripted_controller`) from ``reset(seed=0)`` for
``fraction`` of its registered episode length, then renders its default camera; the frames are tiled four per row
with the id written on each. ``docs/gallery.png`` is this command's output.
"""

from __future__ import annotations

import argparse

from srl_gym.rendering import ensure_headless_gl

ensure_headless_gl()

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import srl_gym  # noqa: E402,F401
from srl_gym.errors import run_cli  # noqa: E402
from srl_gym.registration import ENVS  # noqa: E402


def frame(env_id: str, width: int = 320, height: int = 240, fraction: float = 0.4) -> np.ndarray:
    """The (height, width, 3) frame of ``env_id`` after ``fraction`` of an episode under its scripted controller."""
    from srl_gym.policy import scripted_controller

    env = gym.make(env_id, render_mode="rgb_array", width=width, height=height)
    try:
        obs, _ = env.reset(seed=0)
        policy = scripted_controller(env)
        if hasattr(policy, "reset"):
            policy.reset()
        for _ in range(int(fraction * ENVS[env_id][1])):
            action, _ = policy.predict(obs, deterministic=True)
            obs, _, term, trunc, _ = env.step(action)
            if term or trunc:
                break
        return env.render()
    finally:
        env.close()


def gallery(ids: list[str] | None = None, width: int = 320, height: int = 240, columns: int = 4):
    """A PIL image: the frames of ``ids`` (default: every registered id) tiled ``columns`` per row, each labelled."""
    from PIL import Image, ImageDraw

    ids = list(ENVS) if ids is None else list(ids)
    rows = -(-len(ids) // columns)
    sheet = Image.new("RGB", (columns * width, rows * height), "white")
    draw = ImageDraw.Draw(sheet)
    for k, env_id in enumerate(ids):
        x, y = (k % columns) * width, (k // columns) * height
        sheet.paste(Image.fromarray(frame(env_id, width, height)), (x, y))
        draw.rectangle([x, y, x + 7 * len(env_id) + 8, y + 16], fill=(255, 255, 255))
        draw.text((x + 4, y + 3), env_id, fill=(0, 0, 0))
    return sheet


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m srl_gym.gallery", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/gallery.png", help="PNG to write")
    ap.add_argument("--width", type=int, default=320, help="width of one frame [px]")
    ap.add_argument("--height", type=int, default=240, help="height of one frame [px]")
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error")
    args = ap.parse_args(argv)
    return run_cli(lambda: _run(args), args.debug)


def _run(args) -> int:
    gallery(width=args.width, height=args.height).save(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
