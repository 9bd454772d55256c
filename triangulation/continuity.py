"""Left/right labels decided by the whole take (offline).

Per frame, `triangulation.swaps` cannot always tell which labelling of a body part is
right: when the chosen swap pattern and its complement mirror equally many cameras (with
two cameras: "cam01 swapped" against "cam02 swapped", or neither against both), both give
the same geometry with mirrored labels, and chirality or the previous frame decide, which
fails for a few frames in a row on the pose2sim demo (cam01+cam02, frames 71-74: arms
78 cm off). Offline the whole take is known: such a frame takes the mirrored labels when
they lie much closer to the running median of the part's trajectory around it.

Relabelling a tie is exact: the complement pattern triangulates the same points with the
labels exchanged, so points and per-landmark arrays are permuted and the swap flags of
every camera toggled for that part and frame.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from iaso.skeleton import MIRROR_PERMUTATION
from triangulation.bones import running_median
from triangulation.robust import FRAME_AXIS, LANDMARK_ARRAYS, RobustResult
from triangulation.swaps import SWAP_GROUPS

_PERM = np.asarray(MIRROR_PERMUTATION)


def relabel_by_continuity(raw: RobustResult, window: int = 21, ratio: float = 0.5, *,
                          in_place: bool = False
                          ) -> tuple[RobustResult, npt.NDArray[np.bool_]]:
    """Mirror the labels of undecidable (tied) swap decisions that break the trajectory.

    Parameters
    ----------
    raw : RobustResult of a whole take, points (F, 33, 3), swapped_parts (G, C, F)
    window : int
        Odd length (frames) of the running median the labels are compared with; longer
        than the runs of wrong frames to fix.
    ratio : float
        Mirrored labels are taken when their distance to that median is below ``ratio``
        times the distance of the labels as they are.
    in_place : bool
        Relabel ``raw``'s own arrays (a long take is not copied); the result shares them.

    Returns
    -------
    result : RobustResult, relabelled (``raw`` itself when nothing changed)
    flipped : ndarray of shape (G, F), bool; the part/frame pairs relabelled
    """
    parts = raw.swapped_parts
    G = len(SWAP_GROUPS)
    F = raw.points.shape[0]
    flipped = np.zeros((G, F), dtype=bool)
    if parts is None or F < 3:
        return raw, flipped
    C = parts.shape[1]
    tie = 2 * parts.sum(axis=1) == C  # (G, F): pattern and complement mirror equally many
    if not tie.any():
        return raw, flipped
    ref = running_median(raw.points, window)
    for g, group in enumerate(SWAP_GROUPS.values()):
        lateral = group[_PERM[group] != group]
        same = np.linalg.norm(raw.points[:, lateral] - ref[:, lateral], axis=-1)
        mirrored = np.linalg.norm(raw.points[:, _PERM[lateral]] - ref[:, lateral], axis=-1)
        ok = np.isfinite(same) & np.isfinite(mirrored)
        d_same = np.where(ok, same, 0.0).sum(axis=1)
        d_mirror = np.where(ok, mirrored, 0.0).sum(axis=1)
        flipped[g] = tie[g] & (ok.sum(axis=1) >= 2) & (d_mirror < ratio * d_same)
    if not flipped.any():
        return raw, flipped
    return _apply(raw, flipped, in_place), flipped


def _apply(raw: RobustResult, flipped: npt.NDArray[np.bool_], in_place: bool = False
           ) -> RobustResult:
    """Permute the landmark axis of every per-landmark array where ``flipped`` (G, F)."""
    frames = np.flatnonzero(flipped.any(axis=0))
    perm_fl = np.tile(np.arange(len(_PERM)), (frames.size, 1))  # (frames, 33)
    for g, group in enumerate(SWAP_GROUPS.values()):
        perm_fl[np.ix_(flipped[g, frames], group)] = _PERM[group]
    rows = frames[:, None]
    changes = {}
    for name in LANDMARK_ARRAYS:
        a = getattr(raw, name) if in_place else getattr(raw, name).copy()
        if FRAME_AXIS[name] == 0:
            a[frames] = a[rows, perm_fl]
        else:
            a[:, frames] = a[:, rows, perm_fl]
        changes[name] = a
    parts = raw.swapped_parts ^ flipped[:, None, :]
    changes["swapped_parts"] = parts
    changes["swapped"] = parts.any(axis=0)
    return dataclasses.replace(raw, **changes)
