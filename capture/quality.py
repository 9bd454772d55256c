"""The quality figures of a take, for ``session.json`` and the end-of-take summary."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from iaso.skeleton import LIMB_JOINTS, Landmark

FloatArray = npt.NDArray[np.float64]
_THIGHS = ((Landmark.LEFT_HIP, Landmark.LEFT_KNEE), (Landmark.RIGHT_HIP, Landmark.RIGHT_KNEE))
_SHANKS = ((Landmark.LEFT_KNEE, Landmark.LEFT_ANKLE), (Landmark.RIGHT_KNEE, Landmark.RIGHT_ANKLE))


def bone_length_cv(points: FloatArray, bones) -> float:
    """Mean over the given bones of std/mean of their length across frames.

    points : ndarray of shape (F, 33, 3). NaN frames are ignored; NaN if no bone has 3 frames.
    """
    cvs = []
    for a, b in bones:
        length = np.linalg.norm(points[:, a] - points[:, b], axis=-1)
        length = length[np.isfinite(length)]
        if length.size >= 3 and length.mean() > 0:
            cvs.append(length.std() / length.mean())
    return float(np.mean(cvs)) if cvs else float("nan")


def _pct(values: FloatArray, q: float) -> float | None:
    v = values[np.isfinite(values)]
    return round(float(np.percentile(v, q)), 3) if v.size else None


def take_quality(points: FloatArray, err_px: FloatArray, ncams: npt.NDArray[np.int64],
                 swaps: npt.NDArray[np.int64], mode: str) -> dict:
    """Summary of a take.

    points : (F, 33, 3); err_px : (F, 33) mean error over the views used; ncams : (F, 33);
    swaps : (C,) left/right corrections per camera.
    """
    limb = [int(j) for j in LIMB_JOINTS]
    total = ncams.size
    out = {
        "mode": mode,
        "frames": int(points.shape[0]),
        "reprojection_px": {"median": _pct(err_px, 50), "p90": _pct(err_px, 90)},
        "reprojection_limb_joints_px": {"median": _pct(err_px[:, limb], 50),
                                        "p90": _pct(err_px[:, limb], 90)},
        "share_multi_view": round(float((ncams >= 2).sum() / total), 4) if total else None,
        "share_single_view": round(float((ncams == 1).sum() / total), 4) if total else None,
        "share_missing": round(float((ncams == 0).sum() / total), 4) if total else None,
        "swaps_corrected": [int(s) for s in swaps],
        "thigh_length_cv": round(bone_length_cv(points, _THIGHS), 4),
        "shank_length_cv": round(bone_length_cv(points, _SHANKS), 4),
    }
    if mode == "single":
        out.pop("reprojection_px")
        out.pop("reprojection_limb_joints_px")
    return {k: (None if isinstance(v, float) and v != v else v) for k, v in out.items()}
