"""`robot.camera_node.run_camera_node` in-process: what the node computes for its views."""

from __future__ import annotations

from capture.fusion import SINGLE_WORLD_FRAME
from capture.pipeline import PipelineSettings
from robot.camera_node import run_camera_node
from robot.dds import DdsLink
from tests.videos import encoded_video


def test_the_node_sends_every_view_and_fits_no_room_frame_of_its_own(domain_id, tmp_path):
    """A camera node's 3D is the fuser's: it runs its one camera without the single-camera
    room frame (whose floor fits held the views back), whatever the settings ask."""
    clip = encoded_video(tmp_path / "clip.mp4", 20, size=(160, 120))
    link = DdsLink(domain_id=domain_id, topic_prefix="/camera_node_test")
    try:
        summary, sender = run_camera_node(
            str(clip), "cam01", link, PipelineSettings(classify=False, write_video=False,
                                                       room_frame=True))
    finally:
        link.close()
    assert summary.status == "complete" and summary.frames_3d == 20
    assert summary.info.world_frame == SINGLE_WORLD_FRAME
    assert sender.thread.stats.sent == 20 + 1  # the views and the end of the stream
