"""Timed Up and Go analysis: phases, clinical metrics and report of a 3D pose recording.

``analysis.tug.analyse(points (R,33,3), time_s (R,), up_axis, model) -> TugResult`` runs it
all; the definitions a clinician checks are `analysis.definitions` (and docs/tug.md).

Bringing a recording to the model's terms (pure numpy):

- `analysis.timebase`: ``regrid(points, time_s, fps) -> (grid (F,33,3), Timebase)``, any
  frame rate and dropped frames onto a regular grid; ``to_rows`` back to every row.
- `analysis.vertical`: ``estimate_vertical(points, fps, hint) -> Vertical`` (the body's
  vertical, the hint checked), ``body_frame(points, up) -> (3,3)`` (the recording's own axes).
- `analysis.pauses`: ``find_pauses(sig) -> (N,) bool``, standing stops.
- `analysis.tempo`: ``movement_spans(sig, bouts)``, ``movement_durations(sig, bouts)``,
  ``tempo_factor(durations, reference)``.
- `analysis.canonical`: ``canonicalize(grid, up, model) -> (Canonical, TugSignals)``, stops
  set aside and the tempo normalised; ``Canonical.to_grid(seg, sig)`` the way back.

Finding the phases:

- `analysis.signals`, `analysis.features`: ``compute_signals(points, up, fps) -> TugSignals``.
- `analysis.events`: ``detect_events(sig, bout) -> {detector: frame}``, the physical events.
- `analysis.channels`, `analysis.voting`: the body signals the boundary voters read, the
  voters (ridge regressions, lags in seconds).
- `analysis.segmentation`: ``segment(sig, model, params, stops, tempo) -> Segmentation``
  (bouts, boundaries, edges of the recording, trials and per-frame phase codes).
- `analysis.model`: ``TugModel`` and its versioned file (``tug_model.json``, loaded
  explicitly); `analysis.training`: ``fit_model(trials, fps) -> TugModel``.

Measuring and writing: `analysis.metrics` (``trial_metrics``), `analysis.gait` (steps from
the feet), `analysis.uncertainty` (single-camera distances), `analysis.output` (``tug.json``,
``tug_phases.csv``), `analysis.report` (``report.html``), `analysis.cli` (``iaso tug``).

Scoring: `analysis.evaluation` (``score`` against labels), `analysis.variations` (the ways
real recordings differ, ``FAMILIES``), `analysis.heldout` (held-out scores of each family,
``scripts/evaluate_tug.py``).
"""
