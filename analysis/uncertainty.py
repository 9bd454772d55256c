"""What ``tug.json`` adds for a recording whose distances are less certain than a calibrated
rig's: a single-camera session (``session.json`` ``quality.monocular``).

One camera measures the room at the scale of the body it sees (MediaPipe's average body,
and, without intrinsics, an assumed focal length), so every distance and speed carries one
relative uncertainty (`monocular.camera.MonoCamera.distance_uncertainty`, one sigma); times
and counts do not, and the joint angles have their own, larger error (one camera's depth).
Each trial's gait speeds and walk distance get their ``..._uncertainty`` beside them (the
same units, one sigma), the result an ``uncertainty`` section, and the session's warnings
(what the recording cannot be trusted for) join ``warnings``, so the report shows them.
"""

from __future__ import annotations

from typing import Any

#: Knee and hip flexion RMSE of one camera against the same take's four calibrated cameras
#: (``scripts/evaluate_monocular.py --pose-model heavy``, held-out cameras: 14.5-17.6 deg).
SINGLE_CAMERA_ANGLE_RMSE_DEG = 15.0


def single_camera_uncertainty(monocular: dict[str, Any] | None) -> float | None:
    """The relative one-sigma uncertainty of distances from ``quality.monocular``, or None
    (not a single-camera session)."""
    if not monocular:
        return None
    rel = monocular.get("distance_uncertainty_rel")
    return float(rel) if rel is not None else None


def add_uncertainty(data: dict[str, Any], relative: float | None,
                    session_warnings: list[str]) -> dict[str, Any]:
    """``data`` (``tug.json``'s content) with the uncertainty fields (module docstring); the
    same object, changed in place."""
    data["warnings"] = list(data.get("warnings", [])) + [
        w for w in session_warnings if w not in data.get("warnings", [])]
    if relative is None:
        return data
    data["uncertainty"] = {
        "source": "single camera: distances at the scale of the body it sees",
        "distances_and_speeds_relative": round(relative, 3),
        "sigma": 1,
    }
    data["warnings"].append(
        f"single camera: distances and speeds (gait speed, walk distance, step and stride "
        f"lengths) are uncertain by about {100 * relative:.0f} % (one sigma); times and step "
        "counts are not affected; joint angles from one camera are approximate (knee and hip "
        f"flexion about {SINGLE_CAMERA_ANGLE_RMSE_DEG:.0f} deg RMS against four calibrated "
        "cameras)")
    for trial in data.get("trials", []):
        m = trial["metrics"]
        speeds = m.get("gait_speed_m_s") or {}
        m["gait_speed_uncertainty_m_s"] = {k: round(relative * v, 3)
                                           for k, v in speeds.items() if v is not None}
        walk = m.get("walk_distance_m")
        m["walk_distance_uncertainty_m"] = None if walk is None else round(relative * walk, 3)
    return data
