"""A take computes on its own threads: BLAS's pool is kept to the calling thread during it
(`capture.producer.TAKE_BLAS_THREADS`) and given back after, even when the take fails."""

from __future__ import annotations

import numpy as np
import pytest

from capture.pipeline import Pipeline, PipelineSettings
from capture.producer import TAKE_BLAS_THREADS, take_blas_threads
from tests.threads import blas_threads
from tests.videos import encoded_video


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    return encoded_video(tmp_path_factory.mktemp("clip") / "clip.mp4", 20, size=(160, 120))


@pytest.mark.parametrize("realtime", [False, True])
def test_a_take_uses_one_blas_thread_and_gives_the_pool_back(tmp_path, clip, realtime):
    before = blas_threads()
    assert before, "numpy's BLAS is not seen by threadpoolctl"
    seen: list[dict[str, int]] = []

    def listener(inst):
        np.ones((64, 64)) @ np.ones((64, 64))  # a product on the take's thread
        seen.append(blas_threads())

    Pipeline([str(clip)], folder=tmp_path / "take", listeners=[listener],
             settings=PipelineSettings(classify=False, realtime=realtime)).run()
    assert len(seen) >= 10
    assert all(set(s.values()) == {TAKE_BLAS_THREADS} and before.keys() <= s.keys()
               for s in seen)
    after = blas_threads()
    assert {k: after[k] for k in before} == before


def test_the_pool_is_given_back_when_the_take_raises():
    before = blas_threads()
    with pytest.raises(RuntimeError), take_blas_threads():
        assert set(blas_threads().values()) == {TAKE_BLAS_THREADS}
        raise RuntimeError("the take failed")
    assert blas_threads() == before
