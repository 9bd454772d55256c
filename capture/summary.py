"""The end-of-take summary printed by ``iaso record`` and the demo."""

from __future__ import annotations

import sys
from typing import TextIO

from capture.pipeline import RunSummary


def summary_lines(summary: RunSummary) -> list[str]:
    info = summary.info
    q = info.quality or {}
    fps = summary.frames_3d / summary.wall_s if summary.wall_s > 0 else 0.0
    lines = [f"take {summary.status}: {summary.frames_3d} 3D frames in {summary.wall_s:.1f} s "
             f"({fps:.1f} fps), mode {info.mode}, up {info.up_axis}"]
    for s in info.sources:
        lines.append(f"  cam{s.index} {s.name}: {s.frames} frames, {s.drops} dropped, "
                     f"{s.unpaired} unpaired, {s.width}x{s.height} @ {s.fps:.1f} fps")
    rep = q.get("reprojection_limb_joints_px") or {}
    if rep.get("median") is not None:
        lines.append(f"  reprojection (limb joints): median {rep['median']:.1f} px, "
                     f"p90 {rep['p90']:.1f} px")
    if q.get("share_multi_view") is not None:
        lines.append(f"  landmarks: {100 * q['share_multi_view']:.1f} % from >= 2 views, "
                     f"{100 * q['share_single_view']:.1f} % from 1, "
                     f"{100 * q['share_missing']:.1f} % missing")
    if q.get("thigh_length_cv") is not None:
        lines.append(f"  bone length CV: thigh {100 * q['thigh_length_cv']:.1f} %, "
                     f"shank {100 * (q.get('shank_length_cv') or 0):.1f} %")
    if summary.folder is not None:
        lines.append(f"  session: {summary.folder}")
    return lines


def print_summary(summary: RunSummary, stream: TextIO | None = None) -> None:
    out = stream or sys.stdout
    out.write("\n".join(summary_lines(summary)) + "\n")
