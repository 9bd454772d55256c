"""Joint angles of the 33-landmark skeleton (`kinematics.angles`; definitions in
``docs/angles.md``), their ``angles.csv`` table (`kinematics.table`) and ``iaso angles``.

Map::

    angles.joint_angles(points (N, 33, 3), up_axis) -> (N, K) degrees, columns ANGLE_NAMES
    angles.angle_confidence(landmark_confidence (N, 33)) -> (N, K) in [0, 1]
    confidence.views_confidence(ncams (N, 33)) -> (N, 33)
    confidence.visibility_confidence(visibility (N, 33)) -> (N, 33)
    table.AnglesTable, table.write_angles, table.read_angles   (angles.csv)
    session.session_angles(folder) -> AnglesTable; session.write_session_angles(folder)
"""
