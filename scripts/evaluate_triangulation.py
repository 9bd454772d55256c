"""Evaluate the robust triangulation on the pose2sim Demo_SinglePerson recording.

Runs MediaPipe on the four 60 fps videos (one estimator per camera, every frame, decoded as
the capture pipeline decodes them: `capture.pose.estimate_video`), imports
the Qualisys calibration and prints, for all four cameras and for cam01+cam02:
reprojection errors of the naive DLT and of the robust triangulation, shares of landmarks,
swaps corrected, bone-length variation raw and after offline processing with and without
the spatio-temporal refinement (`triangulation.refine`) together with the reprojection error
of the processed points on the views kept, the distance between the two-camera and
four-camera landmarks at each stage, what that distance comes from (views the four-camera
result left out, steady per-camera 2D offsets measured by `triangulation.view_offsets` (on
the whole body, per body part and per half of the take; and whether shifting one camera in
time, as if it were out of sync, makes the views agree better) and
the depth shift they cause in the two-camera pair, the distance with them removed), the
same figures with the calibration refined on the take's own landmarks (`calibration.refine`)
measured honestly: refined on the first half of the frames, measured on the second (and the
other way round, which together give a cross-validated whole take), and the lag of the live
One-Euro output behind the offline result.

``--pose-model heavy`` runs MediaPipe's heavy landmark model instead of the full one
(`capture.pose_models`; ``make models`` installs it).

Run: ``GLOG_minloglevel=2 .venv/bin/python scripts/evaluate_triangulation.py
[--pose-model full|heavy] [--cache /tmp/iaso_demo_kp.npz] [--json out.json]``
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from calibration.importers import qualisys
from calibration.refine import RigRefineSettings, refine_rig
from capture.pose_models import DEFAULT_MODEL, MODELS
from iaso.skeleton import LIMB_JOINTS, Landmark
from triangulation.landmarks import triangulate_landmarks
from triangulation.live import LiveTriangulator
from triangulation.offline import OfflineSettings, process_offline
from triangulation.quality import bone_length_cv, format_quality, lag_frames, quality_summary
from triangulation.robust import RobustSettings, triangulate_robust
from triangulation.view_offsets import epipolar_components, estimate_view_offsets, pair_shift

FPS = 60.0
LIMB = [int(j) for j in LIMB_JOINTS]
FACE = list(range(int(Landmark.NOSE), int(Landmark.MOUTH_RIGHT) + 1))
BODY = list(range(int(Landmark.LEFT_SHOULDER), len(Landmark)))
SETS = {"all four": [0, 1, 2, 3], "cam01+cam02": [0, 1]}


def demo_keypoints(demo: Path, cache: Path | None = None,
                   model: str = DEFAULT_MODEL) -> tuple[np.ndarray, np.ndarray]:
    """MediaPipe keypoints (4, F, 33, 3) and world landmarks (4, F, 33, 3) of the demo, by
    the landmark model ``model``. A ``cache`` file is used when it holds that model's output,
    else (another model's, or one written before the model was recorded) made again."""
    if cache is not None and cache.is_file():
        z = np.load(cache)
        held = str(z["model"]) if "model" in z.files else None
        if held == model:
            return z["keypoints"], z["world"]
        which = f"the {held} pose model's" if held else "an unnamed pose model's"
        print(f"{cache}: holds {which} output, not the {model} model's: running MediaPipe again")
    from capture.pose import PoseSettings, estimate_videos
    from capture.samples import demo_videos

    kp, wl = estimate_videos(demo_videos(demo), PoseSettings(model=model))
    if cache is not None:
        np.savez(cache, keypoints=kp, world=wl, model=np.array(model))
    return kp, wl


def _stats(err: np.ndarray) -> str:
    e = err[np.isfinite(err)]
    return f"median {np.median(e):5.1f} px, p90 {np.percentile(e, 90):6.1f} px"


def naive(rig, kp) -> dict[str, str]:
    """Unweighted DLT of every view with visibility >= 0.5."""
    t = triangulate_landmarks(rig, kp, weighted=False)
    err = np.where(t.used, t.view_err_px, np.nan)
    return {"limb": _stats(err[:, :, LIMB]), "all": _stats(err)}


def kept_view_errors(rig, kp, raw, points) -> np.ndarray:
    """Reprojection errors (px, full camera model) of ``points`` (F, 33, 3) on the views the
    robust triangulation kept for landmarks seen by >= 2 of them."""
    kp = raw.unswapped(kp)
    err = np.linalg.norm(rig.project(points) - kp[..., :2], axis=-1)
    return np.where(raw.used & (raw.ncams >= 2)[None], err, np.nan)


def _distance(a: np.ndarray, b: np.ndarray) -> str:
    d = np.linalg.norm(a - b, axis=-1)
    dl = d[:, LIMB]
    return (f"all landmarks median {100 * np.nanmedian(d):.1f} cm, p90 "
            f"{100 * np.nanpercentile(d, 90):.1f} cm; limb joints median "
            f"{100 * np.nanmedian(dl):.1f} cm, p90 {100 * np.nanpercentile(dl, 90):.1f} cm")


def _cm(d: np.ndarray) -> str:
    d = d[np.isfinite(d)]
    return (f"n {d.size:4d}, median {100 * np.median(d):4.1f} cm, "
            f"p90 {100 * np.percentile(d, 90):4.1f} cm")


def _delayed(k: np.ndarray, frames: float) -> np.ndarray:
    """Keypoints (F, 33, 3) of one camera read ``frames`` later (linear interpolation; NaN
    past the ends)."""
    t = np.arange(k.shape[0]) + frames
    i = np.floor(t).astype(int)
    a = (t - i)[:, None, None]
    ok = (i >= 0) & (i + 1 < k.shape[0])
    out = np.full_like(k, np.nan)
    out[ok] = k[i[ok]] * (1 - a[ok]) + k[i[ok] + 1] * a[ok]
    return out


def time_offsets(rig, kp, shifts=(-4, -2, -1, 1, 2, 4)) -> None:
    """Whether a camera out of sync explains the offsets: median reprojection error of the
    body landmarks triangulated from every view (none dropped) with one camera's keypoints
    shifted in time."""
    margin = max(abs(s) for s in shifts)
    every = RobustSettings(max_reprojection_px=1e9, fill_single_view=False)

    def residual(k: np.ndarray) -> float:
        tri = triangulate_robust(rig, k[:, margin:-margin], settings=every)
        return float(np.nanmedian(tri.view_err_px[:, :, BODY]))

    print(f"time sync: all-view median reprojection of the body {residual(kp):.1f} px as "
          f"recorded; with one camera shifted by {list(shifts)} frames:")
    for c, name in enumerate(rig.names):
        errs = []
        for s in shifts:
            k = kp.copy()
            k[c] = _delayed(kp[c], s)
            errs.append(residual(k))
        print(f"  {name}: " + " ".join(f"{e:.1f}" for e in errs) + " px")


def _offsets(names, offsets_px) -> str:
    """``cam01 +1.0 -2.0, ...``: each camera's 2D offset (px, x y)."""
    return ", ".join(f"{n} {o[0]:+.1f} {o[1]:+.1f}" for n, o in zip(names, offsets_px,
                                                                     strict=True))


def explain_pair(rig, kp, wl, four, two, settings) -> None:
    """Print where the cam01+cam02 vs all-four distance comes from (see the module doc)."""
    d = np.linalg.norm(four.raw.points - two.raw.points, axis=-1)
    print("\n== where the cam01+cam02 vs all four distance comes from")
    print(f"raw, face (nose to mouth): {_cm(d[:, FACE])}; body (shoulders to feet): "
          f"{_cm(d[:, BODY])}")
    same = four.raw.used[0] & four.raw.used[1]
    print(f"raw, four cameras used cam01 and cam02: {_cm(d[same])}; left one of them out "
          f"(> {settings.robust.max_reprojection_px:g} px from the others): {_cm(d[~same])}")
    vo = estimate_view_offsets(rig, kp)
    print("steady 2D offset of each camera from the others' consensus (px, x y): "
          + _offsets(rig.names, vo.offsets_px))
    print("the same offsets measured on parts of the body and of the take (px, x y):")
    parts = {"shoulders": ("SHOULDER",), "hips": ("HIP",), "knees": ("KNEE",),
             "ankles": ("ANKLE",), "wrists": ("WRIST",)}
    for part, keys in parts.items():
        lms = tuple(lm for lm in Landmark if lm.name.split("_", 1)[-1] in keys)
        o = estimate_view_offsets(rig, kp, landmarks=lms).offsets_px
        print(f"  {part:9s}: " + _offsets(rig.names, o))
    half = kp.shape[1] // 2
    for name, frames in (("frames 0-49", slice(0, half)), ("frames 50-99", slice(half, None))):
        o = estimate_view_offsets(rig, kp[:, frames]).offsets_px
        print(f"  {name}: " + _offsets(rig.names, o))
    time_offsets(rig, kp)
    centre = np.nanmedian(four.points[:, BODY].reshape(-1, 3), axis=0)
    comp = epipolar_components(rig, vo.offsets_px, centre, (0, 1))
    shift, err = pair_shift(rig, vo.offsets_px, centre, (0, 1))
    diff = np.nanmean((two.points - four.points)[:, BODY].reshape(-1, 3), axis=0)
    print(f"cam01+cam02: offsets along / across their epipolar lines cam01 {comp[0, 0]:+.1f} / "
          f"{comp[0, 1]:.1f} px, cam02 {comp[1, 0]:+.1f} / {comp[1, 1]:.1f} px: they move the "
          f"pair's points by {100 * np.linalg.norm(shift):.1f} cm "
          f"({', '.join(f'{100 * v:+.1f}' for v in shift)}) for {err:.1f} px of reprojection "
          f"error; measured mean (two - four) of the processed body landmarks "
          f"{', '.join(f'{100 * v:+.1f}' for v in diff)} cm")
    k = vo.corrected(kp)
    a = process_offline(rig, k, wl, FPS, settings)
    b = process_offline(rig.subset([0, 1]), k[:2], wl[:2], FPS, settings)
    print(f"with those offsets removed from both sets: raw {_distance(a.raw.points, b.raw.points)}")
    print(f"{'':37s}processed {_distance(a.points, b.points)}")
    print("for scale, other camera subsets vs all four (processed, all landmarks):")
    for sub in ([0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3], [0, 3], [1, 3]):
        c = process_offline(rig.subset(sub), kp[sub], wl[sub], FPS, settings)
        print(f"  {'+'.join(rig.names[i] for i in sub):17s}: "
              f"{_cm(np.linalg.norm(four.points - c.points, axis=-1))}")


def _cv(points: np.ndarray) -> str:
    """Thigh/shank length CV (worse side), e.g. ``1.1/2.5 %``."""
    c = bone_length_cv(points)
    return "/".join("n/a" if c[b] is None else f"{c[b]:.1f}" for b in ("thigh", "shank")) + " %"


def _held_out(name: str, rig, kp, wl, settings, frames: slice) -> np.ndarray:
    """Print the figures on ``frames`` of the whole take processed with ``rig`` (4-camera
    reprojection on the views kept, pair vs four distance, thigh/shank CV); return the pair
    vs four distance (F, 33) of the processed points."""
    four = process_offline(rig, kp, wl, FPS, settings)
    two = process_offline(rig.subset([0, 1]), kp[:2], wl[:2], FPS, settings)
    kept = four.raw.used & (four.raw.ncams >= 2)[None]
    err = np.where(kept, four.raw.view_err_px, np.nan)[:, frames]
    proc = kept_view_errors(rig, kp, four.raw, four.points)[:, frames]
    pad = " " * 4
    print(f"  {name}:")
    print(f"{pad}four cameras, reprojection on the views kept: limb joints "
          f"{_stats(err[:, :, LIMB])}, all {_stats(err)}; processed points, all {_stats(proc)}")
    p4, p2 = four.points[frames], two.points[frames]
    r4, r2 = four.raw.points[frames], two.raw.points[frames]
    print(f"{pad}cam01+cam02 vs all four, processed: {_distance(p4, p2)}")
    print(f"{pad}{'':25s}raw: {_distance(r4, r2)}")
    print(f"{pad}thigh/shank CV, processed: four {_cv(p4)}, pair {_cv(p2)}; raw: four "
          f"{_cv(r4)}, pair {_cv(r2)}")
    return np.linalg.norm(four.points - two.points, axis=-1)


def refined_calibration(rig, kp, wl, settings) -> None:
    """Print the "refined calibration, held-out half" section (see the module doc)."""
    F = kp.shape[1]
    first, second = slice(0, F // 2), slice(F // 2, F)
    print("\n== refined calibration, held-out half (calibration.refine, default settings)")
    t0 = time.perf_counter()
    ref = refine_rig(rig, kp[:, first])
    print(f"refined on frames 0-{F // 2 - 1} ({time.perf_counter() - t0:.1f} s, "
          f"{ref.iterations} iterations); training views, input rig -> refined:")
    print("\n".join(f"  {line}" for line in ref.report()))
    print(f"measured on the held-out frames {F // 2}-{F - 1} of the whole take processed "
          f"with each rig:")
    _held_out("Qualisys rig", rig, kp, wl, settings, second)
    a = _held_out("refined rig", ref.rig, kp, wl, settings, second)
    four = process_offline(ref.rig, kp[:, second], wl[:, second], FPS, settings)
    two = process_offline(ref.rig.subset([0, 1]), kp[:2, second], wl[:2, second], FPS,
                          settings)
    print(f"  refined rig, held-out half processed alone (its own filter edges): "
          f"{_distance(four.points, two.points)}")
    back = refine_rig(rig, kp[:, second])
    b = _held_out("the other way (refined on the second half, measured on the first)",
                  back.rig, kp, wl, settings, first)
    cross = np.concatenate([b[first], a[second]])
    print(f"cross-validated whole take (each half measured with the rig refined on the other "
          f"half), cam01+cam02 vs all four processed: all landmarks {_cm(cross.ravel())}; "
          f"limb joints {_cm(cross[:, LIMB].ravel())}")
    pp = RigRefineSettings(principal_point=True)
    ra, rb = refine_rig(rig, kp[:, first], pp).rig, refine_rig(rig, kp[:, second], pp).rig
    da = _held_out("principal points refined too, on the first half", ra, kp, wl, settings,
                   second)
    db = _held_out("principal points refined too, on the second half", rb, kp, wl, settings,
                   first)
    print(f"  principal points refined too: cross-validated whole take "
          f"{_cm(np.concatenate([db[first], da[second]]).ravel())}")
    full = refine_rig(rig, kp)
    _held_out("for reference, refined and measured on the whole take (not held out)",
              full.rig, kp, wl, settings, slice(None))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pose-model", choices=tuple(MODELS), default=DEFAULT_MODEL,
                        help="MediaPipe landmark model (default full)")
    parser.add_argument("--cache", type=Path, help="npz cache of the MediaPipe output")
    parser.add_argument("--json", type=Path, help="write the quality summaries here")
    parser.add_argument("--max-reprojection-px", type=float,
                        default=RobustSettings().max_reprojection_px)
    args = parser.parse_args()
    from capture.samples import fetch_demo

    demo = fetch_demo()
    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    kp, wl = demo_keypoints(demo, args.cache, args.pose_model)
    settings = OfflineSettings(robust=RobustSettings(max_reprojection_px=args.max_reprojection_px))
    print(f"{kp.shape[1]} frames, cameras {rig.names}, {args.pose_model} pose model")
    variants = {"without refinement": dataclasses.replace(settings, refine=None),
                "refined": settings}
    results, summaries = {}, {}
    for name, sub in SETS.items():
        r, k, w = rig.subset(sub), kp[sub], wl[sub]
        base = naive(r, k)
        print(f"\n== {name}")
        print(f"naive DLT (visibility >= 0.5, unweighted): limb joints {base['limb']}; "
              f"all {base['all']}")
        lines = []
        for variant, vs in variants.items():
            t0 = time.perf_counter()
            off = process_offline(r, k, w, FPS, vs)
            took = time.perf_counter() - t0
            results[name, variant] = off
            summary = quality_summary(off.raw, off.points)
            summaries[name] = summary  # the refined one (the default) is kept
            cv = summary["bone_length_cv_percent"]["final"]
            err = kept_view_errors(r, k, off.raw, off.points)
            lines.append(f"processed {variant:18s}: thigh {cv['thigh']:.1f} %, shank "
                         f"{cv['shank']:.1f} %; reprojection of the processed points on the "
                         f"views kept: limb joints {_stats(err[:, :, LIMB])}, all "
                         f"{_stats(err)}; process_offline {took:.2f} s")
        print(format_quality(summaries[name]))  # default settings: refined
        print("\n".join(lines))
    print("\n== cam01+cam02 vs all four (distance of the landmarks)")
    four, two = results["all four", "refined"], results["cam01+cam02", "refined"]
    print(f"{'raw':29s}: {_distance(four.raw.points, two.raw.points)}")
    for variant in variants:
        a = results["all four", variant].points
        b = results["cam01+cam02", variant].points
        print(f"{'processed ' + variant:29s}: {_distance(a, b)}")
    explain_pair(rig, kp, wl, four, two, settings)
    refined_calibration(rig, kp, wl, settings)
    print("\n== live One-Euro vs offline (all four cameras)")
    live = LiveTriangulator(rig, settings.robust)
    pts = np.stack([live.update(f / FPS, kp[:, f], wl[:, f]).points for f in range(kp.shape[1])])
    lags = lag_frames(pts, results["all four", "refined"].points)
    print(f"lag maximising cross-correlation over {lags.size} moving trajectories: mean "
          f"{lags.mean():.2f} frames, median {np.median(lags):.2f} frames")
    cv_live = bone_length_cv(pts)
    print(f"live bone length variation: thigh {cv_live['thigh']} %, shank {cv_live['shank']} %")
    if args.json:
        args.json.write_text(json.dumps(summaries, indent=2))


if __name__ == "__main__":
    main()
