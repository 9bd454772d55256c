"""The end-of-take summary printed by ``iaso record`` and the demo."""

from __future__ import annotations

import sys
from typing import TextIO

from capture.pipeline import RunSummary


def summary_lines(summary: RunSummary) -> list[str]:
    info = summary.info
    q = info.quality or {}
    fps = summary.frames_3d / summary.wall_s if summary.wall_s > 0 else 0.0
    why = f" ({info.status_reason})" if info.status_reason else ""
    lines = [f"take {summary.status}{why}: {summary.frames_3d} 3D frames in "
             f"{summary.wall_s:.1f} s ({fps:.1f} fps), mode {info.mode}, up {info.up_axis}"]
    for s in info.sources:
        lost = f", {s.frames_lost} could not be read (damaged file)" if s.frames_lost else ""
        lines.append(f"  cam{s.index} {s.name}: {s.frames} frames, {s.drops} dropped, "
                     f"{s.unpaired} unpaired{lost}, {s.width}x{s.height} @ {s.fps:.1f} fps")
    rep = (q.get("reprojection_px") or {}).get("limb") or {}
    if rep.get("median") is not None:
        lines.append(f"  reprojection (limb joints, views kept): median {rep['median']:.1f} px, "
                     f"p90 {rep['p90']:.1f} px")
    share = q.get("share") or {}
    if share.get("multi_view") is not None:
        lines.append(f"  landmarks: {100 * share['multi_view']:.1f} % from >= 2 views, "
                     f"{100 * share['single_view']:.1f} % from 1, "
                     f"{100 * share['missing']:.1f} % missing")
    cv = (q.get("bone_length_cv_percent") or {}).get("raw") or {}
    if cv.get("thigh") is not None and cv.get("shank") is not None:
        lines.append(f"  bone length CV (raw): thigh {cv['thigh']:.1f} %, "
                     f"shank {cv['shank']:.1f} %")
    swaps = q.get("swaps_corrected") or {}
    if any(swaps.values()):
        lines.append("  left/right swaps corrected: "
                     + ", ".join(f"{k} {v}" for k, v in swaps.items()))
    lat = q.get("latency_ms") or {}
    if lat:
        lines.append("  latency from capture (median / p95 ms): " + ", ".join(
            f"{stage} {v['median']:.0f} / {v['p95']:.0f}" for stage, v in lat.items()))
    for stall in (q.get("stalls") or [])[:5]:
        lines.append(f"  camera {stall['camera']} stalled {stall['for_s']:.1f} s at "
                     f"{stall['at_s']:.1f} s")
    if summary.folder is not None:
        lines.append(f"  session: {summary.folder}")
    return lines


def print_summary(summary: RunSummary, stream: TextIO | None = None) -> None:
    out = stream or sys.stdout
    out.write("\n".join(summary_lines(summary)) + "\n")
