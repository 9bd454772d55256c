"""The TUG model file: everything the segmentation learned, in one versioned JSON file.

Five kinds of things are learned from labelled trials (`analysis.training.fit_model`), all small
and inspectable:

* ``offsets_s``: per event detector (`analysis.events.DETECTORS`), the seconds from its
  physical event to where labellers put the boundary (their convention);
* ``voters``: per boundary, a ridge regression of the body signals around it
  (`analysis.voting`), which moves the boundary by at most a fraction of a second; and
  ``voters_without_lines``, the same fitted on every signal but the shoulder and hip
  lines' orientations (`analysis.channels.LINE_CHANNELS`), used where those are noise
  (`analysis.events.lines_reliable`);
* ``tempo_reference_s``: the median durations of the rise, the sitting down and the whole
  trial over the training trials, so that a recording can be brought to their tempo
  (`analysis.tempo`);
* ``tempo_windows``: how far before and after the rise, the turn and the sitting down
  their boundaries (start and standing, turn start and end, approach and seated) lie, in
  durations of the movement (medians over the training trials): the stretch played at the
  movement's own tempo when it differs from the rest of the trial
  (`analysis.canonical.local_rate`);
* ``window_shift``: per event detector, how far its event moves (seconds) per second that
  the rates' derivative window is longer than the training trials' (``rate_window_s``):
  a noisy recording's rates are taken over a longer window (`analysis.signals.rate_window_s`),
  which finds a "speeds up" event earlier and a "settles" one later; the event is put back
  by this much (`analysis.segmentation.boundaries`).

All of it applies to recordings in the model's terms: sampled at ``fps``, levelled, stops
set aside and brought to the reference tempo (`analysis.canonical`). The file also says what
it was fitted on. It is written by ``scripts/evaluate_tug.py --fit`` and loaded
explicitly (`TugModel.load`); the shipped one is `SHIPPED_MODEL`. Nothing is cached.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from analysis.channels import CHANNELS, CHANNELS_WITHOUT_LINES
from analysis.errors import ModelFileError
from analysis.events import BOUNDARIES, DETECTORS
from analysis.tempo import MOVEMENTS, OWN_ONLY
from analysis.voting import LAGS_S, Voter, voter_from_dict, voter_to_dict
from iaso.privacy import output_file

#: Format name and version of the file; a file of another version is refused (version 3
#: added the tempo windows, version 4 the window shifts, version 5 the voters without the
#: line channels, version 6 the elbows' and wrists' events and no voters for the start and
#: seated where the lines are trusted).
FORMAT = "iaso-tug-model"
VERSION = 6
#: The movements with a tempo window (`TugModel.tempo_windows`).
WINDOWED = ("rise", "turn", "sit")
#: The boundaries that bracket each windowed movement: its phase.
WINDOW_BOUNDARIES = {"rise": ("start", "standing"), "turn": ("turn_start", "turn_end"),
                     "sit": ("approach", "seated")}
#: The model fitted on the 35 labelled Kinect dev trials, shipped with the package.
SHIPPED_MODEL = Path(__file__).with_name("tug_model.json")


@dataclass(frozen=True)
class TugModel:
    """The learned part of the TUG segmentation.

    Attributes
    ----------
    fps : frame rate the model works at (recordings are resampled to it).
    offsets_s : detector name to seconds added to its event.
    voters : boundary name to its `Voter`.
    voters_without_lines : the same, reading `CHANNELS_WITHOUT_LINES`.
    tempo_reference_s : movement name (`analysis.tempo.MOVEMENTS`, and `OWN_ONLY` timed
        for its own tempo only) to its reference duration; empty: recordings are not
        brought to a reference tempo.
    tempo_windows : for the rise, the turn and the sitting down (`WINDOWED`), how far
        before and after the movement (in its own durations) its boundaries lie in the
        labelled trials: the stretch a movement of its own tempo is played at
        (`analysis.canonical.local_rate`); empty: one tempo for the whole recording.
    fitted_on : what the model was fitted on (data file, its SHA-256, trials, labels).
    window_shift : detector name to the seconds its event moves per second of derivative
        window beyond ``rate_window_s``; empty: none.
    rate_window_s : the training trials' derivative window (median), seconds.
    """

    fps: float = 30.0
    offsets_s: dict[str, float] = field(default_factory=dict)
    voters: dict[str, Voter] = field(default_factory=dict)
    tempo_reference_s: dict[str, float] = field(default_factory=dict)
    fitted_on: dict[str, Any] = field(default_factory=dict)
    tempo_windows: dict[str, tuple[float, float]] = field(default_factory=dict)
    window_shift: dict[str, float] = field(default_factory=dict)
    rate_window_s: float = 0.3
    voters_without_lines: dict[str, Voter] = field(default_factory=dict)

    def event_shift_frames(self, detector: str, window_s: float) -> float:
        """Frames to take off a detector's event found with rates over ``window_s``."""
        return self.window_shift.get(detector, 0.0) * (window_s - self.rate_window_s) * self.fps

    def shift_events(self, events: dict[str, float], window_s: float) -> dict[str, float]:
        """Detector events (frames) found with rates over ``window_s``, each put back where
        rates over the training trials' window would have found it (`event_shift_frames`)."""
        return {d: f - self.event_shift_frames(d, window_s) for d, f in events.items()}

    def to_dict(self) -> dict[str, Any]:
        return {"format": FORMAT, "version": VERSION, "fps": self.fps,
                "fitted_on": self.fitted_on,
                "tempo_reference_s": {k: round(v, 4) for k, v in
                                      self.tempo_reference_s.items()},
                "tempo_windows": {k: [round(a, 3), round(b, 3)] for k, (a, b) in
                                  self.tempo_windows.items()},
                "offsets_s": {k: round(v, 4) for k, v in self.offsets_s.items()},
                "rate_window_s": round(self.rate_window_s, 6),
                "window_shift": {k: round(v, 4) for k, v in self.window_shift.items()},
                "voters": _voters_dict(self.voters, CHANNELS),
                "voters_without_lines": _voters_dict(self.voters_without_lines,
                                                     CHANNELS_WITHOUT_LINES)}

    @classmethod
    def from_dict(cls, data: Any, where: str = "model") -> TugModel:
        """A model from `to_dict` data; `ModelFileError` naming ``where`` and the field."""
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ModelFileError(f"{where}: not a TUG model file (format must be {FORMAT!r})")
        if data.get("version") != VERSION:
            raise ModelFileError(f"{where}: model version {data.get('version')!r}; this "
                                 f"software reads version {VERSION} (fit the model again)")
        try:
            fps = float(data["fps"])
            offsets = {str(k): float(v) for k, v in data["offsets_s"].items()}
            tempo = {str(k): float(v) for k, v in data["tempo_reference_s"].items()}
            windows = {str(k): (float(v[0]), float(v[1]))
                       for k, v in data["tempo_windows"].items()}
            shift = {str(k): float(v) for k, v in data["window_shift"].items()}
            rate_window = float(data["rate_window_s"])
            vdata = data["voters"]
            ldata = data["voters_without_lines"]
            fitted_on = dict(data.get("fitted_on", {}))
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as err:
            raise ModelFileError(f"{where}: missing or malformed field {err}") from err
        if not fps > 0:
            raise ModelFileError(f"{where}: fps must be positive, got {fps}")
        known = {d for names in DETECTORS.values() for d in names}
        if unknown := sorted(set(offsets) - known):
            raise ModelFileError(f"{where}: offsets_s has unknown detector(s) {unknown}")
        if unknown := sorted(set(shift) - known) or [
                k for k, v in shift.items() if not np.isfinite(v)]:
            raise ModelFileError(f"{where}: window_shift must give a number per detector; "
                                 f"bad: {unknown}")
        if not rate_window > 0:
            raise ModelFileError(f"{where}: rate_window_s must be positive, got {rate_window}")
        if unknown := sorted(set(tempo) - set(MOVEMENTS + OWN_ONLY)) or [
                k for k, v in tempo.items() if not v > 0]:
            raise ModelFileError(f"{where}: tempo_reference_s must give positive durations "
                                 f"of {', '.join(MOVEMENTS + OWN_ONLY)}; bad: {unknown}")
        if unknown := sorted(set(windows) - set(WINDOWED)) or [
                k for k, v in windows.items() if not (np.isfinite(v).all() and min(v) >= 0)]:
            raise ModelFileError(f"{where}: tempo_windows must give two durations (before, "
                                 f"after; >= 0) for {', '.join(WINDOWED)}; bad: {unknown}")
        voters = _voters_from(vdata, CHANNELS, f"{where}: voters")
        without = _voters_from(ldata, CHANNELS_WITHOUT_LINES, f"{where}: voters_without_lines")
        return cls(fps, offsets, voters, tempo, fitted_on, windows, shift, rate_window, without)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the model (aside, then renamed over ``path``)."""
        path = Path(path)
        try:
            with output_file(path) as tmp:
                tmp.write_text(json.dumps(self.to_dict(), indent=1) + "\n", encoding="utf-8")
        except OSError as err:
            raise ModelFileError(f"{path}: cannot write the model ({err.strerror})") from err

    @classmethod
    def load(cls, path: str | os.PathLike[str] = SHIPPED_MODEL) -> TugModel:
        """Read a model file; `ModelFileError` when it is missing or malformed."""
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except OSError as err:
            raise ModelFileError(f"{path}: cannot read the TUG model ({err.strerror})") from err
        except ValueError as err:
            raise ModelFileError(f"{path}: not valid JSON ({err})") from err
        return cls.from_dict(data, str(path))


def _voters_dict(voters: dict[str, Voter], channels: tuple[str, ...]) -> dict[str, Any]:
    return {"channels": list(channels), "lags_s": [round(v, 6) for v in LAGS_S],
            "boundaries": {k: voter_to_dict(v) for k, v in voters.items()}}


def _voters_from(data: Any, channels: tuple[str, ...], where: str) -> dict[str, Voter]:
    """One set of voters (`_voters_dict` data) reading ``channels``; `ModelFileError`
    naming ``where`` and the field."""
    if not isinstance(data, dict) or data.get("channels") != list(channels) or \
            [round(v, 6) for v in data.get("lags_s", [])] != [round(v, 6) for v in LAGS_S]:
        raise ModelFileError(f"{where}: channels/lags_s differ from this software's "
                             f"{list(channels)} / {list(LAGS_S)}")
    boundaries = data.get("boundaries", {})
    if not isinstance(boundaries, dict) or sorted(set(boundaries) - set(BOUNDARIES)):
        raise ModelFileError(f"{where}: boundaries must be named by {', '.join(BOUNDARIES)}")
    return {k: voter_from_dict(v, f"{where}.boundaries.{k}", len(channels))
            for k, v in boundaries.items()}
