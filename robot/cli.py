"""``iaso node camera``, ``iaso node fuser`` and ``iaso export rosbag`` (added to the
``iaso export`` family of `exports.cli`)."""

from __future__ import annotations

import argparse
import logging
import signal
from pathlib import Path

from capture.pose_models import DEFAULT_MODEL, MODELS
from iaso.argtypes import non_negative_int, number, positive_float, positive_int, unit_float
from iaso.errors import UsageError

log = logging.getLogger(__name__)
#: The finest sample grid of ``iaso node camera`` (Hz): the frame rate of most cameras; a
#: node that cannot estimate every frame takes every 2nd, 4th ... tick of it.
DEFAULT_SAMPLE_HZ = 60.0


def add_dds_options(p: argparse.ArgumentParser) -> None:
    """``--domain-id`` and ``--topic-prefix`` (also ``iaso record --publish``'s)."""
    p.add_argument("--domain-id", type=non_negative_int, metavar="N",
                   help="DDS domain (default: $ROS_DOMAIN_ID, else 0)")
    p.add_argument("--topic-prefix", default="/iaso", metavar="PREFIX",
                   help="ROS 2 namespace of the topics (default /iaso)")


def add_distro_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ros-distro", choices=("galactic", "humble"), default="galactic",
                   help="visualization_msgs layout: galactic (also foxy, the default) or "
                   "humble (also iron, jazzy)")


def register(sub: argparse._SubParsersAction) -> None:
    node = sub.add_parser("node", help="two-machine mode: camera nodes and a fuser over DDS")
    nsub = node.add_subparsers(dest="node", metavar="ROLE", parser_class=type(node))
    nsub.required = True
    _register_camera(nsub)
    _register_fuser(nsub)
    _extend_record(sub)
    _extend_export(sub)


def _extend_export(sub: argparse._SubParsersAction) -> None:
    """``iaso export rosbag`` (the ``iaso export`` family is `exports.cli`'s)."""
    from exports.cli import export_formats

    esub = export_formats(sub)
    if esub is None:  # exports not in this build
        return
    bag = esub.add_parser("rosbag", help="write a session's topics as a ROS 2 bag")
    bag.add_argument("session", type=Path, help="session folder")
    bag.add_argument("--out", type=Path, required=True, metavar="DIR",
                     help="bag folder to create (must not exist)")
    bag.add_argument("--topic-prefix", default="/iaso", metavar="PREFIX")
    bag.add_argument("--storage", choices=("sqlite3", "mcap"), default="sqlite3")
    add_distro_option(bag)
    bag.set_defaults(func=run_export_rosbag)


def _extend_record(sub: argparse._SubParsersAction) -> None:
    """``iaso record --publish`` (capture's command, extended here: see `capture.cli`)."""
    rec = sub.choices.get("record")
    if rec is None:  # capture not in this build
        return
    ros = rec.add_argument_group("ROS 2 topics")
    ros.add_argument("--publish", action="store_true",
                     help="publish posture, position and skeleton as ROS 2 topics over DDS")
    add_dds_options(ros)
    add_distro_option(ros)
    rec.set_defaults(record_listeners=[*rec.get_default("record_listeners"), _record_publisher])


def _record_publisher(args: argparse.Namespace, rig, latency=None):
    """The `robot.publisher.Publisher` of ``iaso record --publish``, else None."""
    if not args.publish:
        return None
    from robot.publisher import open_publisher

    return open_publisher(rig, domain_id=args.domain_id, topic_prefix=args.topic_prefix,
                          distro=args.ros_distro, latency=latency)


def _register_camera(nsub) -> None:
    cam = nsub.add_parser("camera", help="capture + pose here, publish 2D keypoints",
                          description="Runs capture and MediaPipe on one source and publishes "
                          "iaso_msgs/Keypoints2D on <prefix>/keypoints2d (see docs/robot.md).")
    cam.add_argument("--source", required=True, metavar="SRC",
                     help="camera device index, video file, image folder or glob")
    cam.add_argument("--name", required=True, help="camera name, as in the fuser's calibration")
    cam.add_argument("--realtime", action="store_true",
                     help="pace files at their frame rate and drop frames like a live camera")
    cam.add_argument("--max-frames", type=positive_int, metavar="N")
    cam.add_argument("--duration", type=positive_float, metavar="S")
    cam.add_argument("--fps", type=positive_float, help="frame rate of image-folder sources")
    cam.add_argument("--loop", action="store_true",
                     help="play a video file or image folder again at its end (an endless "
                     "camera, with --realtime)")
    cam.add_argument("--min-detection-confidence", type=unit_float, default=0.5)
    cam.add_argument("--min-tracking-confidence", type=unit_float, default=0.5)
    cam.add_argument("--pose-model", choices=tuple(MODELS), default=DEFAULT_MODEL,
                     help="MediaPipe landmark model (default full, see `iaso models`)")
    cam.add_argument("--task-model", type=Path, metavar="FILE")
    cam.add_argument("--sample-hz", type=number(float, 0.0, maximum=1000.0),
                     default=DEFAULT_SAMPLE_HZ,
                     metavar="HZ",
                     help="estimate the frames nearest the ticks of a grid at HZ on the time "
                     "line every camera node shares (wall clock for cameras, media time for "
                     "files), every 2nd, 4th ... tick when this machine cannot keep up, so "
                     "that the nodes' views pair (default %(default)g; 0: the newest frame "
                     "whenever pose estimation is free)")
    cam.add_argument("--start-at", type=positive_float, metavar="UNIX",
                     help="with --realtime: a file starts playing at this wall-clock time "
                     "(seconds since 1970), so that files played as cameras by several nodes "
                     "play the same moments together")
    cam.add_argument("--wait-fuser", type=float, default=0.0, metavar="S",
                     help="wait up to S seconds for a fuser before starting (for files)")
    add_dds_options(cam)
    cam.set_defaults(func=run_camera)


def _register_fuser(nsub) -> None:
    fus = nsub.add_parser("fuser", help="pair camera nodes, triangulate, classify, publish",
                          description="Subscribes to <prefix>/keypoints2d, pairs samples "
                          "within --max-delay-ms, triangulates, classifies, publishes the "
                          "posture topics and (with --out) records a session without video.")
    fus.add_argument("--calibration", type=Path, required=True, metavar="FILE")
    fus.add_argument("--cameras", metavar="NAMES",
                     help="comma-separated calibration cameras to expect (default: all)")
    fus.add_argument("--out", type=Path, metavar="DIR", help="record a session here")
    fus.add_argument("--overwrite", action="store_true")
    fus.add_argument("--max-delay-ms", type=positive_float, metavar="MS",
                     help="pairing threshold (default half the cameras' frame period)")
    fus.add_argument("--silence", type=positive_float, default=5.0, metavar="S",
                     help="report a camera silent after S seconds without data (default 5)")
    fus.add_argument("--min-visibility", type=unit_float, default=0.5)
    fus.add_argument("--max-frames", type=positive_int, metavar="N")
    fus.add_argument("--no-smooth", action="store_true", help="no live One-Euro filter")
    fus.add_argument("--no-classify", action="store_true", help="no posture")
    fus.add_argument("--no-publish", action="store_true", help="do not publish posture topics")
    fus.add_argument("--until-end", action="store_true",
                     help="stop when every camera has ended or gone silent (and at least "
                     "one ended with an end-of-stream message)")
    add_dds_options(fus)
    add_distro_option(fus)
    fus.set_defaults(func=run_fuser)


def _stop_on_signals(stop):
    return {s: signal.signal(s, lambda *_: stop()) for s in (signal.SIGINT, signal.SIGTERM)}


def run_camera(args: argparse.Namespace) -> int:
    if args.start_at is not None and not args.realtime:
        raise UsageError("--start-at plays a file as a camera: it needs --realtime")
    from capture.pipeline import PipelineSettings
    from capture.pose import PoseSettings
    from robot.camera_node import run_camera_node
    from robot.publisher import open_link

    settings = PipelineSettings(
        realtime=args.realtime, max_frames=args.max_frames, duration_s=args.duration,
        smooth=False, classify=False, write_video=False, image_fps=args.fps, loop=args.loop,
        sample_hz=args.sample_hz or None, start_unix=args.start_at,
        pose=PoseSettings(min_detection_confidence=args.min_detection_confidence,
                          min_tracking_confidence=args.min_tracking_confidence,
                          model=args.pose_model, task_model=args.task_model))
    with open_link(domain_id=args.domain_id, topic_prefix=args.topic_prefix) as link:
        summary, sender = run_camera_node(args.source, args.name, link, settings,
                                          wait_subscriber_s=args.wait_fuser)
    s = sender.thread.stats
    print(f"camera {args.name}: {summary.frames_3d} frames, {s.sent - 1} sent, "
          f"{s.dropped} dropped ({summary.status})")
    return 0


def run_fuser(args: argparse.Namespace) -> int:
    from calibration.toml_io import load_rig
    from capture.fusion import match_rig
    from capture.latency import LatencyMeter
    from robot.fuser_node import FuserNode, FuserSettings
    from robot.publisher import Publisher, frame_id_for, open_link

    rig = load_rig(args.calibration)
    if args.cameras:
        names = [n.strip() for n in args.cameras.split(",") if n.strip()]
        rig = match_rig(rig, names, names)
    settings = FuserSettings(
        max_delay_s=args.max_delay_ms / 1000 if args.max_delay_ms else None,
        silence_s=args.silence, min_visibility=args.min_visibility, smooth=not args.no_smooth,
        classify=not args.no_classify, until_end=args.until_end, max_frames=args.max_frames,
        overwrite=args.overwrite)
    link = open_link(domain_id=args.domain_id, topic_prefix=args.topic_prefix)
    latency = LatencyMeter()
    publisher = None if args.no_publish else Publisher(
        link, frame_id_for(rig.world_frame), distro=args.ros_distro, latency=latency)
    node = FuserNode(rig, link, settings, folder=args.out,
                     listeners=[publisher.on_instant] if publisher else [], latency=latency)
    previous = _stop_on_signals(node.stop)
    try:
        summary = node.run()
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        if publisher is not None:
            publisher.close()
        link.close()
    extra = summary.info.extra["robot"]
    print(f"fuser: {summary.frames_3d} frames ({summary.status}); silent: "
          f"{', '.join(extra['silent']) or 'none'}; dropped: {extra['dropped'] or 'none'}")
    return 0


def run_export_rosbag(args: argparse.Namespace) -> int:
    from iaso.progress import for_command
    from robot.bag import export_rosbag

    with for_command(args.quiet) as bar:
        counts = export_rosbag(args.session, args.out, topic_prefix=args.topic_prefix,
                               storage=args.storage, distro=args.ros_distro, progress=bar)
    total = sum(counts.values())
    print(f"wrote {args.out}: {total} messages ("
          + ", ".join(f"{t} {n}" for t, n in counts.items()) + ")")
    return 0
