"""``iaso process``: re-run pose and triangulation offline from a session's raw videos.

Every frame of ``camN.mp4`` goes through MediaPipe again (nothing is dropped offline); each
camera's landmarks are interpolated to the instants' times from its frames' capture times
(`triangulation.time_align`: unsynchronised cameras expose up to half a frame apart); the
whole take is then triangulated in one batch with outlier views rejected and left/right swaps
corrected, short gaps are interpolated and a zero-phase low-pass is applied. ``pose3d.csv``
gets the processed values, ``pose3d_raw.csv`` the raw triangulation, ``angles.csv`` the joint
angles of the processed values (`kinematics`), and ``session.json`` the new quality figures.
The old files are replaced only once the new ones are complete.
"""

from __future__ import annotations

import contextlib
import copy
import logging
import os
import shutil
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from calibration.toml_io import rig_from_dict, rig_to_dict
from capture.consumer import Instant, Pairing, TakeConsumer
from capture.fusion import check_frame_size, match_rig
from capture.pose import PoseSettings
from capture.pose_models import DEFAULT_MODEL
from capture.producer import LocalProducer, ProducerSettings
from capture.quality import world_landmarks_result
from capture.recorder import RecorderOptions, SessionRecorder, prepare_folder
from iaso import csvio
from iaso.errors import InputFileError, UsageError
from iaso.lock import SessionLock
from iaso.privacy import secure_files
from iaso.progress import Report, no_progress
from iaso.rig import Rig
from iaso.session import (
    POSE3D_FILE,
    SessionInfo,
    SessionStatus,
    pose2d_name,
    read_session_info,
    video_name,
    write_session_info,
)
from iaso.skeleton import N_LANDMARKS
from iaso.sources import open_source
from kinematics.table import ANGLES_FILE
from triangulation.quality import quality_summary
from triangulation.time_align import align_to_instants, max_gap_for

if TYPE_CHECKING:
    from triangulation.landmarks import Triangulated

log = logging.getLogger(__name__)
RAW_FILE = "pose3d_raw.csv"


class _Collector:
    """Gathers every instant's 2D and world landmarks for the batch step in blocks of
    `BLOCK` instants (a take's instants as Python objects cost ~3.6 kB each, and stacking
    them made a second copy); `arrays` moves the blocks into the take's arrays one by
    one, so a take is held about once. World landmarks are kept as float32: MediaPipe's
    own precision, so nothing is lost and a long take costs a quarter less."""

    BLOCK = 1024

    def __init__(self, n: int):
        self.n = n
        self.count = 0
        #: per block: time_s and unix time (B, 2); keypoints (B, C, 33, 3); world (B, C,
        #: 33, 3) float32; each camera's frame time (B, C)
        self._blocks: list[tuple[np.ndarray, ...]] = []

    def __call__(self, inst: Instant) -> None:
        i = self.count % self.BLOCK
        if i == 0:
            shape = (self.BLOCK, self.n, N_LANDMARKS, 3)
            self._blocks.append((np.full((self.BLOCK, 2), np.nan), np.full(shape, np.nan),
                                 np.full(shape, np.nan, dtype=np.float32),
                                 np.full((self.BLOCK, self.n), np.nan)))
        time, kp, world, captured = self._blocks[-1]
        for cam, s in inst.samples.items():
            kp[i, cam], world[i, cam] = s.keypoints, s.world
            captured[i, cam] = s.time_s
        time[i] = inst.time_s, inst.unix_time_s
        self.count += 1

    def arrays(self) -> tuple[np.ndarray, ...]:
        """(time_s (F,), unix time (F,), keypoints (C, F, 33, 3), world (C, F, 33, 3)
        float32, captured (C, F)) of the instants so far; the collector is left empty."""
        f, c = self.count, self.n
        time, captured = np.empty((f, 2)), np.empty((c, f))
        kp = np.empty((c, f, N_LANDMARKS, 3))
        world = np.empty((c, f, N_LANDMARKS, 3), dtype=np.float32)
        for lo in range(0, f, self.BLOCK):
            b_time, b_kp, b_world, b_captured = self._blocks.pop(0)
            hi = min(f, lo + self.BLOCK)
            time[lo:hi] = b_time[:hi - lo]
            kp[:, lo:hi] = b_kp[:hi - lo].transpose(1, 0, 2, 3)
            world[:, lo:hi] = b_world[:hi - lo].transpose(1, 0, 2, 3)
            captured[:, lo:hi] = b_captured[:hi - lo].T
        self.count = 0
        return time[:, 0].copy(), time[:, 1].copy(), kp, world, captured


@dataclass
class _Batch:
    """What the batch step made of a take's instants: times (F,), their unix times (F,),
    each camera's frame time (C, F), the raw 3D (`Triangulated`), the final points (F, 33,
    3), camera 0's visibility (F, 33) for a one-camera take, and the figures for
    ``session.json`` (time alignment of a calibrated take, the monocular fit's)."""

    time_s: np.ndarray
    unix_s: np.ndarray
    captured_s: np.ndarray
    raw: Triangulated
    points: np.ndarray
    visibility: np.ndarray | None = None
    timing: dict | None = None
    monocular: dict | None = None


@dataclass
class ProcessResult:
    folder: Path
    frames: int
    quality: dict
    #: True when the take had been interrupted: these frames are what it left.
    recovered: bool = False

    def __str__(self) -> str:
        q = self.quality
        rep = (q.get("reprojection_px") or {}).get("limb") or {}
        parts = [f"processed {self.folder}: {self.frames} frames"
                 + (" recovered from an interrupted take" if self.recovered else "")]
        if rep.get("median") is not None:
            parts.append(f"reprojection (limb joints) median {rep['median']:.1f} px, "
                         f"p90 {rep['p90']:.1f} px")
        cv = q.get("bone_length_cv_percent", {})
        for stage in ("raw", "final"):
            c = cv.get(stage) or {}
            if c.get("thigh") is not None and c.get("shank") is not None:
                parts.append(f"bone length CV {stage}: thigh {c['thigh']:.1f} %, "
                             f"shank {c['shank']:.1f} %")
        return "; ".join(parts)


def _batch_3d(collector: _Collector, info: SessionInfo, rig: Rig | None, camera, *,
              cutoff_hz: float | None, max_gap_s: float, min_visibility: float,
              where: str) -> _Batch:
    """The 3D of the collected instants: a calibrated take's views moved to their instants,
    triangulated robustly and refined (`triangulation.offline`), or camera 0 alone in the
    room frame. The take's arrays are let go as soon as they are used (world landmarks
    after the triangulation, keypoints at the end)."""
    t, unix, kp, world, captured = collector.arrays()
    fps = 1.0 / float(np.median(np.diff(t))) if t.size > 1 else info.sources[0].fps
    if camera is not None:
        raw, final, mono = _single_camera_3d(info, camera, kp, world.astype(np.float64), fps,
                                             cutoff_hz, max_gap_s, where)
        return _Batch(t, unix, captured, raw, final, visibility=kp[0, ..., 2].copy(),
                      monocular=mono)
    from triangulation.offline import OfflineSettings, process_triangulated
    from triangulation.robust import RobustSettings, triangulate_robust

    timing = _align_in_time(captured, kp, world, t, fps)
    settings = OfflineSettings(robust=RobustSettings(min_visibility=min_visibility),
                               max_gap_s=max_gap_s, cutoff_hz=cutoff_hz)
    raw = triangulate_robust(rig, kp, world, settings.robust)
    del world
    result = process_triangulated(rig, kp, raw, fps, settings)
    return _Batch(t, unix, captured, result.raw, result.points, timing=timing)


def _single_camera_3d(info: SessionInfo, camera, kp: np.ndarray, world: np.ndarray,
                      fps: float, cutoff_hz: float | None, max_gap_s: float, where: str):
    """Camera 0 alone in the room frame (`monocular.take`): (raw `Triangulated` whose
    errors are the fit's reprojection, final points (F, 33, 3), the figures for
    ``session.json``); ``info`` gets the frame, the intrinsics and the warnings."""
    from monocular.take import MonocularSettings, process_monocular

    settings = MonocularSettings(cutoff_hz=cutoff_hz, max_gap_s=max_gap_s,
                                 subject_height_m=info.settings.get("subject_height_m"))
    result = process_monocular(kp[0], world[0], camera, fps, settings, where=where)
    info.world_frame, info.up_axis = result.world_frame, result.up_axis
    info.settings["intrinsics"] = camera.to_dict()
    info.warnings = list(result.warnings)
    raw = world_landmarks_result(result.raw)
    raw.err_px[...] = np.where(raw.ncams > 0, result.reprojection_px, np.nan)
    return raw, result.points, result.summary()


def session_camera(info: SessionInfo, where: str):
    """The single-camera session's intrinsics: those it was recorded or processed with
    (``settings.intrinsics``), else the field-of-view default for its frame size."""
    from monocular.camera import MonoCamera, assumed_camera

    held = info.settings.get("intrinsics")
    if held:
        return MonoCamera.from_dict(held, f"{where} settings.intrinsics")
    src = info.sources[0]
    return assumed_camera(src.name, (src.width, src.height))


def process_session(folder: str | os.PathLike[str], *, cutoff_hz: float | None = 6.0,
                    max_gap_s: float = 0.2, calibration: Rig | None = None,
                    calibration_cameras: Sequence[str] | None = None,
                    pose_model: str = DEFAULT_MODEL,
                    progress: Report | None = None, intrinsics=None,
                    height_m: float | None = None) -> ProcessResult:
    """Re-process a session folder in place; see the module docstring.

    ``calibration`` replaces the session's own (e.g. one refined with ``iaso calibration
    refine``): its cameras are matched to the session's sources by ``calibration_cameras``,
    else by name, else by position when the counts agree; the frame sizes are checked, and
    ``session.json`` keeps the new one. ``pose_model`` is the MediaPipe landmark model run
    over the videos (`capture.pose_models.MODELS`; heavy is the more accurate offline).
    ``progress`` hears of every instant estimated (`iaso.progress`).

    A single-camera session is placed in its room frame (`monocular.take`) with
    ``intrinsics`` (a `monocular.camera.MonoCamera`), else the ones it was recorded with,
    else the field-of-view default (flagged in ``session.json``); ``height_m``, the person's
    measured height, scales its skeleton (`monocular.stature`) and is kept in
    ``session.json`` for the next run.
    """
    folder = Path(folder)
    info = read_session_info(folder)  # an interrupted take is marked so here
    with SessionLock(folder, "iaso process"):
        return _process_locked(folder, info, cutoff_hz=cutoff_hz, max_gap_s=max_gap_s,
                               calibration=calibration,
                               calibration_cameras=calibration_cameras, pose_model=pose_model,
                               progress=progress, intrinsics=intrinsics, height_m=height_m)


def _process_locked(folder: Path, info: SessionInfo, *, cutoff_hz, max_gap_s, calibration,
                    calibration_cameras, pose_model, progress, intrinsics,
                    height_m) -> ProcessResult:
    pose = PoseSettings(model=pose_model)
    specs = [folder / video_name(s.index) for s in info.sources]
    for p in specs:
        if not p.is_file():
            raise InputFileError(f"{p}: raw video missing; cannot re-process this session")
    if calibration is not None:
        _use_calibration(info, calibration, folder, calibration_cameras)
    if intrinsics is not None:
        _use_intrinsics(info, intrinsics, folder)
    if height_m is not None:
        _use_height(info, height_m, folder)
    rig = rig_from_dict(info.calibration, f"{folder}/session.json calibration") \
        if info.mode == "multi" and info.calibration else None
    camera = session_camera(info, f"{folder}/session.json") if rig is None else None
    min_vis = float(info.settings.get("min_visibility", 0.5))  # the take's own
    work = folder / ".process"
    shutil.rmtree(work, ignore_errors=True)
    collector = _Collector(len(specs))
    # The posture model is built while the videos are decoded and estimated (it needs no
    # frames), so the end of the run does not wait for it.
    model: dict = {}
    builder = threading.Thread(target=lambda: model.update(posture=_posture_model()),
                               name="posture-model", daemon=True)
    builder.start()
    _estimate(specs, info, rig, work, pose, collector, progress or no_progress)
    if not collector.count:
        raise InputFileError(f"{folder}: videos hold no frames")
    batch = _batch_3d(collector, info, rig, camera, cutoff_hz=cutoff_hz, max_gap_s=max_gap_s,
                      min_visibility=min_vis, where=str(specs[0]))
    t, tri, final = batch.time_s, batch.raw, batch.points
    table = csvio.Pose3DTable(np.arange(t.size), t, batch.unix_s, tri.points,
                              tri.err_px, tri.ncams)
    csvio.write_pose3d(work / RAW_FILE, table)
    table.points = final
    builder.join()
    table.extra = _posture_columns(final, t, info.up_axis, model.get("posture"))
    csvio.write_pose3d(work / POSE3D_FILE, table)
    _write_angles(work, table, info.up_axis, batch.visibility)
    for name in [RAW_FILE, POSE3D_FILE, ANGLES_FILE,
                 *(pose2d_name(s.index) for s in info.sources)]:
        os.replace(work / name, folder / name)
    shutil.rmtree(work, ignore_errors=True)
    info.quality = {"mode": info.mode, **quality_summary(tri, final),
                    "processed": {"cutoff_hz": cutoff_hz, "max_gap_s": max_gap_s,
                                  "pose_model": pose.name}}
    if batch.timing is not None:
        info.quality["processed"]["time_alignment"] = batch.timing
    if camera is not None:
        info.quality.pop("reprojection_px")
        info.quality["monocular"] = batch.monocular
    if info.status == SessionStatus.INTERRUPTED:
        info.quality["processed"]["recovered"] = {
            "frames_3d": int(t.size), "duration_s": round(float(t[-1] - t[0]), 3),
            "video_frames": [int(np.isfinite(c).sum()) for c in batch.captured_s]}
    info.frames_3d = int(t.size)
    info.duration_s = float(t[-1] - t[0])
    write_session_info(folder, info)
    secure_files([folder / RAW_FILE, folder / POSE3D_FILE, folder / ANGLES_FILE,
                  *(folder / pose2d_name(s.index) for s in info.sources)])
    return ProcessResult(folder, int(t.size), info.quality,
                         recovered=info.status == SessionStatus.INTERRUPTED)


def _write_angles(work: Path, table: csvio.Pose3DTable, up_axis: str,
                  visibility: np.ndarray | None) -> None:
    """``angles.csv`` of the processed points; a one-camera take's confidence from camera
    0's ``visibility`` (F, 33), a calibrated one's from its views."""
    from kinematics.confidence import visibility_confidence
    from kinematics.session import angles_of_table
    from kinematics.table import write_angles

    conf = None if visibility is None else visibility_confidence(visibility)
    write_angles(work / ANGLES_FILE, angles_of_table(table, up_axis, conf))


def _estimate(specs: list[Path], info: SessionInfo, rig: Rig | None, work: Path,
              pose: PoseSettings, collector: _Collector, progress: Report) -> None:
    """Every frame of the session's videos through MediaPipe, paired into instants (a
    `TakeConsumer` without a fuser: the 3D is made in one batch afterwards) for
    ``collector``, each reported to ``progress``; the 2D rows are written into ``work``."""
    total = max((s.frames for s in info.sources), default=0)
    work_info = copy.deepcopy(info)  # the work folder's own description, dropped after
    with contextlib.ExitStack() as stack:
        sources = [stack.enter_context(open_source(str(p), cam, time_offset_s=s.video_start_s))
                   for cam, (p, s) in enumerate(zip(specs, info.sources, strict=True))]
        if rig is not None:  # the session's calibration is in source order
            for cam, src in enumerate(sources):
                check_frame_size(src.spec, src.size, rig, cam)
        prepare_folder(work, overwrite=True)
        recorder = SessionRecorder(work, work_info, [s.size for s in sources],
                                   [s.fps for s in sources], RecorderOptions(write_video=False))
        what = f"pose ({pose.name} model)"
        consumer = TakeConsumer(work_info, fuser=None, recorder=recorder, listeners=[
            collector, lambda _: progress(collector.count, total, what)], keep_images=False)
        fps = max(s.fps for s in sources)
        status = LocalProducer(sources, ProducerSettings(pose=pose),
                               threading.Event()).take(consumer, Pairing(0.5 / fps, fps, False))
    if status is SessionStatus.STOPPED:  # Ctrl-C: the session's files stay as they were
        raise KeyboardInterrupt


def _align_in_time(captured_s, kp, world, t, fps) -> dict:
    """Unsynchronised cameras: each view moved, in place, to its instant's time
    (`triangulation.time_align`); the summary for ``session.json``."""
    aligned = align_to_instants(captured_s, kp, world, t, max_gap_s=max_gap_for(fps),
                                in_place=True)
    return {"camera_offsets_ms": [None if o != o else round(1000 * o, 2)
                                  for o in aligned.offsets_s],
            "views_moved_to_instant": [int(n) for n in aligned.interpolated]}


def _use_intrinsics(info: SessionInfo, camera, folder: Path) -> None:
    """Put ``camera``'s intrinsics (a `monocular.camera.MonoCamera`) into a single-camera
    session's ``info``, its frame size checked against the session's video."""
    _refuse_calibrated(info, folder, "--intrinsics")
    src = info.sources[0]
    check_frame_size(f"{folder / video_name(src.index)}", (src.width, src.height),
                     Rig([camera.camera]), 0)
    info.settings["intrinsics"] = camera.to_dict()


def _use_height(info: SessionInfo, height_m: float, folder: Path) -> None:
    """Keep the person's height in a single-camera session's ``info``."""
    from monocular.stature import check_height

    _refuse_calibrated(info, folder, "--height-m", " measure the body's size")
    info.settings["subject_height_m"] = check_height(height_m)


def _refuse_calibrated(info: SessionInfo, folder: Path, flag: str, why: str = "") -> None:
    """`UsageError` naming ``flag``, an option of single-camera sessions, when ``info`` is
    a calibrated one (``why``: what its cameras do instead, after their count)."""
    if len(info.sources) != 1 and info.mode == "multi":
        raise UsageError(f"{folder}: {flag} is for a single-camera session; this one is "
                         f"calibrated ({len(info.sources)} cameras{why})")


def _use_calibration(info, calibration: Rig, folder: Path,
                     cameras: Sequence[str] | None = None) -> None:
    """Put ``calibration``, matched to the session's sources, into ``info``."""
    if len(info.sources) < 2:
        raise UsageError(f"{folder}: a single-camera session cannot be triangulated with a "
                         "calibration; it needs two or more sources")
    rig = match_rig(calibration, [s.name for s in info.sources], cameras)
    for cam, s in enumerate(info.sources):
        check_frame_size(f"{folder / video_name(s.index)}", (s.width, s.height), rig, cam)
    info.calibration = rig_to_dict(rig)
    info.mode, info.world_frame, info.up_axis = "multi", rig.world_frame, rig.up_axis


def _posture_model():
    from classifier.model import default_neighbours

    return default_neighbours()


def _posture_columns(points: np.ndarray, time_s: np.ndarray, up_axis: str,
                     model=None) -> dict[str, list[str]]:
    from classifier.labelling import label_recording

    model = model if model is not None else _posture_model()
    labels, conf = label_recording(points, time_s, up_axis, model, offline=True)
    return {"posture": list(labels),
            "posture_confidence": ["" if c != c else f"{c:.3f}" for c in conf]}
