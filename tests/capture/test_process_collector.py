"""``iaso process``'s collector: a take's instants held as blocks of arrays, handed over as
the (cameras, frames, landmarks, xyz) arrays of the batch step."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from capture.process import _Collector


def _take(n_instants: int, cameras: int, seed: int = 0):
    """Instants whose views carry known values (world landmarks of float32 precision, as
    MediaPipe gives them); camera 1 misses every seventh instant."""
    rng = np.random.default_rng(seed)
    instants = []
    for i in range(n_instants):
        samples = {c: SimpleNamespace(keypoints=rng.normal(size=(33, 3)),
                                      world=rng.normal(size=(33, 3)).astype(np.float32)
                                      .astype(np.float64),
                                      time_s=i / 60 + 0.001 * c)
                   for c in range(cameras) if not (c == 1 and i % 7 == 0)}
        instants.append(SimpleNamespace(samples=samples, time_s=i / 60,
                                        unix_time_s=1.7e9 + i / 60))
    return instants


def _stacked(instants, cameras):
    """What the batch step reads, built the plain way (every instant's arrays stacked)."""
    kp = np.full((cameras, len(instants), 33, 3), np.nan)
    world, captured = kp.copy(), np.full((cameras, len(instants)), np.nan)
    for i, inst in enumerate(instants):
        for c, s in inst.samples.items():
            kp[c, i], world[c, i], captured[c, i] = s.keypoints, s.world, s.time_s
    t = np.array([x.time_s for x in instants])
    unix = np.array([x.unix_time_s for x in instants])
    return t, unix, kp, world, captured


def test_a_take_longer_than_a_block_comes_out_as_its_instants_stacked():
    n = 2 * _Collector.BLOCK + 37
    instants = _take(n, cameras=3)
    collector = _Collector(3)
    for inst in instants:
        collector(inst)
    assert collector.count == n
    got = collector.arrays()
    for g, want in zip(got, _stacked(instants, 3), strict=True):
        assert g.shape == want.shape and g.flags.c_contiguous
        np.testing.assert_array_equal(g, want)
    assert got[3].dtype == np.float32  # held at MediaPipe's precision: nothing lost
    assert np.isnan(got[2][1, ::7]).all() and np.isnan(got[4][1, ::7]).all()
    assert collector.count == 0 and not collector._blocks  # handed over, not kept twice


def test_a_take_of_exactly_one_block_and_an_empty_one():
    instants = _take(_Collector.BLOCK, cameras=2, seed=1)
    collector = _Collector(2)
    for inst in instants:
        collector(inst)
    for g, want in zip(collector.arrays(), _stacked(instants, 2), strict=True):
        np.testing.assert_array_equal(g, want)
    empty = _Collector(2).arrays()
    assert [a.shape for a in empty] == [(0,), (0,), (2, 0, 33, 3), (2, 0, 33, 3), (2, 0)]
