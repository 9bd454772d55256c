"""What the fuser lets in: checking camera messages against the calibration, and liveness.

Every rejected sample is dropped and counted; the reason is logged once per camera and
kind (a peer with the wrong frame size would otherwise log 60 lines a second). A camera
that sends nothing for ``silence_s`` is reported silent and the fuser goes on with the
others; when it speaks again it is reported back. A camera not heard from at all gets
``startup_s`` from the first message of any camera (a camera node loading its model).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from enum import Enum

from capture.fusion import check_frame_size
from iaso.errors import CalibrationError
from iaso.rig import Rig
from robot import msgs
from robot.convert import CameraSample, SampleError, parse_keypoints

log = logging.getLogger(__name__)


class Kind(Enum):
    FRAME = "frame"
    END = "end"
    BACK = "back"  # a silent camera delivers again (the frame follows as FRAME)


@dataclass(frozen=True)
class Event:
    kind: Kind
    camera: int
    sample: CameraSample | None = None


@dataclass
class CameraState:
    name: str
    seen: bool = False
    ended: bool = False
    silent: bool = False
    last_rx_s: float = 0.0
    last_time_s: float = float("-inf")
    received: int = 0
    dropped: int = 0
    fps: float = 0.0
    size: tuple[int, int] = (0, 0)


@dataclass
class Intake:
    """Checks ``Keypoints2D`` messages for the cameras of ``rig`` (in session order)."""

    rig: Rig
    silence_s: float = 5.0
    startup_s: float = 30.0  # a camera never heard from gets this long (MediaPipe loading)
    cameras: list[CameraState] = field(init=False)
    time_base: int | None = None
    first_rx_s: float | None = None
    foreign: dict[str, int] = field(default_factory=dict)  # unknown camera name -> drops
    _logged: set[tuple[str, str]] = field(default_factory=set)

    def __post_init__(self) -> None:
        self.cameras = [CameraState(n) for n in self.rig.names]

    def _reject(self, who: str, kind: str, reason: str) -> None:
        if (who, kind) not in self._logged:
            self._logged.add((who, kind))
            log.warning("%s; its samples are dropped (logged once)", reason)

    def receive(self, msg: msgs.Keypoints2D, now_s: float) -> list[Event]:
        """Events for one received message (empty when it is dropped)."""
        name = msg.header.frame_id
        if name not in self.rig.names:
            self.foreign[name] = self.foreign.get(name, 0) + 1
            self._reject(name, "name", f"camera {name!r} is not in the calibration "
                         f"({', '.join(self.rig.names)})")
            return []
        cam = self.rig.names.index(name)
        st = self.cameras[cam]
        st.last_rx_s = now_s
        if self.first_rx_s is None:
            self.first_rx_s = now_s
        if msg.status == msgs.STATUS_END_OF_STREAM:
            st.ended = True
            log.info("camera %s: end of stream after %d frames", name, st.received)
            return [Event(Kind.END, cam)]
        sample = self._check(cam, msg)
        if sample is None:
            st.dropped += 1
            return []
        events = []
        if st.silent or st.ended:  # it spoke again: the pairing must wait for it again
            events.append(Event(Kind.BACK, cam))
            log.warning("camera %s is back", name)
            st.silent = st.ended = False
        st.seen = True
        st.received += 1
        st.last_time_s = sample.time_s
        st.fps, st.size = sample.fps, sample.size
        return [*events, Event(Kind.FRAME, cam, sample)]

    def _check(self, cam: int, msg: msgs.Keypoints2D) -> CameraSample | None:
        name = self.rig.names[cam]
        try:
            sample = parse_keypoints(msg)
        except SampleError as err:
            self._reject(name, "malformed", f"malformed sample from {err}")
            return None
        if sample.size != self.cameras[cam].size:  # check (and warn) once per size
            try:
                check_frame_size(f"camera node {name}", sample.size, self.rig, cam)
            except CalibrationError as err:
                self._reject(name, "size", str(err))
                return None
        if self.time_base is None:
            self.time_base = sample.time_base
        elif sample.time_base != self.time_base:
            self._reject(name, "time_base", f"camera {name} stamps on a different time line "
                         f"(time_base {sample.time_base}, the others {self.time_base})")
            return None
        if sample.time_s <= self.cameras[cam].last_time_s:
            self._reject(name, "order", f"camera {name} sent time {sample.time_s:.4f} s after "
                         f"{self.cameras[cam].last_time_s:.4f} s (restarted?)")
            return None
        return sample

    def newly_silent(self, now_s: float) -> list[int]:
        """Cameras that just passed ``silence_s`` without a message (reported once)."""
        if self.first_rx_s is None:
            return []  # nobody has spoken yet: nothing to compare with
        out = []
        for cam, st in enumerate(self.cameras):
            limit = self.silence_s if st.seen else max(self.silence_s, self.startup_s)
            if not (st.ended or st.silent) and now_s - max(st.last_rx_s,
                                                           self.first_rx_s) > limit:
                st.silent = True
                out.append(cam)
        alive = [c.name for c in self.cameras if not (c.silent or c.ended)]
        for cam in out:
            st = self.cameras[cam]
            log.warning("camera %s silent for %.1f s; going on with %s", st.name,
                        now_s - max(st.last_rx_s, self.first_rx_s), ", ".join(alive) or
                        "no camera")
        return out

    @property
    def all_done(self) -> bool:
        """Every camera has ended or gone silent, and at least one ended properly (when all
        are merely silent, e.g. the network is down or the machine overloaded, wait on)."""
        return (self.first_rx_s is not None and all(c.ended or c.silent for c in self.cameras)
                and any(c.ended for c in self.cameras))
