"""Writing ``tug.json`` and ``tug_phases.csv`` (the only I/O of the analysis besides the report)."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from analysis.segmentation import PHASES, Trial
from analysis.tug import TugResult
from iaso import __version__
from iaso.errors import RecordingError

JSON_FILE = "tug.json"
PHASES_FILE = "tug_phases.csv"
PAUSE_NOTE = ("'pause' = standing still for at least 1 s during a walk; scored against "
              "6-phase labels as the walk it interrupts")


def frame_times(time_s: npt.ArrayLike, n: int, fps: float) -> npt.NDArray[np.float64]:
    """Time of each frame: the recording's ``time_s`` where valid, else frame / fps."""
    t = np.asarray(time_s, dtype=float)
    if t.shape != (n,) or not np.isfinite(t).all():
        return np.arange(n) / fps
    return t


def _time(times: npt.NDArray[np.float64], frame: int, fps: float) -> float:
    return round(float(times[frame] if frame < len(times) else times[-1] + 1.0 / fps), 4)


def result_dict(result: TugResult, input_path: str, times: npt.NDArray[np.float64],
                frames: npt.ArrayLike) -> dict[str, Any]:
    """The content of ``tug.json``."""
    sig = result.signals
    fps = sig.fps
    frame_ids = np.asarray(frames)
    trials = []
    for trial, metrics in zip(result.segmentation.trials, result.metrics, strict=True):
        trials.append({
            "index": trial.index,
            "complete": trial.complete,
            "problems": trial.problems,
            "chair_position_m": _chair(result, trial),
            "boundaries_s": {k: (None if f is None else _time(times, f, fps))
                             for k, f in trial.boundaries.items()},
            "phases": [{"phase": name, "start_s": _time(times, a, fps),
                        "end_s": _time(times, b, fps), "duration_s": round((b - a) / fps, 3),
                        "first_frame": int(frame_ids[a]), "last_frame": int(frame_ids[b - 1])}
                       for name, a, b in trial.phases],
            "metrics": metrics.to_dict(),
        })
    return {
        "software": {"name": "iaso-mocap", "version": __version__},
        "input": input_path,
        "up_axis": result.up_axis,
        "fps": fps,
        "frames": len(sig),
        "duration_s": round(len(sig) / fps, 3),
        "leg_length_m": round(sig.leg_length_m, 3),
        "walk_direction": [round(float(v), 4) for v in sig.axis_m],
        "vertical": [round(float(v), 4) for v in sig.frame.up],
        "phases_note": PAUSE_NOTE,
        "trials": trials,
    }


def _chair(result: TugResult, trial: Trial) -> list[float] | None:
    """Pelvis position (input coordinates) while seated before the trial (else after)."""
    b = trial.bout
    seat = b.rest_before if b.rest_before.stop > b.rest_before.start else b.rest_after
    if seat.stop <= seat.start:
        return None
    return [round(float(v), 3) for v in np.median(result.signals.pelvis_m[seat], axis=0)]


def write_outputs(out_dir: Path, data: dict[str, Any], codes: npt.ArrayLike,
                  frames: npt.ArrayLike, times: npt.ArrayLike) -> None:
    """Write ``tug.json`` and ``tug_phases.csv`` (``frame,time_s,phase``) into ``out_dir``."""
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        tmp = out_dir / (JSON_FILE + ".tmp")
        tmp.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        os.replace(tmp, out_dir / JSON_FILE)
        with open(out_dir / PHASES_FILE, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["frame", "time_s", "phase"])
            for f, t, c in zip(np.asarray(frames), np.asarray(times), np.asarray(codes),
                               strict=True):
                w.writerow([int(f), f"{float(t):.4f}", PHASES[int(c)]])
    except OSError as err:
        raise RecordingError(f"{out_dir}: cannot write the TUG outputs ({err.strerror})") from err
