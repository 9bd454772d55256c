"""One take driven from the GUI: the capture `Pipeline` on a worker thread.

Tk never waits on it: the GUI polls `RecordingJob.done`, `status()` and `error`, and reads
live instants from the `LatestInstant` slot it passed as a listener.
"""

from __future__ import annotations

import logging
import threading
import time
from pathlib import Path

from capture.pipeline import CameraStatus, Pipeline, PipelineSettings, RunSummary
from iaso.errors import IasoError

log = logging.getLogger(__name__)


class RecordingJob:
    """Runs ``Pipeline(specs, rig, settings, folder, listeners).run()`` on a thread."""

    def __init__(self, specs: list[str], *, calibration: Path | None, folder: Path,
                 settings: PipelineSettings, listeners: list | None = None,
                 publish: bool = False, estimators=None, intrinsics: Path | None = None):
        """``publish``: also send posture, position and skeleton as ROS 2 topics over DDS
        (`robot.publisher`, default domain and ``/iaso`` prefix); ``estimators``: warm pose
        estimators kept by the app between takes (`capture.pose.WarmEstimators`);
        ``intrinsics``: a single camera's intrinsics TOML (without a calibration)."""
        self.specs, self.calibration, self.folder = list(specs), calibration, Path(folder)
        self.intrinsics = intrinsics
        self.publish = publish
        self.estimators = estimators
        self.settings = settings
        self.listeners = list(listeners or [])
        self.pipeline: Pipeline | None = None
        self.summary: RunSummary | None = None
        self.error: IasoError | None = None
        self.started_at = 0.0
        self.ended_at: float | None = None
        self._thread = threading.Thread(target=self._run, name="recording", daemon=True)
        self._stop_requested = threading.Event()

    def start(self) -> None:
        self.started_at = time.monotonic()
        self._thread.start()

    def _run(self) -> None:
        try:
            from calibration.toml_io import load_rig
            from capture.latency import LatencyMeter

            rig = load_rig(self.calibration) if self.calibration else None
            intr = load_rig(self.intrinsics) if self.intrinsics else None
            listeners = list(self.listeners)
            latency = LatencyMeter()
            if self.publish:
                from robot.publisher import open_publisher

                publisher = open_publisher(rig, latency=latency)
                listeners.append(publisher.on_instant)
            self.pipeline = Pipeline(self.specs, rig=rig, intrinsics=intr,
                                     intrinsics_source=str(self.intrinsics),
                                     settings=self.settings, folder=self.folder,
                                     listeners=listeners, latency=latency,
                                     estimators=self.estimators)
            if self._stop_requested.is_set():
                self.pipeline.stop()
            try:
                self.summary = self.pipeline.run()
            finally:
                if self.publish:
                    publisher.close()
        except IasoError as err:
            self.error = err
        except Exception as err:  # the GUI must hear of any failure
            log.exception("recording failed")
            self.error = IasoError(f"recording failed unexpectedly: {err!r}")
        finally:
            self.ended_at = time.monotonic()

    def stop(self) -> None:
        """Ask the take to end; files are closed by the pipeline thread (poll `done`)."""
        self._stop_requested.set()
        if self.pipeline is not None:
            self.pipeline.stop()

    @property
    def done(self) -> bool:
        return self.started_at > 0 and not self._thread.is_alive()

    def join(self, timeout: float | None = None) -> None:
        self._thread.join(timeout)

    @property
    def elapsed_s(self) -> float:
        end = self.ended_at if self.ended_at is not None else time.monotonic()
        return end - self.started_at if self.started_at else 0.0

    def status(self) -> list[CameraStatus]:
        return self.pipeline.status() if self.pipeline is not None else []
