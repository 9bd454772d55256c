"""`make demo`: fetch the sample, import its calibration, record two cameras as if live,
then re-process the take offline, and print what happened."""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("GLOG_minloglevel", "2")
ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    from capture.pose_models import is_installed
    from capture.samples import fetch_demo
    from iaso.cli import main as iaso

    demo = fetch_demo()
    cal = ROOT / "calibration_data" / "pose2sim_demo.toml"
    out = ROOT / "sessions" / "demo"
    model = "heavy" if is_installed("heavy") else "full"  # `make models` installs heavy
    steps = [
        ["calibration", "import", "--from", "qualisys",
         str(demo / "calibration" / "Calib.qca.txt"), "--out", str(cal)],
        ["record", "--realtime", "--source", str(demo / "videos" / "cam01.mp4"),
         "--source", str(demo / "videos" / "cam02.mp4"), "--calibration", str(cal),
         "--out", str(out), "--overwrite"],
        ["process", str(out), "--pose-model", model],
    ]
    titles = ["1/3 importing the Qualisys calibration",
              "2/3 recording cam01 + cam02 as if live (paced at 60 fps, frames dropped when busy)",
              f"3/3 re-processing every frame offline with the {model} pose model (robust "
              "triangulation, gap filling, zero-phase smoothing)"]
    for title, argv in zip(titles, steps, strict=True):
        print(f"\n== {title}\n$ iaso {' '.join(argv)}", flush=True)
        rc = iaso(argv)
        if rc:
            return rc
    print(f"\nsession folder: {out}\nreplay it with: .venv/bin/iaso replay {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
