"""The live (causal) labeller: shape vote, plausibility hold and movement trigger together.

Per frame: a pose that a body cannot take, or reach from the previous frame, holds the label
(`classifier.plausibility`); otherwise the smoothed k-NN vote decides with hysteresis and
dwell (`classifier.temporal.CausalStabilizer`), and the body's vertical movement may switch
earlier, when the pose is no longer typical of the current posture
(`classifier.movement_trigger`); the vote, which lags such a switch, takes the label back to
the posture the movement left only once the pose is typical of it again. Used by
`classifier.live.LivePostureClassifier` and by `classifier.labelling.label_recording` in
live mode, so both give the same labels.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from classifier.movement_trigger import MovementTrigger, class_levels
from classifier.neighbours import STANDING, UNKNOWN
from classifier.plausibility import PlausibilityGuard
from classifier.temporal import CausalStabilizer, StabilityParams

if TYPE_CHECKING:  # the estimator imports scikit-learn; a live take uses `Neighbours`
    from classifier.knn import PostureKNN


class CausalLabeller:
    """One frame at a time, in time order.

    Parameters
    ----------
    model : PostureKNN
        Fitted classifier (its class medians start the movement trigger's levels).
    params : StabilityParams or None
        Settings; None for the defaults.
    """

    def __init__(self, model: PostureKNN, params: StabilityParams | None = None) -> None:
        self.params = params or StabilityParams()
        self._stabilizer = CausalStabilizer(self.params)
        self._guard = PlausibilityGuard(self.params.plausibility)
        self._trigger = MovementTrigger(*class_levels(model), self.params.movement)
        self._by_movement = False  # label switched by movement, the vote not yet agreeing

    def update(self, features: npt.ArrayLike, p_standing: float,
               class_distance: npt.ArrayLike, t_s: float) -> tuple[str, float]:
        """Label one frame.

        Parameters
        ----------
        features : array of shape (6,)
            The frame's posture features (`classifier.features.posture_features`).
        p_standing : float
            Its k-NN standing probability (NaN when not classifiable).
        class_distance : array of shape (2,)
            Its distance to sitting and to standing (`classifier.evidence.posture_evidence`).
        t_s : float
            Frame time in seconds.

        Returns
        -------
        label : str
            ``sitting``, ``standing`` or ``unknown``.
        confidence : float
            Smoothed probability of that label (0 when unknown); at least 0.5 while the
            label is held (implausible pose) or was set by the movement and the shape vote
            does not agree yet.
        """
        f = np.asarray(features, dtype=np.float64)
        d = np.asarray(class_distance, dtype=np.float64)
        current = self._stabilizer.label
        hold = self._guard.update(f, t_s, self._typical(current, p_standing, d))
        if hold:
            self._trigger.forget()
            return self._stabilizer.update(np.nan, t_s, hold=True)
        gate = (float(d[0]), float(d[1]))
        if self._by_movement:
            # back to the posture the movement left only where the pose is typical of it
            # (the vote lags the movement, and is uncertain between the two postures)
            k = 0 if current == STANDING else 1
            if not gate[k] <= self.params.typical_distance:
                gate = (np.inf, gate[1]) if k == 0 else (gate[0], np.inf)
        label, conf = self._stabilizer.update(p_standing, t_s, gate)
        if label != current or conf >= 0.5:
            self._by_movement = False
        if not np.isnan(p_standing):
            proposal = self._trigger.update(f, t_s, label, p_standing)
            # a pose still typical of the current posture (turning, a leg lifted) is no switch
            k = 1 if label == STANDING else 0
            if proposal is not None and d[k] > self.params.typical_distance \
                    and self._stabilizer.switch(proposal, t_s):
                label, self._by_movement = proposal, True
                conf = p_standing if label == STANDING else 1.0 - p_standing
        # decided by the movement against the shape vote: undecided, not "no confidence"
        return label, max(float(conf), 0.5) if self._by_movement else float(conf)

    def _typical(self, label: str, p: float, d: npt.NDArray[np.float64]) -> bool:
        """Whether the pose is voted, and typical of, ``label`` (always for unknown)."""
        if label == UNKNOWN:
            return True
        if np.isnan(p):
            return False
        k = 1 if label == STANDING else 0
        votes = p >= 0.5 if label == STANDING else p < 0.5
        return bool(votes and d[k] <= self.params.typical_distance)

