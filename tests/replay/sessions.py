"""Small sessions written by the real recorder (`capture.recorder.SessionRecorder`)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from capture.recorder import RecorderOptions, SessionRecorder
from iaso.session import SessionInfo, SourceInfo
from iaso.skeleton import N_LANDMARKS, Landmark

SIZE = (64, 48)
FPS = 20.0


def standing_pose() -> np.ndarray:
    """(33, 3) Z-up metres: left landmarks at +y, right at -y, height by body part."""
    pts = np.zeros((N_LANDMARKS, 3))
    for lm in Landmark:
        name = lm.name
        pts[lm, 1] = 0.15 if lm.side == "left" else (-0.15 if lm.side == "right" else 0.0)
        if any(k in name for k in ("EYE", "EAR", "NOSE", "MOUTH")):
            pts[lm, 2] = 1.6
        elif "SHOULDER" in name:
            pts[lm, 2] = 1.4
        elif "ELBOW" in name:
            pts[lm, 2] = 1.1
        elif any(k in name for k in ("WRIST", "PINKY", "INDEX", "THUMB")) and "FOOT" not in name:
            pts[lm, 2] = 0.85
        elif "HIP" in name:
            pts[lm, 2] = 0.9
        elif "KNEE" in name:
            pts[lm, 2] = 0.5
        else:  # ankles, heels, feet
            pts[lm, 2] = 0.05
    return pts


def make_session(folder: Path, *, frames: int = 20, cameras: int = 2, up_axis: str = "+z",
                 drop_every: int = 0, missing: tuple[Landmark, ...] = (),
                 phases: list[str] | None = None) -> np.ndarray:
    """Write a session whose person walks along +x at 1 m/s; camera 1 (when ``drop_every``)
    loses every n-th frame. Returns the 3D points (frames, 33, 3) as written (session axes)."""
    from replay.view3d import z_up_rotation

    sources = [SourceInfo(c, f"cam{c}", "video", f"cam{c}.mp4", FPS, *SIZE)
               for c in range(cameras)]
    info = SessionInfo(sources=sources, mode="multi", world_frame="test", up_axis=up_axis,
                       start_unix=time.time(), start_iso="2026-01-01T00:00:00+00:00")
    rec = SessionRecorder(folder, info, [SIZE] * cameras, [FPS] * cameras,
                          RecorderOptions(extra_columns=("posture", "posture_confidence")))
    to_session = z_up_rotation(up_axis).T  # inverse of the rotation to Z-up
    written = []
    for f in range(frames):
        t = f / FPS
        pts = standing_pose() + np.array([t, 0.0, 0.0])
        pts[list(missing)] = np.nan
        pts = pts @ to_session.T
        for c in range(cameras):
            if c == 1 and drop_every and f % drop_every == drop_every - 1:
                continue
            img = np.full((SIZE[1], SIZE[0], 3), 40 * c + f % 200, dtype=np.uint8)
            kp = np.column_stack([np.linspace(5, 60, N_LANDMARKS), np.full(N_LANDMARKS, 24.0),
                                  np.ones(N_LANDMARKS)])
            rec.add_frame(c, img, t, kp)
        rec.add_pose3d(f, t, info.start_unix + t, pts, np.full(N_LANDMARKS, 1.0),
                       np.full(N_LANDMARKS, cameras), ("standing" if f >= frames // 2 else
                                                       "sitting", "0.9"))
        written.append(pts)
    info.duration_s = (frames - 1) / FPS  # as the pipeline sets it
    rec.close("complete")
    if phases is not None:
        lines = ["frame,time_s,phase"] + [f"{f},{f / FPS:.4f},{p}" for f, p in enumerate(phases)]
        (folder / "tug_phases.csv").write_text("\n".join(lines) + "\n")
    return np.stack(written)
