"""``iaso replay SESSION --export out.mp4|out.gif``: the replay view rendered headless."""

from __future__ import annotations

import logging
from contextlib import ExitStack
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from iaso.errors import RecordingError, UsageError
from iaso.privacy import make_output_dir, output_file
from iaso.progress import Report, no_progress
from replay.angles_text import angle_lines
from replay.render_pil import camera_panel, phase_strip, render_3d
from replay.scene import floor_grid
from replay.session_data import ReplayData
from replay.videos import VideoFrames
from replay.view3d import Bounds, OrbitView

log = logging.getLogger(__name__)
GIF_MAX_FPS = 15.0
BAR_H = 40


def _mono_font() -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    """A monospace font for the angle table (DejaVu Sans Mono where installed)."""
    try:
        return ImageFont.truetype("DejaVuSansMono.ttf", 11)
    except OSError:
        return ImageFont.load_default()


class FrameComposer:
    """Draws replay frame ``index`` of ``data``: 3D view left, the current joint angles
    beside it, cameras right, bar below."""

    def __init__(self, data: ReplayData, videos: list[VideoFrames | None], *,
                 height: int = 480, view: OrbitView | None = None):
        self.data, self.videos = data, videos
        bounds = Bounds.of(data.points)
        self.view = view or OrbitView.framing(bounds, height, height)
        self.grid = floor_grid(bounds)
        self.height = height
        self.font = _mono_font()
        self.angles_width = 0
        if data.angles is not None:
            sample = "\n".join(angle_lines(np.full(data.angles.shape[1], -100.0)))
            box = ImageDraw.Draw(Image.new("RGB", (1, 1))).multiline_textbbox(
                (0, 0), sample, font=self.font, spacing=3)
            self.angles_width = box[2] + 14
        self.panel_sizes = []
        for cam in data.cameras:
            w, h = cam.size
            self.panel_sizes.append((max(2, round(height * w / max(1, h))), height))
        self.width = self.view.width + self.angles_width + sum(w for w, _ in self.panel_sizes)
        self.width += self.width % 2  # H.264 wants even sizes
        self.size = (self.width, height + BAR_H)

    def compose(self, index: int) -> Image.Image:
        d = self.data
        img = Image.new("RGB", self.size, "#ffffff")
        img.paste(render_3d(self.view, d.points[index], self.grid), (0, 0))
        x = self.view.width
        if d.angles is not None:  # a column beside the stickman
            ImageDraw.Draw(img).multiline_text(
                (x + 6, 8), "\n".join(angle_lines(d.angles[index])), fill="#303030",
                font=self.font, spacing=3)
            x += self.angles_width
        for cam, video, size in zip(d.cameras, self.videos, self.panel_sizes, strict=True):
            row = int(cam.frame_map[index])
            frame = video.get(row) if video is not None and row >= 0 else None
            kp = cam.keypoints[row] if cam.keypoints is not None and 0 <= row < len(
                cam.keypoints) else None
            scale = video.scale if video is not None else 1.0
            img.paste(camera_panel(frame, size, kp, scale, cam.problem or "no frame"), (x, 0))
            x += size[0]
        draw = ImageDraw.Draw(img)
        label = f"frame {int(d.frame[index])}   t = {d.time_s[index]:.2f} s"
        if d.posture:
            label += f"   posture: {d.posture[index] or 'unknown'}"
        if d.phases and d.phases[index]:
            label += f"   TUG phase: {d.phases[index].replace('_', ' ')}"
        draw.text((8, self.height + 4), label, fill="#000000")
        img.paste(phase_strip(d.phases, d.time_s, index, (self.width - 16, 14)),
                  (8, self.height + BAR_H - 18))
        return img


def frame_range(data: ReplayData, start_s: float | None, end_s: float | None) -> range:
    """3D frames whose time lies in [start_s, end_s] (session seconds); `UsageError` if none."""
    t = data.time_s
    lo = 0 if start_s is None else int(np.searchsorted(t, start_s, side="left"))
    hi = len(t) if end_s is None else int(np.searchsorted(t, end_s, side="right"))
    if hi <= lo:
        raise UsageError(f"--start/--end select no frames; the session spans "
                         f"{t[0]:.2f} .. {t[-1]:.2f} s")
    return range(lo, hi)


def _fps(data: ReplayData) -> float:
    dt = np.diff(data.time_s)
    dt = dt[dt > 0]
    return float(1.0 / np.median(dt)) if dt.size else 30.0


def export(data: ReplayData, out: Path, *, start_s: float | None = None,
           end_s: float | None = None, height: int = 480,
           progress: Report | None = None) -> int:
    """Render frames to ``out`` (``.mp4`` with H.264, or ``.gif``); returns frames written.
    ``progress`` (`iaso.progress`) is told of every frame rendered."""
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise UsageError(f"--export {out}: the file must end in .mp4 or .gif")
    frames = frame_range(data, start_s, end_s)
    make_output_dir(out.parent)
    with ExitStack() as stack:
        videos: list[VideoFrames | None] = []
        for cam in data.cameras:
            if cam.video_path is None:
                videos.append(None)
                continue
            box = (round(height * cam.size[0] / max(1, cam.size[1])), height)
            videos.append(stack.enter_context(VideoFrames(cam.video_path, box)))
        comp = FrameComposer(data, videos, height=height)
        write = _write_mp4 if suffix == ".mp4" else _write_gif
        try:
            with output_file(out) as tmp:  # private, and whole or not at all
                return write(comp, frames, tmp, _fps(data), progress or no_progress)
        except OSError as err:
            raise RecordingError(f"{out}: cannot write ({err.strerror or err})") from err


def _write_mp4(comp: FrameComposer, frames: range, out: Path, fps: float,
               progress: Report) -> int:
    from capture.video import VideoWriter

    t0 = comp.data.time_s[frames[0]]
    with VideoWriter(out, comp.size, fps) as writer:
        for n, i in enumerate(frames, 1):
            rgb = np.asarray(comp.compose(i))
            writer.write(rgb[..., ::-1], float(comp.data.time_s[i] - t0))
            progress(n, len(frames), "rendering")
    return len(frames)


def _write_gif(comp: FrameComposer, frames: range, out: Path, fps: float,
               progress: Report) -> int:
    step = max(1, int(np.ceil(fps / GIF_MAX_FPS - 1e-6)))
    chosen = list(frames)[::step]
    images = []
    for i in chosen:
        images.append(comp.compose(i))
        progress(len(images), len(chosen), "rendering")
    t = comp.data.time_s
    durations = [max(20, round(1000 * dt)) for dt in np.diff(t[chosen])]
    durations.append(max(20, round(1000 * step / fps)))
    try:
        images[0].save(out, save_all=True, append_images=images[1:], duration=durations,
                       loop=0, optimize=False)
    except OSError as err:
        raise RecordingError(f"{out}: cannot write GIF ({err})") from err
    return len(images)
