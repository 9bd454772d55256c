"""Shared folders: the cache's environment overrides, the recordings beside the checkout."""

from __future__ import annotations

from pathlib import Path

from iaso import paths


def test_cache_dir_follows_iaso_then_xdg_then_home(monkeypatch, tmp_path):
    monkeypatch.setenv("IASO_CACHE_DIR", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert paths.cache_dir() == tmp_path / "mine"
    monkeypatch.delenv("IASO_CACHE_DIR")
    assert paths.cache_dir() == tmp_path / "xdg" / "iaso-mocap"
    monkeypatch.setenv("XDG_CACHE_HOME", "")  # set but empty: the XDG spec says ignore it
    monkeypatch.setenv("HOME", str(tmp_path))
    assert paths.cache_dir() == tmp_path / ".cache" / "iaso-mocap"


def test_shared_data_is_beside_the_checkout():
    root = Path(__file__).resolve().parents[2]
    assert root.parent / "shared" / "data" == paths.SHARED_DATA
