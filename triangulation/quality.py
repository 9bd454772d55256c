"""Quality figures of a triangulated take, for ``session.json`` and the end-of-take print.

Reprojection errors are taken over the views kept (``used``) of landmarks triangulated from
at least two views (single-view fills reproject onto their own pixel by construction).
Bone lengths: thigh = hip to knee, shank = knee to ankle, per side; their coefficient of
variation (std / mean over the frames where both joints exist) measures how rigid the
skeleton is; markerless systems with good calibration reach 1-3 %.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from iaso.skeleton import LIMB_JOINTS, Landmark
from triangulation.landmarks import Triangulated

FloatArray = npt.NDArray[np.float64]

#: Bones whose length variation is reported, by name.
LEG_BONES: dict[str, tuple[Landmark, Landmark]] = {
    "left_thigh": (Landmark.LEFT_HIP, Landmark.LEFT_KNEE),
    "right_thigh": (Landmark.RIGHT_HIP, Landmark.RIGHT_KNEE),
    "left_shank": (Landmark.LEFT_KNEE, Landmark.LEFT_ANKLE),
    "right_shank": (Landmark.RIGHT_KNEE, Landmark.RIGHT_ANKLE),
}
_LIMB = np.array([int(j) for j in LIMB_JOINTS])


def _num(v: float) -> float | None:
    """JSON-friendly float: None for NaN."""
    return None if not math.isfinite(v) else round(float(v), 4)


def _stats(values: FloatArray) -> dict[str, float | None]:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return {"median": None, "p90": None, "n": 0}
    return {"median": _num(np.median(v)), "p90": _num(np.percentile(v, 90)), "n": int(v.size)}


def bone_length_cv(points: FloatArray) -> dict[str, float | None]:
    """Coefficient of variation (percent) of the leg bone lengths.

    Parameters
    ----------
    points : ndarray of shape (F, 33, 3)

    Returns
    -------
    dict with ``left_thigh``, ``right_thigh``, ``left_shank``, ``right_shank`` and the worse
    side ``thigh``, ``shank``; None where fewer than 2 frames have both joints.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (len(Landmark), 3):
        raise ValueError(f"points must have shape (F, {len(Landmark)}, 3), got {p.shape}")
    out: dict[str, float | None] = {}
    for name, (a, b) in LEG_BONES.items():
        length = np.linalg.norm(p[:, a] - p[:, b], axis=-1)
        length = length[np.isfinite(length)]
        out[name] = _num(100 * length.std() / length.mean()) if length.size >= 2 else None
    for bone in ("thigh", "shank"):
        sides = [out[f"{s}_{bone}"] for s in ("left", "right") if out[f"{s}_{bone}"] is not None]
        out[bone] = max(sides) if sides else None
    return out


def quality_summary(result: Triangulated, points_final: FloatArray | None = None) -> dict:
    """Quality of a triangulated take as a JSON-serialisable dict.

    Parameters
    ----------
    result : Triangulated or RobustResult
        Raw result (``RobustResult`` adds swaps and single-view counts).
    points_final : ndarray of shape (F, 33, 3), optional
        Processed points (gap-filled, smoothed): their bone-length variation is added.

    Returns
    -------
    dict with ``frames``, ``reprojection_px`` (``limb`` and ``all``: median, p90, n),
    ``share`` (``multi_view``, ``single_view``, ``missing``, of all landmark samples, and
    ``limb_*`` for the 12 limb joints), ``swaps_corrected`` (per camera name),
    ``bone_length_cv_percent`` (``raw`` and, if given, ``final``).
    """
    F, L = result.ncams.shape
    multi = result.ncams >= 2
    kept = result.used & multi[None]
    err = np.where(kept, result.view_err_px, np.nan)
    single = getattr(result, "single_view", (result.ncams == 1))
    missing = ~np.isfinite(result.points).all(axis=-1)
    total = max(F * L, 1)
    limb_total = max(F * len(_LIMB), 1)
    share = {
        "multi_view": _num(multi.sum() / total),
        "single_view": _num(single.sum() / total),
        "missing": _num(missing.sum() / total),
        "limb_multi_view": _num(multi[:, _LIMB].sum() / limb_total),
        "limb_single_view": _num(single[:, _LIMB].sum() / limb_total),
        "limb_missing": _num(missing[:, _LIMB].sum() / limb_total),
    }
    swapped = getattr(result, "swapped", None)
    names = getattr(result, "camera_names", ()) or tuple(
        f"cam{c}" for c in range(result.used.shape[0]))
    swaps = ({} if swapped is None else
             {n: int(s) for n, s in zip(names, swapped.sum(axis=1), strict=True)})
    cv = {"raw": bone_length_cv(result.points)}
    if points_final is not None:
        cv["final"] = bone_length_cv(points_final)
    return {
        "frames": int(F),
        "reprojection_px": {"limb": _stats(err[:, :, _LIMB]), "all": _stats(err)},
        "share": share,
        "swaps_corrected": swaps,
        "bone_length_cv_percent": cv,
    }


def format_quality(summary: dict) -> str:
    """A few human-readable lines of a `quality_summary` for the end of a take."""
    r = summary["reprojection_px"]
    s = summary["share"]
    cv = summary["bone_length_cv_percent"]

    def f(v, unit=""):
        return "n/a" if v is None else f"{v:.1f}{unit}"

    lines = [
        f"frames {summary['frames']}; reprojection (views kept) limb joints median "
        f"{f(r['limb']['median'], ' px')}, p90 {f(r['limb']['p90'], ' px')}; all landmarks "
        f"median {f(r['all']['median'], ' px')}, p90 {f(r['all']['p90'], ' px')}",
        f"landmarks from >= 2 views {f(100 * (s['multi_view'] or 0), ' %')}, from 1 view "
        f"{f(100 * (s['single_view'] or 0), ' %')}, missing {f(100 * (s['missing'] or 0), ' %')}",
        "left/right swaps corrected: " + (", ".join(
            f"{k} {v}" for k, v in summary["swaps_corrected"].items()) or "none"),
    ]
    for stage, values in cv.items():
        lines.append(f"bone length variation ({stage}): thigh {f(values['thigh'], ' %')}, "
                     f"shank {f(values['shank'], ' %')}")
    return "\n".join(lines)


def lag_frames(live: FloatArray, offline: FloatArray, max_lag: int = 8,
               min_std_m: float = 0.01) -> FloatArray:
    """How many frames ``live`` trails ``offline``, per moving trajectory.

    The lag maximising the normalised cross-correlation of the two velocities (first
    differences, so that a walking drift does not bias it), refined to a sub-frame value by
    a parabola through the peak.

    Parameters
    ----------
    live, offline : ndarray of shape (F, L, 3)
    max_lag : int
        Lags searched: -max_lag .. max_lag frames.
    min_std_m : float
        Trajectories (landmark coordinates) moving less than this are skipped.

    Returns
    -------
    ndarray of shape (K,): one lag per complete, moving trajectory; positive = live is late.
    """
    if live.shape != offline.shape or live.ndim != 3:
        raise ValueError(f"live and offline must have the same shape (F, L, 3), got "
                         f"{live.shape} and {offline.shape}")
    if live.shape[0] <= 2 * max_lag + 3:
        raise ValueError(f"need more than {2 * max_lag + 3} frames, got {live.shape[0]}")
    lags = []
    F = live.shape[0]
    va, vb = np.diff(offline, axis=0), np.diff(live, axis=0)
    n = F - 1
    for j in range(live.shape[1]):
        for k in range(3):
            a, b = va[:, j, k], vb[:, j, k]
            if not (np.isfinite(a).all() and np.isfinite(b).all()):
                continue
            if np.std(offline[:, j, k]) < min_std_m:
                continue
            seg = a[max_lag:n - max_lag]
            cc = np.array([np.corrcoef(seg, b[max_lag + d:n - max_lag + d])[0, 1]
                           for d in range(-max_lag, max_lag + 1)])
            i = int(np.argmax(cc))
            shift = 0.0
            if 0 < i < len(cc) - 1:
                den = cc[i - 1] - 2 * cc[i] + cc[i + 1]
                shift = 0.5 * (cc[i - 1] - cc[i + 1]) / den if den != 0 else 0.0
            lags.append(i - max_lag + shift)
    return np.array(lags)
