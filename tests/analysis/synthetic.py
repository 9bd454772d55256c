"""Synthetic Timed Up and Go recordings with known phase times (z up, metres).

A stick figure (hips, knees, ankles, feet, shoulders, elbows, wrists, nose) sits on a
chair at the origin facing +x, stands up with a forward trunk lean, walks out with
alternating feet (one extreme of the ankle separation per step), turns 180 degrees on a
small arc (left = counter-clockwise seen from above, or right), walks back, turns again
in front of the chair and sits down. Knees come from two-link inverse kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from iaso.skeleton import N_LANDMARKS, Landmark

L = Landmark
THIGH_M, SHANK_M, ANKLE_M = 0.43, 0.42, 0.07
STAND_H = THIGH_M + SHANK_M + ANKLE_M - 0.01
SIT_H = 0.50
FEET_FRONT_M = 0.45
CODES = {"sitting": 0, "sit_to_stand": 1, "walk_out": 2, "turn": 3, "walk_back": 4,
         "turn_to_sit": 5, "pause": 6}


def ease(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return (1.0 - np.cos(np.pi * u)) / 2.0


@dataclass
class Track:
    """Per-frame body state, appended segment by segment."""

    fps: float = 30.0
    x: list[float] = field(default_factory=list)
    y: list[float] = field(default_factory=list)
    h: list[float] = field(default_factory=list)
    heading: list[float] = field(default_factory=list)
    pitch_deg: list[float] = field(default_factory=list)
    sep: list[float] = field(default_factory=list)
    seated_feet: list[bool] = field(default_factory=list)
    labels: list[int] = field(default_factory=list)
    boundaries: list[dict[str, float]] = field(default_factory=list)

    @property
    def t(self) -> float:
        return len(self.x) / self.fps

    def pause_s(self) -> tuple[float, float]:
        """(first, end) time of the first run of ``pause`` labels."""
        idx = np.flatnonzero(np.asarray(self.labels) == CODES["pause"])
        return idx[0] / self.fps, (idx[-1] + 1) / self.fps

    def add(self, n: int, label: str, **arrays: np.ndarray | float) -> None:
        for name in ("x", "y", "h", "heading", "pitch_deg", "sep", "seated_feet"):
            v = np.broadcast_to(np.asarray(arrays[name]), (n,))
            getattr(self, name).extend(v.tolist())
        self.labels.extend([CODES[label]] * n)

    def last(self, name: str) -> float:
        return getattr(self, name)[-1]


def _frames(track: Track, dur_s: float) -> tuple[int, np.ndarray]:
    n = max(1, round(dur_s * track.fps))
    return n, (np.arange(n) + 1) / n


def sit(track: Track, dur_s: float, x: float = 0.0, y: float = 0.0,
        heading: float = 0.0) -> None:
    n, _ = _frames(track, dur_s)
    track.add(n, "sitting", x=x, y=y, h=SIT_H, heading=heading, pitch_deg=-5.0, sep=0.0,
              seated_feet=True)


def walk(track: Track, dist_m: float, speed: float, label: str, step_m: float = 0.6,
         pause_at_step: int | None = None, pause_s: float = 0.0) -> None:
    """Walk ``dist_m`` along the current heading; one ankle-separation extreme per
    ``step_m`` of travel; optionally stand still after ``pause_at_step`` steps."""
    x0, y0, hd = track.last("x"), track.last("y"), track.last("heading")
    _n, u = _frames(track, dist_m / speed)
    s = dist_m * u
    if pause_at_step is not None:
        s_pause = pause_at_step * step_m
        cut = int(np.searchsorted(s, s_pause))
        _walk_part(track, x0, y0, hd, s[:cut], step_m, label)
        npause, _ = _frames(track, pause_s)
        xp, yp = x0 + s_pause * np.cos(hd), y0 + s_pause * np.sin(hd)
        track.add(npause, "pause", x=xp, y=yp, h=STAND_H, heading=hd, pitch_deg=3.0, sep=0.0,
                  seated_feet=False)
        _walk_part(track, x0, y0, hd, s[cut:], step_m, label)
    else:
        _walk_part(track, x0, y0, hd, s, step_m, label)


def _walk_part(track: Track, x0: float, y0: float, hd: float, s: np.ndarray, step_m: float,
               label: str) -> None:
    track.add(len(s), label, x=x0 + s * np.cos(hd), y=y0 + s * np.sin(hd),
              h=STAND_H - 0.015 * np.abs(np.sin(np.pi * s / step_m)), heading=hd,
              pitch_deg=3.0, sep=0.5 * np.sin(np.pi * s / step_m), seated_feet=False)


def stand_still(track: Track, dur_s: float) -> None:
    """A standing stop where the person is, facing where they face."""
    n, _ = _frames(track, dur_s)
    track.add(n, "pause", x=track.last("x"), y=track.last("y"), h=STAND_H,
              heading=track.last("heading"), pitch_deg=3.0, sep=0.0, seated_feet=False)


def turn(track: Track, side: int, dur_s: float = 1.6, radius_m: float = 0.2,
         label: str = "turn", advance_m: float = 0.0) -> None:
    """Turn 180 degrees on an arc; ``side`` +1 left (counter-clockwise), -1 right."""
    x0, y0, hd0 = track.last("x"), track.last("y"), track.last("heading")
    n, u = _frames(track, dur_s)
    phi = np.pi * ease(u)
    fwd, left = np.array([np.cos(hd0), np.sin(hd0)]), np.array([-np.sin(hd0), np.cos(hd0)])
    pos = (np.outer(radius_m * np.sin(phi) + advance_m * u, fwd)
           + np.outer(side * radius_m * (1 - np.cos(phi)), left))
    track.add(n, label, x=x0 + pos[:, 0], y=y0 + pos[:, 1], h=STAND_H,
              heading=hd0 + side * phi, pitch_deg=3.0, sep=0.0, seated_feet=False)


def sit_to_stand(track: Track, dur_s: float = 1.6) -> None:
    x0, y0, hd = track.last("x"), track.last("y"), track.last("heading")
    n, u = _frames(track, dur_s)
    fwd = 0.4 * ease((u - 0.2) / 0.7)
    track.add(n, "sit_to_stand", x=x0 + fwd * np.cos(hd), y=y0 + fwd * np.sin(hd),
              h=SIT_H + (STAND_H - SIT_H) * ease((u - 0.3) / 0.6), heading=hd,
              pitch_deg=-5.0 + 40.0 * np.sin(np.pi * np.clip(u / 0.9, 0, 1)), sep=0.0,
              seated_feet=u < 0.85)


def sit_down(track: Track, chair: tuple[float, float], dur_s: float = 2.0) -> None:
    x0, y0, hd = track.last("x"), track.last("y"), track.last("heading")
    n, u = _frames(track, dur_s)
    back = ease((u - 0.05) / 0.55)
    track.add(n, "turn_to_sit", x=x0 + (chair[0] - x0) * back, y=y0 + (chair[1] - y0) * back,
              h=STAND_H - (STAND_H - SIT_H) * ease((u - 0.05) / 0.5), heading=hd,
              pitch_deg=-5.0 + 40.0 * np.sin(np.pi * u), sep=0.0, seated_feet=u > 0.15)


def add_trial(track: Track, side: int = 1, walk_m: float = 2.4, speed: float = 1.0,
              pause_s: float = 0.0, sit_before_s: float = 2.0, stop_before_turn_s: float = 0.0,
              slow: float = 1.0) -> None:
    """Append one complete trial (sitting before it, not after): ``pause_s`` of standing
    still after two steps of the walk out, ``stop_before_turn_s`` at its end, every movement
    ``slow`` times as slow. The stop before the turn belongs to the walk out: the turn
    starts when it ends."""
    b: dict[str, float] = {}
    sit(track, sit_before_s, track.x[-1] if track.x else 0.0, track.y[-1] if track.y else 0.0,
        track.heading[-1] if track.heading else 0.0)
    chair = (track.last("x"), track.last("y"))
    b["start"] = track.t
    sit_to_stand(track, 1.6 * slow)
    b["standing"] = track.t
    walk(track, walk_m, speed / slow, "walk_out", pause_at_step=2 if pause_s else None,
         pause_s=pause_s)
    if stop_before_turn_s:
        stand_still(track, stop_before_turn_s)
    b["turn_start"] = track.t
    turn(track, side, dur_s=1.6 * slow)
    b["turn_end"] = track.t
    walk(track, walk_m - 0.6, speed / slow, "walk_back")
    b["approach"] = track.t
    turn(track, side, dur_s=1.5 * slow, radius_m=0.15, label="turn_to_sit", advance_m=0.35)
    sit_down(track, chair, 2.0 * slow)
    b["seated"] = track.t
    track.boundaries.append(b)


def render(track: Track, noise_m: float = 0.002, seed: int = 0) -> np.ndarray:
    """Landmarks of shape (N, 33, 3), z up; NaN for the face and hands not modelled."""
    rng = np.random.default_rng(seed)
    n = len(track.x)
    pts = np.full((n, N_LANDMARKS, 3), np.nan)
    for i in range(n):
        _pose(pts[i], track, i)
    return pts + rng.normal(0.0, noise_m, pts.shape)


def _pose(out: np.ndarray, tr: Track, i: int) -> None:
    hd, pitch = tr.heading[i], np.radians(tr.pitch_deg[i])
    fwd = np.array([np.cos(hd), np.sin(hd), 0.0])
    left = np.array([-np.sin(hd), np.cos(hd), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    pelvis = np.array([tr.x[i], tr.y[i], tr.h[i]])
    trunk = np.cos(pitch) * up + np.sin(pitch) * fwd
    neck = pelvis + 0.5 * trunk
    out[L.LEFT_HIP], out[L.RIGHT_HIP] = pelvis + 0.1 * left, pelvis - 0.1 * left
    out[L.LEFT_SHOULDER], out[L.RIGHT_SHOULDER] = neck + 0.18 * left, neck - 0.18 * left
    out[L.NOSE] = neck + 0.2 * trunk + 0.08 * fwd
    for side, sgn in (("LEFT", 1.0), ("RIGHT", -1.0)):
        sh = out[L[f"{side}_SHOULDER"]]
        out[L[f"{side}_ELBOW"]] = sh - 0.28 * up
        out[L[f"{side}_WRIST"]] = sh - 0.52 * up + 0.05 * fwd
        if tr.seated_feet[i]:
            foot = pelvis + FEET_FRONT_M * fwd
        else:
            foot = pelvis + sgn * tr.sep[i] / 2 * fwd
        ankle = np.array([foot[0], foot[1], ANKLE_M]) + sgn * 0.1 * left
        out[L[f"{side}_ANKLE"]] = ankle
        out[L[f"{side}_HEEL"]] = ankle - 0.05 * fwd - np.array([0, 0, 0.05])
        out[L[f"{side}_FOOT_INDEX"]] = ankle + 0.15 * fwd - np.array([0, 0, 0.05])
        out[L[f"{side}_KNEE"]] = _knee(out[L[f"{side}_HIP"]], ankle, fwd)


def _knee(hip: np.ndarray, ankle: np.ndarray, fwd: np.ndarray) -> np.ndarray:
    d_vec = ankle - hip
    d = float(np.linalg.norm(d_vec))
    u = d_vec / d
    if d >= THIGH_M + SHANK_M - 1e-6:
        return hip + u * THIGH_M
    w = fwd - (fwd @ u) * u
    w /= np.linalg.norm(w)
    a = (THIGH_M**2 - SHANK_M**2 + d**2) / (2 * d)
    return hip + a * u + np.sqrt(max(THIGH_M**2 - a**2, 0.0)) * w


def recording(sides: tuple[int, ...] = (1,), pause_s: float = 0.0, sit_after_s: float = 2.0,
              seed: int = 0, fps: float = 30.0, stop_before_turn_s: float = 0.0,
              slow: float = 1.0, walk_m: float = 2.4) -> tuple[np.ndarray, Track]:
    """A whole recording: one trial per entry of ``sides``, sitting at the end (the stops
    and the slowness apply to the first trial)."""
    track = Track(fps=fps)
    for k, side in enumerate(sides):
        first = k == 0
        add_trial(track, side=side, pause_s=pause_s if first else 0.0,
                  sit_before_s=2.0 if first else 3.0, walk_m=walk_m,
                  stop_before_turn_s=stop_before_turn_s if first else 0.0,
                  slow=slow if first else 1.0)
    sit(track, sit_after_s, track.last("x"), track.last("y"), track.last("heading"))
    return render(track, seed=seed), track
