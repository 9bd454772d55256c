"""Video files with known frames for the reader and recorder tests."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from capture.video import VideoWriter

TIMES = [0.0, 1 / 30, 2 / 30, 5 / 30, 6 / 30, 7 / 30, 8 / 30]  # two frames missing


def striped_video(path, times=TIMES, size=(160, 120)):
    """Frame k: a BGR stripe 10 (k + 1) px wide over noise in the lower half, at ``times``."""
    rng = np.random.default_rng(3)
    with VideoWriter(path, size, 30) as w:
        for k, t in enumerate(times):
            img = np.zeros((size[1], size[0], 3), np.uint8)
            img[:, : 10 * (k + 1)] = (40, 120, 220)  # a BGR colour that is not grey
            img[size[1] // 2:] = rng.integers(0, 255, (size[1] - size[1] // 2, size[0], 3))
            w.write(img, t)
    return path


def opencv_frames(path):
    """Every frame OpenCV decodes from ``path`` (BGR)."""
    cap = cv2.VideoCapture(str(path))
    out = []
    while True:
        ok, img = cap.read()
        if not ok:
            return out
        out.append(img)


def _noise_frame(k: int, size=(64, 48)) -> np.ndarray:
    """RGB frame k: noise (so every frame differs) with a bar k px wide and k in pixel 0."""
    rng = np.random.default_rng(k)
    img = rng.integers(0, 255, (size[1], size[0], 3), dtype=np.uint8)
    img[:, : k % size[0]] = 200
    return img


def encoded_video(path, n: int = 100, *, first_pts: int = 0, rate: int = 30, bframes: int = 0,
                  gop: int = 30, times_s=None, rotation_deg: int = 0, size=(64, 48),
                  options: dict | None = None, fragmented: bool = False, images=None):
    """An H.264 MP4 written with PyAV the way other tools write theirs: ``n`` noise frames
    (`frame_numbers` reads their numbers back), or ``images`` (RGB, of one size) when given.

    ``first_pts`` < 0 with ``options={"use_editlist": "1"}``: the phone case, an edit list
    hiding the first ``-first_pts`` coded frames (decoders show ``n + first_pts``).
    ``bframes``: B-frames (decode order differs from presentation order). ``times_s``:
    variable frame rate, frame k at ``times_s[k]``. ``rotation_deg``: display-matrix
    rotation (counter-clockwise), as a phone held upright writes it.
    """
    from fractions import Fraction

    import av

    if images is not None:
        n, size = len(images), (images[0].shape[1], images[0].shape[0])
    opts = dict(options or {})
    if fragmented:
        opts["movflags"] = "frag_keyframe+empty_moov+default_base_moof"
    c = av.open(str(path), "w", format="mp4", options=opts)
    s = c.add_stream("libx264", rate=rate)
    s.width, s.height, s.pix_fmt = size[0], size[1], "yuv420p"
    tb = Fraction(1, 90000) if times_s is not None else Fraction(1, rate)
    s.time_base = tb
    s.codec_context.time_base = tb
    s.options = {"bf": str(bframes), "g": str(gop), "sc_threshold": "0"}
    if rotation_deg:
        s.set_display_rotation(rotation_deg)
    for k in range(n):
        img = _noise_frame(k, size) if images is None else images[k]
        f = av.VideoFrame.from_ndarray(img, format="rgb24")
        f.pts = k + first_pts if times_s is None else round(times_s[k] * 90000)
        for p in s.encode(f):
            c.mux(p)
    for p in s.encode(None):
        c.mux(p)
    c.close()
    return path


def remuxed(src, dst, *, skip_packets: int = 0, pts_dts=None):
    """``src``'s stream copied into ``dst`` from packet ``skip_packets`` on (a stream that
    does not start on a keyframe), or with ``pts_dts(k) -> (pts, dts)`` stamps per packet."""
    import av

    with av.open(str(src)) as i, av.open(str(dst), "w", format="mp4") as o:
        s = i.streams.video[0]
        t = o.add_stream_from_template(s)
        k = 0
        for p in i.demux(s):
            if not p.size:
                continue
            if k >= skip_packets:
                if pts_dts is not None:
                    p.pts, p.dts = pts_dts(k)
                p.stream = t
                o.mux(p)
            k += 1
    return dst


def damaged(src, dst, *, start: float = 1 / 3, share: float = 0.2, seed: int = 5):
    """``src`` with ``share`` of its bytes from ``start`` (fractions of its size) replaced by
    noise: the middle of a file damaged on a card or in transfer."""
    data = bytearray(Path(src).read_bytes())
    a, n = int(len(data) * start), int(len(data) * share)
    data[a:a + n] = np.random.default_rng(seed).integers(0, 256, n, dtype=np.uint8).tobytes()
    Path(dst).write_bytes(bytes(data))
    return dst


def frame_numbers(images, n: int, *, size=(64, 48), rotation_deg: int = 0) -> list[int]:
    """For each RGB image, the k < n of the `encoded_video` frame it shows (the nearest
    one: the frames are noise, so a lossy copy of frame k is far nearer to k than to any
    other)."""
    refs = np.stack([np.rot90(_noise_frame(k, size), rotation_deg // 90) for k in range(n)])
    refs = refs.astype(np.int16)
    return [int(np.abs(refs - np.asarray(img, np.int16)).mean(axis=(1, 2, 3)).argmin())
            for img in images]


def read_all(path, time_offset_s: float = 0.0):
    """(images, times_s, source) of every frame the project's reader delivers."""
    from iaso.videofile import VideoFileSource

    images, times = [], []
    with VideoFileSource(str(path), 0, time_offset_s=time_offset_s) as src:
        while (f := src.read()) is not None:
            images.append(f.image)
            times.append(f.time_s)
    return images, np.array(times), src
