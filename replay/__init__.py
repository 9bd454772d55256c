"""Replay of a recorded session: 3D stickman, camera videos with 2D skeletons, TUG phases."""
