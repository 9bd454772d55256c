"""Writing ``tug.json`` and ``tug_phases.csv`` (the only I/O of the analysis besides the report)."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from analysis.definitions import (
    BOUNDARY_DEFINITIONS,
    BOUNDARY_RULE,
    PAUSE_DEFINITION,
    RATES_DEFINITION,
    STATUS_DEFINITIONS,
    TEMPO_DEFINITION,
    VERTICAL_DEFINITION,
)
from analysis.model import VERSION as MODEL_VERSION
from analysis.model import TugModel
from analysis.segmentation import PHASES, Trial
from analysis.signals import runs
from analysis.timebase import to_rows
from analysis.tug import TugResult
from iaso import __version__
from iaso.errors import RecordingError
from iaso.privacy import make_output_dir, output_file

JSON_FILE = "tug.json"
PHASES_FILE = "tug_phases.csv"


def _time(result: TugResult, frame: int) -> float:
    return round(result.timebase.time_of(frame), 4)


def result_dict(result: TugResult, input_path: str, frame_ids: npt.ArrayLike,
                model: TugModel, model_path: str) -> dict[str, Any]:
    """The content of ``tug.json``; ``frame_ids`` (R,) are the recording's frame numbers."""
    sig = result.signals
    fps = sig.fps
    ids = np.asarray(frame_ids)
    rows = result.prepared.grid_rows
    trials = []
    for trial, metrics in zip(result.segmentation.trials, result.metrics, strict=True):
        trials.append({
            "index": trial.index,
            "complete": trial.complete,
            "problems": trial.problems,
            "incomplete_because": trial.incomplete_because(),
            "boundary_status": trial.status,
            "notes": trial.notes,
            "chair_position_m": _chair(result, trial),
            "boundaries_s": {k: (None if f is None else _time(result, f))
                             for k, f in trial.boundaries.items()},
            "phases": [{"phase": name, "start_s": _time(result, a), "end_s": _time(result, b),
                        "duration_s": round((b - a) / fps, 3),
                        "first_frame": int(ids[rows[a]]), "last_frame": int(ids[rows[b - 1]])}
                       for name, a, b in trial.phases],
            "metrics": metrics.to_dict(),
        })
    vertical = result.vertical
    tb = result.timebase
    pauses = [[_time(result, a), _time(result, b)] for a, b in runs(result.canonical.pauses)]
    return {
        "software": {"name": "iaso-mocap", "version": __version__},
        "input": input_path,
        "model": {"file": model_path, "version": MODEL_VERSION, "fitted_on": model.fitted_on},
        "up_axis_hint": result.up_axis,
        "vertical": [round(float(v), 4) for v in vertical.up],
        "vertical_found": vertical.to_dict(),
        "fps": round(fps, 3),
        "frames": len(ids),
        "analysis_frames": tb.frames,
        "duration_s": round(tb.frames / fps, 3),
        "leg_length_m": round(sig.leg_length_m, 3),
        "walk_direction": [round(float(v), 4) for v in result.prepared.to_input(sig.axis_m)],
        "tempo_factor": round(result.canonical.tempo, 3),
        "own_tempo": {k: round(v, 3) for k, v in result.canonical.own_tempo.items()},
        "landmark_jitter_m": round(sig.jitter_m, 4),
        "rate_window_s": round(sig.rate_window_s, 3),
        "line_noise_deg": None if not np.isfinite(result.line_noise_deg)
        else round(result.line_noise_deg, 1),
        "pauses_s": pauses,
        "untracked_s": [[_time(result, a), _time(result, b)] for a, b in result.untracked],
        "warnings": list(result.warnings),
        "definitions": {"boundaries": BOUNDARY_DEFINITIONS, "rule": BOUNDARY_RULE,
                        "status": STATUS_DEFINITIONS, "pause": PAUSE_DEFINITION,
                        "tempo": TEMPO_DEFINITION, "vertical": VERTICAL_DEFINITION,
                        "rates": RATES_DEFINITION},
        "trials": trials,
    }


def _chair(result: TugResult, trial: Trial) -> list[float] | None:
    """Pelvis position (input coordinates) while seated before the trial (else after)."""
    b = trial.bout
    seat = b.rest_before if b.rest_before.stop > b.rest_before.start else b.rest_after
    if seat.stop <= seat.start:
        return None
    chair = result.prepared.to_input(np.median(result.signals.pelvis_m[seat], axis=0))
    return [round(float(v), 3) for v in chair]


def row_phases(result: TugResult) -> list[str]:
    """The phase of every recorded row (that of its grid frame)."""
    return [PHASES[int(c)] for c in to_rows(result.segmentation.codes, result.timebase)]


def write_outputs(out_dir: Path, data: dict[str, Any], phases: list[str],
                  frames: npt.ArrayLike, times: npt.ArrayLike) -> None:
    """Write ``tug.json`` and ``tug_phases.csv`` (``frame,time_s,phase`` per recorded row)
    into ``out_dir``, each written aside and renamed, private (`iaso.privacy`)."""
    out_dir = make_output_dir(out_dir)
    try:
        with output_file(out_dir / JSON_FILE) as tmp:
            tmp.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n",
                           encoding="utf-8")
        with output_file(out_dir / PHASES_FILE) as tmp, \
                open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["frame", "time_s", "phase"])
            for f, t, p in zip(np.asarray(frames), np.asarray(times), phases, strict=True):
                w.writerow([int(f), f"{float(t):.4f}", p])
    except OSError as err:
        raise RecordingError(f"{out_dir}: cannot write the TUG outputs ({err.strerror})") from err
