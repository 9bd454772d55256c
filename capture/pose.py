"""MediaPipe Pose, one instance per camera, turned into numpy arrays at once.

The pinned wheels (mediapipe>=0.10.14,<0.10.22) carry the BlazePose detector and the *full*
landmark model, so ``model="full"`` (``model_complexity=1``) always runs offline. The
*heavy* model (``model_complexity=2``) runs once `capture.pose_models.install_heavy` has put
it in place, and is refused before that (MediaPipe would download it). A user-supplied
``.task`` file runs through the Tasks API instead.
"""

from __future__ import annotations

import logging
import sys
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from capture.pose_models import DEFAULT_MODEL, MODELS, check_model, require_model
from iaso import lazy
from iaso.errors import InputFileError, UsageError, require_unit
from iaso.skeleton import N_LANDMARKS

log = logging.getLogger(__name__)
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class PoseSettings:
    """Typed settings of the pose estimator."""

    min_detection_confidence: float = 0.5
    min_tracking_confidence: float = 0.5
    model: str = DEFAULT_MODEL  # landmark model, a key of `capture.pose_models.MODELS`
    task_model: Path | None = None  # a MediaPipe Tasks ``.task`` file instead of ``model``

    def __post_init__(self) -> None:
        require_unit(self, ("min_detection_confidence", "min_tracking_confidence"))
        check_model(self.model)
        if self.task_model is not None:
            if self.model != DEFAULT_MODEL:
                raise UsageError(f"a .task model and the {self.model} model exclude each other")
            if not Path(self.task_model).is_file():
                raise InputFileError(f"{self.task_model}: pose model file not found")
        elif self.model != DEFAULT_MODEL:  # full ships in the wheel
            require_model(self.model)

    @property
    def name(self) -> str:
        """The model as ``session.json`` records it: ``full``, ``heavy`` or the .task file."""
        return self.model if self.task_model is None else Path(self.task_model).name


@dataclass(frozen=True)
class PoseResult:
    """Landmarks of one frame.

    keypoints : ndarray of shape (33, 3)
        Pixel x, pixel y, visibility (floats, never rounded); NaN when no person.
    world : ndarray of shape (33, 3)
        MediaPipe world landmarks in metres (origin between the hips, y down); NaN when no
        person.
    """

    keypoints: FloatArray
    world: FloatArray

    @property
    def found(self) -> bool:
        return bool(np.isfinite(self.keypoints[:, 0]).any())


def empty_result() -> PoseResult:
    nan = np.full((N_LANDMARKS, 3), np.nan)
    return PoseResult(nan, nan.copy())


def _defer_unused_imports() -> None:
    """MediaPipe's solutions package imports its drawing helpers, which import
    ``matplotlib.pyplot`` at once, and ``import mediapipe`` imports its Tasks API, which
    only ``--task-model`` uses: CPU time of importing MediaPipe's pose solution 1.0-1.5 s,
    0.5-0.6 s with matplotlib left out, 0.3-0.4 s with both (three runs each, loaded
    development machine). `iaso.lazy` stand-ins take their places until something uses
    them, so a take starts sooner and a live take imports none of them."""
    if "mediapipe" in sys.modules:
        return
    lazy.defer("matplotlib", "matplotlib.pyplot", "mediapipe.tasks", "mediapipe.tasks.python")


class PoseEstimator:
    """One MediaPipe pose tracker for one camera (use as a context manager).

    ``estimate(image, time_s)`` returns a `PoseResult`. Instances are not shared
    between threads; MediaPipe releases the GIL, so one per camera runs in parallel.
    """

    def __init__(self, settings: PoseSettings | None = None) -> None:
        self.settings = settings or PoseSettings()
        self._solution = None
        self._landmarker = None
        self._last_ms = -1

    def __enter__(self) -> PoseEstimator:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        s = self.settings
        if s.task_model is not None:
            lazy.real("mediapipe.tasks.python")
            from mediapipe.tasks.python import BaseOptions
            from mediapipe.tasks.python.vision import (
                PoseLandmarker,
                PoseLandmarkerOptions,
                RunningMode,
            )

            opts = PoseLandmarkerOptions(
                base_options=BaseOptions(model_asset_path=str(s.task_model)),
                running_mode=RunningMode.VIDEO, num_poses=1,
                min_pose_detection_confidence=s.min_detection_confidence,
                min_tracking_confidence=s.min_tracking_confidence,
            )
            try:
                self._landmarker = PoseLandmarker.create_from_options(opts)
            except (RuntimeError, ValueError) as err:
                raise InputFileError(
                    f"{s.task_model}: not a MediaPipe pose .task model ({err})"
                ) from err
            return
        _defer_unused_imports()
        from mediapipe.python.solutions import pose as mp_pose

        if s.model != DEFAULT_MODEL:
            require_model(s.model)  # never let MediaPipe fetch a missing model
        self._solution = mp_pose.Pose(
            static_image_mode=False, model_complexity=MODELS[s.model],
            smooth_landmarks=True,
            min_detection_confidence=s.min_detection_confidence,
            min_tracking_confidence=s.min_tracking_confidence,
        )

    def close(self) -> None:
        for res in (self._solution, self._landmarker):
            if res is not None:
                res.close()
        self._solution = self._landmarker = None

    def reset(self) -> None:
        """Forget the take so far (tracking, landmark smoothing), keeping the loaded graph."""
        if self._solution is not None:
            self._solution.reset()
        elif self._landmarker is not None:
            self.close()
            self.open()

    def warm_up(self) -> None:
        """Run once on a blank frame: the first run initialises the graph's inference."""
        self.estimate(np.zeros((64, 64, 3), np.uint8))

    def estimate(self, image: npt.NDArray[np.uint8], time_s: float = 0.0, *,
                 channels: str = "bgr") -> PoseResult:
        """Landmarks of one frame of shape (H, W, 3) whose channel order is ``channels``
        ("bgr" as OpenCV delivers, or "rgb" as MediaPipe takes it)."""
        if self._solution is None and self._landmarker is None:
            self.open()
        h, w = image.shape[:2]
        rgb = image if channels == "rgb" else cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
        if self._landmarker is not None:
            return self._estimate_task(rgb, time_s, w, h)
        out = self._solution.process(rgb)
        if out.pose_landmarks is None:
            return empty_result()
        kp = np.array([(lm.x * w, lm.y * h, lm.visibility) for lm in out.pose_landmarks.landmark])
        world = np.array([(lm.x, lm.y, lm.z) for lm in out.pose_world_landmarks.landmark])
        return PoseResult(kp, world)

    def _estimate_task(self, rgb, time_s: float, w: int, h: int) -> PoseResult:
        import mediapipe as mp

        ms = max(round(time_s * 1000), self._last_ms + 1)  # Tasks need increasing stamps
        self._last_ms = ms
        out = self._landmarker.detect_for_video(mp.Image(image_format=mp.ImageFormat.SRGB,
                                                         data=np.ascontiguousarray(rgb)), ms)
        if not out.pose_landmarks:
            return empty_result()
        kp = np.array([(lm.x * w, lm.y * h, lm.visibility) for lm in out.pose_landmarks[0]])
        world = np.array([(lm.x, lm.y, lm.z) for lm in out.pose_world_landmarks[0]])
        return PoseResult(kp, world)


def _log_startup(what: str) -> None:
    from capture.latency import log_startup

    log_startup(log, what)


class WarmEstimators:
    """``n`` pose estimators opened and warmed up (`PoseEstimator.warm_up`) on threads of
    their own as soon as this is made, so the MediaPipe graphs load while the cameras open
    and the rest of a take starts (their inference runs outside the interpreter lock);
    `get` waits for one. The desktop app keeps one between takes: `recycle` resets and warms
    each estimator again in the background after a take, so the next starts at once.
    """

    def __init__(self, settings: PoseSettings, n: int):
        self.settings, self.n = settings, n
        self._estimators: list[PoseEstimator | None] = [None] * n
        self._errors: list[Exception | None] = [None] * n
        self._threads: list[threading.Thread] = []
        self._start(self._open)

    def _start(self, job) -> None:
        self._threads = [threading.Thread(target=job, args=(i,), name=f"pose-warm-{i}",
                                          daemon=True) for i in range(self.n)]
        for t in self._threads:
            t.start()

    def _open(self, i: int) -> None:
        est = PoseEstimator(self.settings)
        try:
            est.open()
            _log_startup(f"pose graph {i} open")
            est.warm_up()
            _log_startup(f"pose graph {i} warm")
        except Exception as err:  # any: `get` raises it, the take ends with it
            est.close()
            self._errors[i] = err
            return
        self._estimators[i] = est

    def _recycle(self, i: int) -> None:
        est = self._estimators[i]
        if est is not None:
            est.reset()
            est.warm_up()

    def get(self, i: int) -> PoseEstimator:
        """Estimator ``i``, once opened and warm; its opening error if any."""
        self._threads[i].join()
        if self._errors[i] is not None:
            raise self._errors[i]
        return self._estimators[i]

    def wait(self) -> None:
        """Until every estimator is open and warm (or failed)."""
        for t in self._threads:
            t.join()

    def fits(self, settings: PoseSettings, n: int) -> bool:
        """These estimators serve a take of ``n`` cameras with ``settings``."""
        return settings == self.settings and n <= self.n

    def recycle(self) -> None:
        """After a take: reset and warm every estimator again, in the background."""
        for t in self._threads:
            t.join()
        self._start(self._recycle)

    def close(self) -> None:
        for t in self._threads:
            t.join()
        for est in self._estimators:
            if est is not None:
                est.close()
        self._estimators = [None] * self.n


@dataclass(frozen=True)
class VideoPose:
    """MediaPipe landmarks of every frame of a video file (see `estimate_video`).

    keypoints, world : ndarray of shape (N, 33, 3), as `PoseResult` (NaN rows where no
        person was found).
    times_s : ndarray of shape (N,), frame times from the file's time stamps, from 0.
    """

    keypoints: FloatArray
    world: FloatArray
    times_s: FloatArray


def estimate_video(path: str | Path, settings: PoseSettings | None = None) -> VideoPose:
    """Run one `PoseEstimator` over every frame of a video file, decoded as the capture
    pipeline decodes it (`iaso.videofile.VideoFileSource`: PyAV, RGB), so scripts and
    tests see the landmarks ``iaso record`` and ``iaso process`` would. A damaged tail ends
    the video where its readable frames end, as in the pipeline; `InputFileError` when the
    file is missing or not a video."""
    from iaso.videofile import VideoFileSource

    kps, worlds, times = [], [], []
    with VideoFileSource(str(path), 0) as src, PoseEstimator(settings) as est:
        while (frame := src.read()) is not None:
            res = est.estimate(frame.image, frame.time_s, channels=frame.channels)
            kps.append(res.keypoints)
            worlds.append(res.world)
            times.append(frame.time_s)
    shape = (-1, N_LANDMARKS, 3)
    t = np.asarray(times, dtype=np.float64)
    return VideoPose(np.asarray(kps, dtype=np.float64).reshape(shape),
                     np.asarray(worlds, dtype=np.float64).reshape(shape),
                     t - (t[0] if t.size else 0.0))


def estimate_videos(paths: Sequence[str | Path], settings: PoseSettings | None = None,
                    ) -> tuple[FloatArray, FloatArray]:
    """`estimate_video` over synchronised videos of one take, cut to the shortest.

    Returns
    -------
    keypoints, world : ndarray of shape (C, F, 33, 3)
        One row per video in ``paths`` order, F the shortest video's frame count.
    """
    got = [estimate_video(p, settings) for p in paths]
    n = min(len(g.keypoints) for g in got)
    return (np.stack([g.keypoints[:n] for g in got]), np.stack([g.world[:n] for g in got]))
