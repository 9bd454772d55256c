"""``iaso export rosbag``: a recorded session's topics as a ROS 2 bag (rosbags; no ROS needed).

The bag holds what ``iaso record --publish`` would have published live, stamped with the
capture clock: ``<prefix>/posture``, ``posture_change``, ``position``, ``skeleton`` and, when
the TUG analysis wrote ``tug_phases.csv`` into the session, ``tug_phase``. Messages are
serialised by the same IDL types the publisher writes to DDS (byte-identical to ROS 2 CDR,
see tests/robot/test_wire.py); message definitions are ROS 2 Galactic's, or Humble's with
``distro="humble"``.
"""

from __future__ import annotations

import csv
import itertools
import logging
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from iaso import csvio
from iaso.errors import InputFileError, RecordingError, UsageError
from iaso.privacy import secure_tree
from iaso.progress import Report, no_progress
from iaso.session import POSE3D_FILE, read_session_info
from iaso.units import require_metres
from robot import convert
from robot.dds import DEFAULT_TOPIC_PREFIX, check_topic_prefix
from robot.publisher import frame_id_for

log = logging.getLogger(__name__)
TUG_PHASES_FILE = "tug_phases.csv"


def _unix_times(table: csvio.Pose3DTable, start_unix: float) -> np.ndarray:
    """Per-row unix time; rows without one get the session start + their time line offset."""
    unix = np.asarray(table.unix_time, dtype=np.float64).copy()
    known = np.isfinite(unix)
    offset = float(np.median(unix[known] - table.time_s[known])) if known.any() else \
        start_unix - float(table.time_s[0])
    unix[~known] = table.time_s[~known] + offset
    return unix


def _tug_phases(folder: Path) -> list[tuple[int, float, str]]:
    """(frame, time_s, phase) at each phase change of ``tug_phases.csv``; [] when absent."""
    path = folder / TUG_PHASES_FILE
    if not path.is_file():
        return []
    out: list[tuple[int, float, str]] = []
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                if not out or out[-1][2] != row["phase"]:
                    out.append((int(row["frame"]), float(row["time_s"]), row["phase"]))
    except (KeyError, ValueError) as err:
        raise InputFileError(f"{path}: expected columns frame,time_s,phase ({err})") from err
    return out


def session_messages(folder: Path, distro: str = "galactic") -> Iterator[tuple[str, int, object]]:
    """(topic name, stamp ns, IDL message) in time order for a session folder."""
    info = read_session_info(folder)
    table = csvio.read_pose3d(folder / POSE3D_FILE)
    if len(table) == 0:
        raise InputFileError(f"{folder / POSE3D_FILE}: no frames to export")
    require_metres(table.points, str(folder / POSE3D_FILE))
    frame_id = frame_id_for(info.world_frame if info.mode == "multi" else None)
    unix = _unix_times(table, info.start_unix)
    postures = table.extra.get("posture")
    phases = _tug_phases(folder)
    last = None
    for i in range(len(table)):
        t, ns = unix[i], convert.stamp_ns(unix[i])
        while phases and (phases[0][0] <= table.frame[i] or phases[0][1] <= table.time_s[i]):
            frame, t_phase, phase = phases.pop(0)
            # the capture clock of that frame (phase times in the CSV are rounded)
            t_unix = unix[i] if frame == table.frame[i] else float(
                np.interp(t_phase, table.time_s, unix))
            yield "tug_phase", convert.stamp_ns(t_unix), convert.posture_message(phase)
        if postures is not None:
            label = postures[i] or "unknown"
            yield "posture", ns, convert.posture_message(label)
            if label != last:
                last = label
                yield "posture_change", ns, convert.posture_message(label)
        position = convert.position_message(table.points[i], t, frame_id)
        if position is not None:
            yield "position", ns, position
        yield "skeleton", ns, convert.skeleton_message(table.points[i], t, frame_id,
                                                       distro=distro)


def export_rosbag(session: Path, out: Path, *, topic_prefix: str = DEFAULT_TOPIC_PREFIX,
                  storage: str = "sqlite3", distro: str = "galactic",
                  progress: Report | None = None) -> dict[str, int]:
    """Write ``session``'s topics into the new bag folder ``out``; message count per topic.

    ``distro`` (``galactic`` or ``humble``) picks the message definitions stored in the bag;
    ``progress`` (`iaso.progress`) hears of the messages written (their number is not known
    beforehand).
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from robot.msgs import ROS_TYPES

    session, out = Path(session), Path(out)
    check_topic_prefix(topic_prefix)
    if out.exists():
        raise UsageError(f"{out}: already exists; rosbag2 writes a new folder")
    stores = {"galactic": Stores.ROS2_GALACTIC, "humble": Stores.ROS2_HUMBLE}
    if distro not in stores:
        raise UsageError(f"--ros-distro must be one of {', '.join(stores)}, got {distro!r}")
    typestore = get_typestore(stores[distro])
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    counts: dict[str, int] = {}
    connections = {}
    messages = session_messages(session, distro)  # read errors surface before the bag is created
    first = next(messages)
    try:
        with Writer(out, version=8, storage_plugin=plugin) as writer:
            for name, ns, msg in itertools.chain([first], messages):
                if name not in connections:
                    connections[name] = writer.add_connection(
                        f"{topic_prefix}/{name}", ROS_TYPES[type(msg)], typestore=typestore)
                writer.write(connections[name], ns, msg.serialize(use_version_2=False))
                counts[name] = counts.get(name, 0) + 1
                if (written := sum(counts.values())) % 256 == 0:
                    (progress or no_progress)(written, 0, f"messages into {out.name}")
    except OSError as err:
        raise RecordingError(f"{out}: cannot write the bag ({err.strerror})") from err
    secure_tree(out)  # a patient's take: private like the session it comes from
    return counts

