"""``--loop``: a file or image folder as an endless camera, its frames numbered and timed on."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from capture.looped import LoopedSource
from iaso.errors import UsageError
from iaso.sources import open_source


def test_an_image_folder_plays_again_and_again_timed_on(tmp_path):
    for k in range(3):
        cv2.imwrite(str(tmp_path / f"f{k}.png"), np.full((8, 12, 3), 40 * k, np.uint8))
    src = LoopedSource(lambda: open_source(str(tmp_path), 0, fps=30.0))
    with src:
        frames = [src.read() for _ in range(8)]
    assert [f.index for f in frames] == list(range(8))
    np.testing.assert_allclose([f.time_s for f in frames], np.arange(8) / 30.0, atol=1e-9)
    assert [int(f.image[0, 0, 0]) for f in frames] == [0, 40, 80] * 2 + [0, 40]
    assert src.passes == 2 and src.size == (12, 8) and src.frame_count is None
    assert src.name == tmp_path.name and not src.copyable and src.frames_lost == 0


def test_a_camera_cannot_loop():
    with pytest.raises(UsageError, match="--loop plays video files and image folders, not 0"):
        LoopedSource(lambda: open_source("0", 0))
