"""Each camera alone (the single-camera path, `monocular.take`) against the same take's
several cameras triangulated together.

The reference (no single-camera ground truth ships here, so it is built): the pose2sim
demo's four cameras triangulated by ``iaso process``'s offline path with the rig refined as
``iaso calibration refine`` does, held out: each half of the take measured with the rig
refined on the other half (as ``scripts/evaluate_triangulation.py``); the same for
caliscope's four-camera recording (``../shared/data/charuco_4cam``, a seated man: arms and
shoulders).

Each camera alone, with its calibrated intrinsics (pose dropped), goes through the path a
single-camera session takes in ``iaso process``. Printed per camera and overall:

* position: the pelvis (and, for scale, all limb joints) without alignment (the reference
  put in the camera's frame by the camera's refined pose; the monocular result where it
  placed itself) and after one rigid alignment for the whole take (`monocular.evaluation`);
  the floor found against the calibration's (normal angle, camera height);
* joint angles (`kinematics.angles`): knee and hip flexion and trunk inclination on the
  demo, elbow flexion and shoulder flexion/abduction on caliscope: RMSE in degrees, before
  (MediaPipe's world landmarks as ``iaso process`` kept them, low-passed) and after;
* why, for the angles: the same camera's own 2D landmarks (left and right as the path put
  them back) at the reference's depths (what no depth estimate from one camera can beat),
  and at MediaPipe's placed depths (MediaPipe's depth kept, its 2D replaced).

Honesty: the fit's settings (`monocular.skeleton_fit.FitSettings`) were chosen on the
demo's cam01 only; cam02-cam04 and the caliscope recording are held out (the "held-out"
lines pool them).

``--height``: each camera's skeleton scaled to the person's height (`monocular.stature`),
the height taken from the reference's skeleton by the same segment sum, as a clinic's
measured height would be given to ``iaso process --height-m``. This measures what the right
scale brings; the segment-sum ratio's own error on MediaPipe's landmarks is then not
measured here.

Run: ``GLOG_minloglevel=2 .venv/bin/python scripts/evaluate_monocular.py
[--pose-model full|heavy] [--cache-dir /tmp] [--json out.json] [--height]``
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from calibration.importers import caliscope, qualisys
from calibration.refine import RigRefineSettings, refine_rig
from capture.pose_models import DEFAULT_MODEL, MODELS
from iaso.paths import SHARED_DATA
from iaso.rig import Camera, Rig
from iaso.skeleton import LIMB_JOINTS
from monocular.camera import MonoCamera
from monocular.evaluation import (
    Distances,
    angle_errors,
    pelvis,
    pose_model_errors,
    rigid_alignment,
    rmse,
)
from monocular.labels import mirror
from monocular.stature import skeleton_stature_m
from monocular.take import MonocularResult, MonocularSettings, process_monocular
from triangulation.filters import butterworth_zero_phase
from triangulation.offline import process_offline

LEGS = ("left_knee_flexion_deg", "right_knee_flexion_deg", "left_hip_flexion_deg",
        "right_hip_flexion_deg", "trunk_inclination_deg")
ARMS = ("left_elbow_flexion_deg", "right_elbow_flexion_deg", "left_shoulder_flexion_deg",
        "right_shoulder_flexion_deg", "left_shoulder_abduction_deg",
        "right_shoulder_abduction_deg")
TUNED_ON = ("demo", "cam01")
CALISCOPE = SHARED_DATA / "charuco_4cam"


@dataclass
class Take:
    name: str
    fps: float
    rig: Rig
    keypoints: np.ndarray  # (C, F, 33, 3)
    world: np.ndarray
    angles: tuple[str, ...]
    refine: RigRefineSettings = field(default_factory=RigRefineSettings)


def landmarks(videos: list[Path], cache: Path | None, model: str):
    """MediaPipe keypoints and world landmarks (C, F, 33, 3) of synchronised videos,
    cached in ``cache`` (an npz naming its model)."""
    if cache is not None and cache.is_file():
        z = np.load(cache)
        if "model" in z.files and str(z["model"]) == model:
            return z["keypoints"], z["world"]
    from capture.pose import PoseSettings, estimate_videos

    kp, wl = estimate_videos(videos, PoseSettings(model=model))
    if cache is not None:
        np.savez(cache, keypoints=kp, world=wl, model=np.array(model))
    return kp, wl


def demo_take(cache_dir: Path | None, model: str) -> Take:
    from capture.samples import demo_videos, fetch_demo

    demo = fetch_demo()
    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    cache = cache_dir / f"iaso_mono_demo_{model}.npz" if cache_dir else None
    kp, wl = landmarks(demo_videos(demo), cache, model)
    return Take("demo", 60.0, rig, kp, wl, LEGS)


def caliscope_take(cache_dir: Path | None, model: str) -> Take | None:
    if not CALISCOPE.is_dir():
        print(f"caliscope recording not found at {CALISCOPE}: skipped")
        return None
    rig = caliscope.read(CALISCOPE / "camera_array.toml")
    videos = [CALISCOPE / "calibration" / "extrinsic" / f"cam_{k}.mp4" for k in range(4)]
    cache = cache_dir / f"iaso_mono_caliscope_{model}.npz" if cache_dir else None
    kp, wl = landmarks(videos, cache, model)
    # a seated man seen from the waist up at 6 fps: half the take holds fewer than the 100
    # views per camera the refinement asks of a whole body by default
    return Take("caliscope", 6.0, rig, kp, wl, ARMS, RigRefineSettings(min_camera_views=40))


def reference(take: Take) -> tuple[np.ndarray, list[Rig]]:
    """All cameras triangulated, each half of the take with the rig refined on the other;
    (points (F, 33, 3) in the calibration's frame, the rig used for each frame's half)."""
    F = take.keypoints.shape[1]
    halves = (slice(0, F // 2), slice(F // 2, F))
    points = np.full((F, 33, 3), np.nan)
    rigs: list[Rig] = []
    for test, train in ((halves[0], halves[1]), (halves[1], halves[0])):
        rig = refine_rig(take.rig, take.keypoints[:, train], take.refine).rig
        points[test] = process_offline(rig, take.keypoints, take.world, take.fps).points[test]
        rigs.append(rig)
    return points, rigs


def _in_camera(cam: Camera, points: np.ndarray) -> np.ndarray:
    return points @ cam.rotation_matrix.T + cam.translation


def _camera_frame(result: MonocularResult) -> np.ndarray:
    """The final (gap-filled, low-passed) landmarks back in the camera frame."""
    if result.room is None:
        return result.points
    return result.room.to_camera(result.points)


def _floor_error(result: MonocularResult, cam: Camera, up_axis: str) -> str:
    if result.floor is None:
        return "no floor found"
    up = np.zeros(3)
    up["xyz".index(up_axis[1])] = 1.0 if up_axis[0] == "+" else -1.0
    n = cam.rotation_matrix @ up  # the calibration's up, in the camera frame
    height = float(-(n @ cam.translation))  # camera over the calibration's z = 0
    deg = math.degrees(math.acos(float(np.clip(n @ result.floor.normal, -1, 1))))
    return (f"floor normal {deg:.1f} deg off; camera {result.floor.camera_height_m:.2f} m over "
            f"the fitted floor, {height:.2f} m over the calibration's z = 0")


def _cm(d: Distances) -> str:
    return f"{100 * d.median:5.1f} / {100 * d.p90:5.1f} cm"


def _angles(names, errors) -> str:
    return ", ".join(f"{n.replace('_deg', '').replace('_flexion', ' flex')} {e:4.1f}"
                     for n, e in zip(names, rmse(errors), strict=True))


def evaluate(take: Take, with_height: bool = False) -> dict:
    """Print one take's per-camera and overall figures; return them for --json.
    ``with_height``: each camera's skeleton scaled to the person's height as the reference
    measures it (`monocular.stature`), as a clinic's measured height would."""
    ref, rigs = reference(take)
    settings = None
    if with_height:
        height = skeleton_stature_m(ref)
        settings = MonocularSettings(subject_height_m=height) if math.isfinite(height) \
            else None
        print(f"height from the reference's skeleton: {height:.3f} m"
              + ("" if settings else " (legs or trunk not seen: not used)"))
    F = take.keypoints.shape[1]
    half = np.arange(F) >= F // 2
    limb = [int(j) for j in LIMB_JOINTS]
    print(f"\n== {take.name}: {len(take.rig)} cameras, {F} frames at {take.fps:g} fps; "
          f"angles {', '.join(take.angles)}")
    pooled: dict[str, dict[str, list]] = {}
    out = {}
    for c, cam in enumerate(take.rig.cameras):
        own = [r.cameras[c] for r in rigs]  # this camera's refined pose, per half
        ref_cam = np.where(half[:, None, None], _in_camera(own[1], ref),
                           _in_camera(own[0], ref))
        mono = MonoCamera(Camera(cam.name, cam.size, cam.matrix, cam.distortions),
                          f"{take.name} calibration", assumed=False)
        result = process_monocular(take.keypoints[c], take.world[c], mono, take.fps,
                                   settings, where=f"{take.name} {cam.name}")
        if result.height_scale is not None:
            print(f"{cam.name}: MediaPipe's skeleton scaled by {result.height_scale:.3f} to "
                  "the height")
        after = _camera_frame(result)
        cutoff = min(6.0, 0.45 * take.fps)
        before = butterworth_zero_phase(take.world[c], take.fps, cutoff)
        # the 2D and world landmarks as the path used them (left and right put back)
        world = mirror(take.world[c], result.relabelled)
        placed = result.placement.apply(world)
        uv = cam.undistort_points(mirror(take.keypoints[c], result.relabelled)[..., :2])
        rays = np.concatenate([uv, np.ones((*uv.shape[:2], 1))], -1) @ np.linalg.inv(
            cam.matrix).T
        ceiling = butterworth_zero_phase(rays * ref_cam[..., 2:3], take.fps, cutoff)
        mp_depth = butterworth_zero_phase(rays * placed[..., 2:3], take.fps, cutoff)
        errs = {
            "before": angle_errors(before, "-y", ref_cam, "-y", take.angles),
            "after": angle_errors(after, "-y", ref_cam, "-y", take.angles),
            "2D at true depth": angle_errors(ceiling, "-y", ref_cam, "-y", take.angles),
            "2D at MediaPipe depth": angle_errors(mp_depth, "-y", ref_cam, "-y", take.angles),
        }
        if "trunk_inclination_deg" in take.angles:  # the trunk to each result's vertical
            k = take.angles.index("trunk_inclination_deg")
            true_up = _up_in_camera(own, half, take.rig.up_axis)
            errs["after"][:, k] = _trunk(after, result) - _trunk_to(ref_cam, true_up)
            errs["before"][:, k] = _trunk_to(before, np.array([0.0, -1.0, 0.0])) \
                - _trunk_to(ref_cam, true_up)
        pel = np.linalg.norm(pelvis(after) - pelvis(ref_cam), axis=-1)
        aligned = rigid_alignment(after, ref_cam)
        pel_al = np.linalg.norm(pelvis(aligned) - pelvis(ref_cam), axis=-1)
        limb_al = np.linalg.norm(aligned[:, limb] - ref_cam[:, limb], axis=-1)
        d = {"pelvis": Distances.of(pel), "pelvis_aligned": Distances.of(pel_al),
             "limb_aligned": Distances.of(limb_al)}
        held = (take.name, cam.name) != TUNED_ON
        tag = "" if held else " (tuning camera)"
        print(f"{cam.name}{tag}: {_floor_error(result, own[0], take.rig.up_axis)}; "
              f"{len(result.warnings)} warning(s)")
        pm = pose_model_errors(world, uv, ref_cam, cam.matrix, take.fps)
        print(f"  MediaPipe's own errors: depth relative to the hips {100 * pm.depth_rms_m:.1f} "
              f"cm RMS, wandering over {pm.depth_corr_s:.2f} s; 2D {pm.pixel_median:.1f} px "
              f"median ({cam.size[1]} px tall)")
        print(f"  pelvis median / p90: {_cm(d['pelvis'])} without alignment, "
              f"{_cm(d['pelvis_aligned'])} after one rigid alignment (limb joints "
              f"{_cm(d['limb_aligned'])}); before: hip-centred, no position")
        for stage, e in errs.items():
            print(f"  {stage:22s} RMSE deg: {_angles(take.angles, e)}")
            pooled.setdefault("all", {}).setdefault(stage, []).append(e)
            if held:
                pooled.setdefault("held-out", {}).setdefault(stage, []).append(e)
        for key in ("pelvis", "pelvis_aligned"):
            pooled.setdefault("all", {}).setdefault(key, []).append(
                pel if key == "pelvis" else pel_al)
            if held:
                pooled.setdefault("held-out", {}).setdefault(key, []).append(
                    pel if key == "pelvis" else pel_al)
        out[cam.name] = {"angles_rmse_deg": {s: dict(zip(take.angles, rmse(e).round(2).tolist(),
                                                          strict=True))
                                             for s, e in errs.items()},
                         **{k: [round(v.median, 4), round(v.p90, 4)] for k, v in d.items()},
                         "warnings": list(result.warnings)}
    for group, stages in pooled.items():
        print(f"overall, {group} cameras:")
        for key in ("pelvis", "pelvis_aligned"):
            print(f"  {key:22s} median / p90: {_cm(Distances.of(np.concatenate(stages[key])))}")
        for stage in ("before", "after", "2D at true depth", "2D at MediaPipe depth"):
            e = np.concatenate(stages[stage])
            print(f"  {stage:22s} RMSE deg: {_angles(take.angles, e)}")
        b, a = rmse(np.concatenate(stages["before"])), rmse(np.concatenate(stages["after"]))
        print("  before / after:        " + ", ".join(
            f"{n.replace('_deg', '')} {x / y:.2f}x" for n, x, y in zip(take.angles, b, a,
                                                                       strict=True)))
    return out


def _up_in_camera(own: list[Camera], half: np.ndarray, up_axis: str) -> np.ndarray:
    up = np.zeros(3)
    up["xyz".index(up_axis[1])] = 1.0 if up_axis[0] == "+" else -1.0
    return np.where(half[:, None], own[1].rotation_matrix @ up, own[0].rotation_matrix @ up)


def _trunk_to(points: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Trunk inclination (deg) to ``up`` ((3,) or (F, 3)), as `kinematics.angles` has it."""
    mid_hip = 0.5 * (points[:, 23] + points[:, 24])
    trunk = 0.5 * (points[:, 11] + points[:, 12]) - mid_hip
    up = np.broadcast_to(up, trunk.shape)
    c = np.einsum("fi,fi->f", trunk, up) / np.linalg.norm(trunk, axis=-1) \
        / np.linalg.norm(up, axis=-1)
    return np.degrees(np.arccos(np.clip(c, -1, 1)))


def _trunk(after: np.ndarray, result: MonocularResult) -> np.ndarray:
    """The single camera's own vertical: its floor's normal (the image's up without one)."""
    up = result.floor.normal if result.floor is not None else np.array([0.0, -1.0, 0.0])
    return _trunk_to(after, up)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pose-model", choices=tuple(MODELS), default=DEFAULT_MODEL)
    parser.add_argument("--cache-dir", type=Path, help="keep MediaPipe's output here")
    parser.add_argument("--json", type=Path, help="write the per-camera figures here")
    parser.add_argument("--height", action="store_true",
                        help="scale each camera's skeleton to the person's height, taken "
                        "from the reference's skeleton (what iaso process --height-m does "
                        "with a measured one)")
    args = parser.parse_args()
    print(f"{args.pose_model} pose model; fit settings chosen on {' '.join(TUNED_ON)} only")
    results = {}
    for take in (demo_take(args.cache_dir, args.pose_model),
                 caliscope_take(args.cache_dir, args.pose_model)):
        if take is not None:
            results[take.name] = evaluate(take, args.height)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
