"""A Linux desktop launcher for the app: ``python -m app.desktop_entry --install``.

Writes ``~/.local/share/applications/iaso-mocap.desktop`` (freedesktop.org Desktop Entry)
pointing at the ``iaso-app`` script next to the running Python, i.e. the venv's.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from iaso.errors import IasoError, RecordingError

FILE_NAME = "iaso-mocap.desktop"


def default_dir() -> Path:
    return Path("~/.local/share/applications").expanduser()


def launcher_path() -> Path:
    """The ``iaso-app`` gui-script installed beside this interpreter."""
    return Path(sys.executable).parent / "iaso-app"


def desktop_entry(exec_path: Path) -> str:
    """Text of the ``.desktop`` file running ``exec_path``."""
    return "\n".join([
        "[Desktop Entry]",
        "Type=Application",
        "Version=1.0",
        "Name=iaso motion capture",
        "GenericName=Motion capture",
        "Comment=Record, replay and analyse markerless motion capture (Timed Up and Go)",
        f'Exec="{exec_path}"',
        "Icon=camera-video",
        "Terminal=false",
        "Categories=Science;Education;Video;",
        "StartupNotify=true",
        "",
    ])


def install(target_dir: Path | None = None, exec_path: Path | None = None) -> Path:
    """Write the launcher into ``target_dir`` (default `default_dir`); returns its path."""
    exec_path = exec_path or launcher_path()
    if not exec_path.is_file():
        raise IasoError(f"{exec_path}: iaso-app launcher not found; install the project with "
                        "pip install -e . first")
    folder = target_dir or default_dir()
    path = folder / FILE_NAME
    try:
        folder.mkdir(parents=True, exist_ok=True)
        path.write_text(desktop_entry(exec_path), encoding="utf-8")
        path.chmod(0o755)
    except OSError as err:
        raise RecordingError(f"{path}: cannot write the launcher ({err.strerror})") from err
    return path


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m app.desktop_entry")
    p.add_argument("--install", action="store_true", help="write the .desktop launcher")
    p.add_argument("--dir", type=Path, help="folder (default ~/.local/share/applications)")
    args = p.parse_args(argv)
    if not args.install:
        sys.stdout.write(desktop_entry(launcher_path()))
        return 0
    try:
        path = install(args.dir)
    except IasoError as err:
        sys.stderr.write(f"iaso: error: {err}\n")
        return err.exit_code
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
