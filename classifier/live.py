"""Per-frame posture labels for a running recording (the API `iaso record` calls).

Example
-------
>>> from classifier.live import LivePostureClassifier
>>> clf = LivePostureClassifier(up_axis="+z")        # default model
>>> label, confidence = clf.update(points_3d, t_s)   # once per synchronised frame
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from classifier.causal import CausalLabeller
from classifier.evidence import posture_evidence
from classifier.features import posture_features, up_vector
from classifier.temporal import StabilityParams

if TYPE_CHECKING:  # the estimator imports scikit-learn; a live take uses `Neighbours`
    from classifier.knn import PostureKNN
    from classifier.neighbours import Neighbours


class LivePostureClassifier:
    """Causal sitting/standing labeller, one call per frame.

    Parameters
    ----------
    model : PostureKNN, Neighbours or None, default None
        A fitted classifier (`classifier.model.load_model`); None loads the default model
        shipped with the package (fitted once, here, not at import; as
        `classifier.neighbours.Neighbours`, without importing scikit-learn).
    up_axis : str, default "+z"
        Up axis of the frames' coordinates (``session.json`` ``up_axis``): ``"+z"`` for
        calibrated sessions, ``"-y"`` for single-camera MediaPipe world landmarks.
    params : StabilityParams or None
        Hysteresis, dwell and smoothing settings; None for the defaults.

    Notes
    -----
    `update` takes ``points_3d`` of shape (33, 3) in metres (NaN where a landmark is missing;
    an all-NaN array when no person was found) and the frame time ``t_s`` in seconds
    (increasing), and returns ``(label, confidence)``: ``label`` is ``"sitting"``,
    ``"standing"`` or ``"unknown"`` (no usable pose for ``params.lost_after_s``, or none yet),
    ``confidence`` in [0, 1] the smoothed probability of that label (0.0 when unknown, 0.5
    while a pose the body cannot take holds the label). The label changes after the
    smoothed probability has crossed the hysteresis band, or earlier when the body moves
    (`classifier.causal.CausalLabeller`): the knees past the midpoint between this person's
    standing and sitting levels and the pelvis moving, past that midpoint when standing up,
    30 % of the way down when sitting down; and only once the previous label has been held
    ``params.min_dwell_s``. Implausible poses (tracking glitches) never switch it, and the
    lagging vote does not take back a movement's switch while the pose is untypical.
    Costs well under a millisecond per call.

    Raises
    ------
    iaso.errors.UsageError
        ``up_axis`` is not one of ``+x, -x, +y, -y, +z, -z``.
    """

    def __init__(
        self, model: PostureKNN | Neighbours | None = None, up_axis: str = "+z",
        params: StabilityParams | None = None,
    ) -> None:
        up_vector(up_axis)  # validates
        if model is None:
            from classifier.model import default_neighbours

            model = default_neighbours()
        self.model = model
        self.up_axis = up_axis
        self._labeller = CausalLabeller(model, params)

    def update(self, points_3d: npt.ArrayLike, t_s: float) -> tuple[str, float]:
        """Label one frame; see the class notes for inputs and outputs."""
        pts = np.asarray(points_3d, dtype=np.float64)
        if pts.shape != (33, 3):
            raise ValueError(f"points_3d must have shape (33, 3), got {pts.shape}")
        features = posture_features(pts, self.up_axis)
        p, dist = posture_evidence(self.model, features[None])
        return self._labeller.update(features, float(p[0]), dist[0], float(t_s))
