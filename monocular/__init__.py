"""One camera in 3D: a single-camera take placed in the room, with a fitted skeleton.

Modules (one job each), in the order a take goes through them:

- `monocular.camera`: ``MonoCamera(camera, source, assumed)``, the one camera's
  intrinsics: ``measured_camera(rig, name, where)`` from ``iaso calibrate intrinsics``, or
  ``assumed_camera(name, size, field_of_view_deg=DEFAULT_FIELD_OF_VIEW_DEG)``, flagged;
  ``project(points, matrix)``, camera-frame points to undistorted pixels.
- `monocular.placement`: ``place_body(world (F,33,3), pixels (F,33,2), weights (F,33),
  matrix) -> Placement(rotation (F,3,3), translation (F,3), rms_px (F,), placed (F,))``:
  MediaPipe's metric world landmarks placed where the camera sees them (batched PnP).
- `monocular.floor`: ``fit_floor(points (F,33,3), fps) -> Floor`` from the resting feet,
  ``camera_moved(floor)``, ``room_frame(floor) -> RoomFrame`` (z up, origin on the floor
  below the camera, x along its view).
- `monocular.skeleton_fit`: ``take_bone_lengths(...) -> (B,)``, ``fit_skeleton(pixels,
  visibility, placed, root_depth_m, matrix, fps, lengths, contacts=None) -> (F,33,3)``:
  per-take constant bone lengths fitted to the 2D landmarks over time (sparse robust least
  squares; MediaPipe's depth as a prior).
- `monocular.take`: ``process_monocular(keypoints, world, camera, fps) ->
  MonocularResult`` (offline, ``iaso process``): all of the above, in the room frame.
- `monocular.live`: ``LiveMonocular(camera).update(t_s, keypoints (33,3), world (33,3))``
  (``iaso record`` with one camera): the same, causal, one instant at a time.
- `monocular.simulate`: ``pose_model_view(points, matrix, ...) -> (keypoints, world)``, a
  pose model's output made from known camera-frame 3D with errors of a measured size (for
  scoring the path on known truth); `monocular.evaluation` measures those errors.
"""

#: Assumed field of view (degrees, across the longer image side) of a camera without
#: intrinsics: a phone's main camera (26 mm equivalent: 67 deg) or a typical webcam
#: (60-78 deg). Cameras elsewhere in this project span 36 deg (the pose2sim lab cameras)
#: to 90 deg (caliscope's webcams), so distances along the view carry that uncertainty
#: (`monocular.camera.ASSUMED_FOCAL_UNCERTAINTY`).
DEFAULT_FIELD_OF_VIEW_DEG = 65.0
