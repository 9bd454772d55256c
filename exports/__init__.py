"""Files that biomechanics tools read, written from a session: ``iaso export trc|c3d|mot``.

Map::

    motion.load_motion(folder) -> Motion (points (N, 33, 3) m, time_s, rate_hz, up_axis)
    motion.to_axes(points, up_axis, target) -> points in a Y-up / Z-up / session frame
    trc.write_trc(path, motion, ...)     OpenSim / Pose2Sim marker text (mm or m, Y-up)
    c3dfile.write_c3d(path, motion, ...) C3D markers with labels, rate, units (no analog)
    mot.write_mot(path, angles, ...)     OpenSim Storage (.mot) of the joint angles
    atomic.atomic_path(path)             write aside, rename when complete

Every writer writes next to the destination and renames only a complete file, so an error
leaves nothing half-written behind.
"""
