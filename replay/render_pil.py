"""The replay view drawn with PIL, for export and headless checks.

Same projection and colours as the Tk window (`replay.view3d`, `replay.scene`), so an
exported frame shows what the window shows.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from PIL import Image, ImageDraw

from iaso.skeleton import BONES
from replay.scene import (
    BACKGROUND,
    GRID_COLOUR,
    bone_colours,
    bone_segments,
    joint_colours,
    phase_colour,
)
from replay.timeline import phase_spans
from replay.view3d import OrbitView

FloatArray = npt.NDArray[np.float64]
JOINT_RADIUS_PX = 3
BONE_WIDTH_PX = 3
MIN_VISIBILITY = 0.5


def _finite(*xy: float) -> bool:
    return bool(np.isfinite(xy).all())


def draw_stickman(draw: ImageDraw.ImageDraw, view: OrbitView, points: FloatArray,
                  grid: FloatArray) -> None:
    """Floor grid (G, 2, 3), bones and joints of ``points`` (33, 3), Z-up, onto ``draw``."""
    for (x0, y0), (x1, y1) in view.project(grid):
        draw.line((x0, y0, x1, y1), fill=GRID_COLOUR, width=1)
    screen = view.project(points)
    for ((x0, y0), (x1, y1)), colour in zip(bone_segments(screen), bone_colours(), strict=True):
        if _finite(x0, y0, x1, y1):
            draw.line((x0, y0, x1, y1), fill=colour, width=BONE_WIDTH_PX)
    r = JOINT_RADIUS_PX
    for (x, y), colour in zip(screen, joint_colours(), strict=True):
        if _finite(x, y):
            draw.ellipse((x - r, y - r, x + r, y + r), fill=colour)


def render_3d(view: OrbitView, points: FloatArray, grid: FloatArray) -> Image.Image:
    """An RGB image of ``view.width`` x ``view.height`` with the stickman."""
    img = Image.new("RGB", (view.width, view.height), BACKGROUND)
    draw_stickman(ImageDraw.Draw(img), view, points, grid)
    return img


def draw_pose2d(img: Image.Image, keypoints: FloatArray | None, scale: float,
                min_visibility: float = MIN_VISIBILITY) -> None:
    """The 2D skeleton ``keypoints`` (33, 3: px, px, visibility, in source pixels) onto
    ``img``, which is the source frame resized by ``scale``."""
    if keypoints is None:
        return
    draw = ImageDraw.Draw(img)
    kp = np.asarray(keypoints, dtype=float)
    ok = np.isfinite(kp).all(axis=1) & (np.nan_to_num(kp[:, 2]) >= min_visibility)
    xy = kp[:, :2] * scale
    for (a, b), colour in zip(BONES, bone_colours(), strict=True):
        if ok[a] and ok[b]:
            draw.line((*xy[a], *xy[b]), fill=colour, width=2)
    for i, colour in enumerate(joint_colours()):
        if ok[i]:
            x, y = xy[i]
            draw.ellipse((x - 2, y - 2, x + 2, y + 2), fill=colour)


def camera_panel(frame_bgr: npt.NDArray[np.uint8] | None, size: tuple[int, int],
                 keypoints: FloatArray | None, scale: float, note: str = "") -> Image.Image:
    """A camera picture (BGR, already resized by ``scale``) with its 2D skeleton, letterboxed
    into ``size``; grey with ``note`` when there is no picture."""
    panel = Image.new("RGB", size, "#202020")
    if frame_bgr is None:
        ImageDraw.Draw(panel).text((8, 8), note or "no frame", fill="#f0f0f0")
        return panel
    img = Image.fromarray(np.ascontiguousarray(frame_bgr[..., ::-1]))
    draw_pose2d(img, keypoints, scale)
    img.thumbnail(size)
    panel.paste(img, ((size[0] - img.width) // 2, (size[1] - img.height) // 2))
    return panel


def phase_strip(phases: list[str] | None, time_s: FloatArray, index: int,
                size: tuple[int, int]) -> Image.Image:
    """The timeline bar: coloured TUG phases (when known) and a cursor at ``index``."""
    w, h = size
    img = Image.new("RGB", size, "#f4f4f4")
    draw = ImageDraw.Draw(img)
    n = len(time_s)
    x_of = (lambda i: w * i / max(1, n - 1)) if n > 1 else (lambda i: 0.0)
    for span in phase_spans(phases or [], time_s):
        draw.rectangle((x_of(span.start), 0, x_of(span.end + 1), h), fill=phase_colour(span.phase))
    x = x_of(index)
    draw.line((x, 0, x, h), fill="#000000", width=2)
    return img
