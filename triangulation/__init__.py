"""Turning 2D landmarks from calibrated cameras into 3D: DLT and its refinements.

The camera model (`iaso.rig`) and the linear DLT (`iaso.dlt`) are in the shared core, below
this package and calibration.

Modules (one job each):

- `triangulation.landmarks`: visibility-weighted DLT of MediaPipe arrays, ``Triangulated``.
- `triangulation.robust`: ``RobustSettings``, ``triangulate_robust(rig, keypoints (C,F,33,3),
  world=None, settings=None, *, previous=None) -> RobustResult`` (``Triangulated`` fields plus
  ``swapped (C,F)``, ``swapped_parts (3,C,F)``, ``single_view (F,33)``, ``camera_names``):
  left/right swaps fixed (`triangulation.swaps`), outlier views dropped by consensus
  subsets, faces seen from behind ignored (`triangulation.facing`), joints seen by one
  camera filled from its world landmarks (`triangulation.single_view`). F = 1 for live use;
  a long take goes in blocks of ``FRAMES_PER_BLOCK`` frames (same result, bounded memory).
- `triangulation.filters`: ``OneEuroFilter`` (live, causal, per call ``(t_s, points)``) and
  ``butterworth_zero_phase(points, fps, cutoff_hz=6.0)`` (offline).
- `triangulation.gaps`: ``fill_gaps(points, fps, max_gap_s=0.2)``, ``reject_spikes``;
  `triangulation.bones`: ``reject_bone_outliers``.
- `triangulation.continuity`: ``relabel_by_continuity(raw, window=21)`` (offline): tied
  left/right decisions relabelled by the take's running median.
- `triangulation.refine`: ``RefineSettings``, ``refine_points(projections, points, used,
  points_2d, weights, fps)`` (offline): reprojection + smoothness + soft limb lengths,
  robust sparse least squares in overlapping windows; ``refine_in_windows`` takes the views
  as a function of the window, so a long take's pixels are made one window at a time.
- `triangulation.offline`: ``process_offline(rig, keypoints, world, fps, settings=None) ->
  OfflineResult(raw, points, gap_filled, spikes, relabelled)`` for ``iaso process``
  (``OfflineSettings(relabel_window=21, refine=RefineSettings())``; None skips either);
  ``process_triangulated(rig, keypoints, raw, fps)`` is its part after the triangulation
  (``iaso process`` lets the world landmarks go in between).
- `triangulation.time_align`: ``align_to_instants(times_s (C,F), keypoints, world,
  instants_s (F,), *, max_gap_s, in_place=False) -> TimeAligned`` (offline) and
  ``LiveAligner``: unsynchronised cameras' views moved to their instant's time.
- `triangulation.live`: ``LiveTriangulator(rig).update(t_s, keypoints (C,33,3), world)`` ->
  ``LiveFrame(raw, points)`` for ``iaso record`` (robust + One-Euro).
- `triangulation.view_offsets`: ``estimate_view_offsets(rig, keypoints (C,F,33,3)) ->
  ViewOffsets(offsets_px (C,2), n_points, iterations)`` (C >= 3): each camera's steady 2D
  shift from the others' consensus (calibration or detector bias); ``epipolar_components``
  and ``pair_shift`` say how much of it a camera pair cannot see and where it moves the pair's
  points (a diagnosis, not part of ``process_offline``).
- `triangulation.quality`: ``quality_summary(result, points_final=None) -> dict`` (JSON-ready,
  for ``session.json``), ``format_quality(summary) -> str`` (end-of-take print),
  ``bone_length_cv``, ``lag_frames``.
"""
