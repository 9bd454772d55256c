"""The iaso desktop app: choose sources, record with a live preview, list, replay, analyse."""
