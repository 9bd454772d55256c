"""Frame sources, pose estimation, synchronisation and crash-safe recording."""
