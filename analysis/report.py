"""The TUG report: plots (matplotlib, Agg canvas, no display needed), ``report.html`` with
the plots embedded as base64 PNG (readable offline), and an optional PDF."""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from analysis.definitions import (
    BOUNDARY_DEFINITIONS,
    BOUNDARY_RULE,
    MEASURE_DEFINITIONS,
    PAUSE_DEFINITION,
    RATES_DEFINITION,
    STATUS_DEFINITIONS,
    TEMPO_DEFINITION,
    VERTICAL_DEFINITION,
)
from analysis.events import lines_reliable
from analysis.metrics import ankle_separation, step_frames, turn_angle_deg
from analysis.segmentation import PHASE_CODE, PHASES
from analysis.signals import derivative
from analysis.tug import TugResult
from iaso import lazy
from iaso.errors import RecordingError
from iaso.privacy import make_output_dir, output_file

lazy.real("matplotlib")  # a process that ran MediaPipe holds a stand-in (iaso.lazy)
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

REPORT_FILE = "report.html"
PDF_FILE = "report.pdf"
PHASE_COLOURS = {
    "sitting": "#d9d9d9", "sit_to_stand": "#fdb462", "walk_out": "#80b1d3", "turn": "#fb8072",
    "walk_back": "#b3de69", "turn_to_sit": "#bc80bd", "pause": "#ffed6f",
    "unlabelled": "#ffffff",
}


#: How the report names the movements timed at their own tempo (`analysis.tempo`).
MOVEMENT_NAMES = {"rise": "rise", "sit": "sitting down", "turn": "turn"}


def _shade(ax: Any, result: TugResult, times: npt.NDArray[np.float64]) -> None:
    """Shade every run of one phase, one legend entry per phase name; hatch the stretches
    without tracking."""
    seen: set[str] = set()
    codes = result.segmentation.codes
    dt = 1.0 / result.signals.fps
    edges = np.flatnonzero(np.diff(codes)) + 1
    for a, b in zip(np.r_[0, edges], np.r_[edges, len(codes)], strict=True):
        name = PHASES[codes[a]]
        t1 = times[b] if b < len(times) else times[-1] + dt
        ax.axvspan(times[a], t1, color=PHASE_COLOURS[name], alpha=0.6, lw=0,
                   label=None if name in seen else name.replace("_", " "))
        seen.add(name)
    for k, (a, b) in enumerate(result.untracked):  # filled by straight lines
        t1 = times[b] if b < len(times) else times[-1] + dt
        ax.axvspan(times[a], t1, facecolor="none", edgecolor="0.3", hatch="///", lw=0,
                   label=None if k else "not tracked")


def _new_figure(rows: int) -> tuple[Figure, list[Any]]:
    fig = Figure(figsize=(10, 2.6 * rows), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(rows, 1, i + 1) for i in range(rows)]
    for ax in axes[1:]:
        ax.sharex(axes[0])
    return fig, axes


def _marks(ax: Any, result: TugResult, times: npt.NDArray[np.float64]) -> None:
    """A dashed line at every boundary that is estimated rather than seen."""
    for trial in result.segmentation.trials:
        for name, f in trial.boundaries.items():
            if f is not None and trial.status.get(name) == "estimated":
                t = times[min(f, len(times) - 1)]
                ax.axvline(t, color="k", ls="--", lw=0.8)


def figures(result: TugResult) -> list[tuple[str, Figure]]:
    """The report's figures as (title, Figure)."""
    times = result.timebase.times
    sig = result.signals
    trials = result.segmentation.trials
    chair = trials[0].bout.chair_m if trials else float(sig.path_m[0])
    fig1, (ax1, ax2) = _new_figure(2)
    _shade(ax1, result, times)
    _marks(ax1, result, times)
    ax1.plot(times, sig.height_m, "k", lw=1.2)
    ax1.set_ylabel("pelvis height (m)")
    ax1.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    _shade(ax2, result, times)
    ax2.plot(times, sig.path_m - chair, "k", lw=1.2)
    ax2.set_ylabel("distance from chair (m)")
    ax2.set_xlabel("time (s)")
    fig2, (ax3, ax4) = _new_figure(2)
    _shade(ax3, result, times)
    _shade(ax4, result, times)
    for trial in trials:
        ang, source = turn_angle_deg(sig, trial)
        lo, hi = trial.first_frame, min(trial.end_frame, len(sig))
        ax3.plot(times[lo:hi], ang[lo:hi], "k", lw=1.2)
        rate = derivative(ang, sig.fps, 0.3)  # as for the peak velocity metric
        ax4.plot(times[lo:hi], np.abs(rate[lo:hi]), "k", lw=1.0)
        ax3.set_title(f"turn angle from the {source}", fontsize=9)
    ax3.set_ylabel("turn angle (deg)")
    ax4.set_ylabel("|angular velocity| (deg/s)")
    ax4.set_xlabel("time (s)")
    fig3, (ax5,) = _new_figure(1)
    _shade(ax5, result, times)
    sep = ankle_separation(sig)
    ax5.plot(times, sep, "k", lw=1.0)
    steps = step_frames(sig)
    walking = np.isin(result.segmentation.codes[steps],
                      (PHASE_CODE["walk_out"], PHASE_CODE["walk_back"]))
    ax5.plot(times[steps[walking]], sep[steps[walking]], "o", color="#e41a1c", ms=5,
             label="step")
    ax5.set_ylabel("left - right ankle\nalong travel (m)")
    ax5.set_xlabel("time (s)")
    ax5.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, frameon=False)
    return [("Pelvis height and distance from the chair", fig1),
            ("Turn angle and angular velocity", fig2),
            ("Steps (ankle separation along the walkway)", fig3),
            *angle_figures(result, times)]


#: The angles plotted per trial: (axis label, [(column, line style)]).
ANGLE_PLOTS = (
    ("hip flexion (deg)", [("left_hip_flexion_deg", "-"), ("right_hip_flexion_deg", "--")]),
    ("knee flexion (deg)", [("left_knee_flexion_deg", "-"), ("right_knee_flexion_deg", "--")]),
    ("trunk (deg)", [("trunk_flexion_deg", "-"), ("trunk_lateral_lean_deg", "--")]),
)


def angle_figures(result: TugResult, times: npt.NDArray[np.float64]) -> list[tuple[str, Figure]]:
    """One figure per trial: hip and knee flexion of both legs and the trunk's flexion and
    lateral lean (`kinematics.angles`, docs/angles.md) over the trial's phases."""
    from kinematics.angles import ANGLE_NAMES, joint_angles

    angles = joint_angles(result.signals.floor_points_m, "+z")
    out = []
    for k, trial in enumerate(result.segmentation.trials):
        lo, hi = trial.first_frame, min(trial.end_frame, len(times))
        fig, axes = _new_figure(len(ANGLE_PLOTS))
        for ax, (label, lines) in zip(axes, ANGLE_PLOTS, strict=True):
            _shade(ax, result, times)
            for name, style in lines:
                ax.plot(times[lo:hi], angles[lo:hi, ANGLE_NAMES.index(name)], style,
                        color="k", lw=1.1, label=name.removesuffix("_deg").replace("_", " "))
            ax.set_ylabel(label)
            ax.set_xlim(times[lo], times[hi - 1])
            ax.legend(handles=ax.get_lines(), loc="upper left", bbox_to_anchor=(1.0, 1.0),
                      fontsize=8, frameon=False)
        axes[-1].set_xlabel("time (s)")
        out.append((f"Trial {k + 1}: joint angles (definitions: docs/angles.md)", fig))
    return out


def png_bytes(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def _fmt(v: Any) -> str:
    if v is None:
        return "&ndash;"
    if isinstance(v, dict):
        return ", ".join(f"{html.escape(str(k))}: {_fmt(x)}" for k, x in v.items()) or "&ndash;"
    if isinstance(v, float):
        return f"{v:g}"
    return html.escape(str(v))


def _total(m: dict[str, Any]) -> str:
    if m["total_time_s"] is None:
        return "&ndash;"
    return ("at least " if m["total_time_at_least"] else "") + f"{m['total_time_s']:.2f} s"


def _lines(data: dict[str, Any]) -> str:
    """The shoulder and hip lines' deviation while walking, and whether it was used."""
    deg = data.get("line_noise_deg")
    if deg is None:
        return ""
    used = "used" if lines_reliable(deg) else "not used, too noisy"
    return f", shoulder and hip lines {deg:.0f} deg from across the walkway ({used})"


def _trial_html(t: dict[str, Any]) -> str:
    state = "complete" if t["complete"] else "INCOMPLETE: " + "; ".join(t["incomplete_because"])
    rows = "".join(
        f"<tr><td>{p['phase'].replace('_', ' ')}</td><td>{p['start_s']:.2f}</td>"
        f"<td>{p['end_s']:.2f}</td><td>{p['duration_s']:.2f}</td></tr>" for p in t["phases"])
    bounds = "".join(
        f"<tr><td>{html.escape(k.replace('_', ' '))}</td>"
        f"<td>{'&ndash;' if v is None else f'{v:.2f}'}</td>"
        f"<td class='{t['boundary_status'].get(k, '')}'>{t['boundary_status'].get(k, '')}</td>"
        "</tr>" for k, v in t["boundaries_s"].items())
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in t["notes"])
    m = t["metrics"]
    metrics = "".join(f"<tr><td>{html.escape(k.replace('_', ' '))}</td><td>{_fmt(v)}</td></tr>"
                      for k, v in m.items()
                      if k not in ("total_time_s", "total_time_at_least", "gait"))
    return (f"<h2>Trial {t['index'] + 1} ({html.escape(state)})</h2>"
            f"<p class='total'>Total time: <b>{_total(m)}</b></p>"
            + (f"<ul class='notes'>{notes}</ul>" if notes else "") +
            "<table><tr><th>boundary</th><th>time (s)</th><th>status</th></tr>"
            f"{bounds}</table>"
            "<table><tr><th>phase</th><th>start (s)</th><th>end (s)</th><th>duration (s)</th>"
            f"</tr>{rows}</table><h3>Metrics</h3><table>{metrics}</table>"
            + _gait_html(t["metrics"].get("gait") or {}))


#: Rows of the gait table: (label, key in a walk's figures, key per side or None).
GAIT_ROWS = (
    ("steps (heel strikes)", "steps", None), ("cadence (steps/min)", "cadence_steps_per_min",
                                               None),
    ("gait speed (m/s)", "gait_speed_m_s", None), ("step width (m)", "step_width_m", None),
    ("double support (% of stride)", "double_support_percent", None),
    ("step length (m)", None, "step_length_m"), ("stride length (m)", None, "stride_length_m"),
    ("stride time (s)", None, "stride_time_s"), ("stance (s)", None, "stance_s"),
    ("swing (s)", None, "swing_s"), ("stance (% of stride)", None, "stance_percent"),
)


def _gait_html(gait: dict[str, Any]) -> str:
    """The gait parameters of each walk (`analysis.gait`), per side where they have one."""
    if not gait:
        return ""
    walks = list(gait)
    head = "".join(f"<th colspan='2'>{html.escape(w.replace('_', ' '))}</th>" for w in walks)
    sides = "<th>left</th><th>right</th>" * len(walks)
    body = []
    for label, key, side_key in GAIT_ROWS:
        cells = []
        for w in walks:
            g = gait[w]
            if side_key is None:
                cells.append(f"<td colspan='2'>{_fmt(g.get(key))}</td>")
            else:
                cells += [f"<td>{_fmt((g.get(s) or {}).get(side_key))}</td>"
                          for s in ("left", "right")]
        body.append(f"<tr><td>{label}</td>{''.join(cells)}</tr>")
    odd = [f"{w.replace('_', ' ')}: {', '.join(gait[w].get('implausible') or [])}"
           for w in walks if gait[w].get("implausible")]
    warn = ("<p class='warnings'>Outside the range of human gait, so the sensor lost the "
            f"feet there, not a way of walking: {html.escape('; '.join(odd))}.</p>"
            if odd else "")
    return ("<h3>Gait</h3><table><tr><th></th>" + head + "</tr><tr><td></td>" + sides
            + "</tr>" + "".join(body) + "</table>" + warn + "<p><small>Heel strikes and "
            "toe-offs from the feet's speed (the ankle stands in for a heel the skeleton "
            "lacks); definitions in docs/gait.md.</small></p>")


def _definitions_html(data: dict[str, Any]) -> str:
    """What every boundary and measure means (`analysis.definitions`), with the offsets of
    the model used."""
    bounds = "".join(f"<dt>{html.escape(k.replace('_', ' '))}</dt><dd>{html.escape(v)}</dd>"
                     for k, v in BOUNDARY_DEFINITIONS.items())
    status = "".join(f"<dt>{html.escape(k)}</dt><dd>{html.escape(v)}</dd>"
                     for k, v in STATUS_DEFINITIONS.items())
    measures = "".join(f"<dt>{html.escape(k.replace('_', ' '))}</dt><dd>{html.escape(v)}</dd>"
                       for k, v in MEASURE_DEFINITIONS.items())
    fitted = data["model"].get("fitted_on", {})
    model = html.escape(f"{data['model']['file']} (fitted on {fitted.get('trials', '?')} "
                        f"trials of {fitted.get('data', 'unknown data')})")
    return ("<h2>Definitions</h2><h3>Phase boundaries</h3>"
            f"<dl>{bounds}</dl><p>{html.escape(BOUNDARY_RULE)}</p><p>Model: {model}</p>"
            f"<h3>Boundary status</h3><dl>{status}</dl>"
            f"<p>{html.escape(PAUSE_DEFINITION)}</p><p>{html.escape(TEMPO_DEFINITION)}</p>"
            f"<p>{html.escape(VERTICAL_DEFINITION)}</p><p>{html.escape(RATES_DEFINITION)}</p>"
            f"<h3>Measures</h3><dl>{measures}</dl>")


def _recording_html(data: dict[str, Any]) -> str:
    v = data["vertical_found"]
    hint = data["up_axis_hint"]
    angle = v["angle_to_hint_deg"]
    vert = (f"vertical found from the body ({html.escape(v['method'])})"
            + (f", {angle:.1f} deg from the given up axis {html.escape(hint)}"
               if hint is not None and angle is not None else ", no up axis given"))
    pauses = ", ".join(f"{a:.1f}-{b:.1f} s" for a, b in data["pauses_s"]) or "none"
    warnings = "".join(f"<li>{html.escape(w)}</li>" for w in data["warnings"])
    own = "".join(f" (the {MOVEMENT_NAMES.get(k, k)} at its own, {v:.2f}x)"
                  for k, v in data["own_tempo"].items())
    return (f"<p>Input: <code>{html.escape(data['input'])}</code><br>"
            f"{data['frames']} rows, {data['duration_s']:.1f} s (analysed at {data['fps']:g} "
            f"frames/s), leg length {data['leg_length_m']:.2f} m, landmark jitter "
            f"{1000 * data['landmark_jitter_m']:.1f} mm (rates over "
            f"{data['rate_window_s']:.2f} s){_lines(data)}<br>"
            f"{vert}; tempo {data['tempo_factor']:.2f}x the labelled trials'{own}; "
            f"standing stops: {pauses}<br>"
            f"Software: iaso-mocap {html.escape(data['software']['version'])}</p>"
            + (f"<ul class='warnings'>{warnings}</ul>" if warnings else ""))


def render_html(data: dict[str, Any], figs: list[tuple[str, Figure]]) -> str:
    """The whole report as one self-contained HTML page."""
    imgs = "".join(
        f"<h3>{html.escape(title)}</h3><img alt='{html.escape(title)}' "
        f"src='data:image/png;base64,{base64.b64encode(png_bytes(fig)).decode()}'>"
        for title, fig in figs)
    trials = "".join(_trial_html(t) for t in data["trials"])
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>Timed Up and Go report</title>"
        "<style>body{font-family:sans-serif;max-width:1050px;margin:2em auto;color:#222}"
        "table{border-collapse:collapse;margin:0.5em 1em 0.5em 0;display:inline-table;"
        "vertical-align:top}td,th{border:1px solid #bbb;padding:3px 8px;text-align:left}"
        "img{max-width:100%}.estimated{background:#fff3c4}.missing{background:#f8d0d0}"
        ".warnings li,p.warnings{color:#a33}.total{font-size:1.2em}"
        "dt{font-weight:bold;margin-top:.4em}"
        "</style></head><body><h1>Timed Up and Go</h1>"
        f"{_recording_html(data)}{trials}<h2>Plots</h2>"
        "<p><small>Dashed lines: estimated boundaries (at the recording's edge, or in a "
        "stretch without tracking, which is hatched).</small></p>"
        f"{imgs}{_definitions_html(data)}</body></html>\n")


def write_report(out_dir: Path, data: dict[str, Any], result: TugResult,
                 pdf: bool = False) -> list[Path]:
    """Write ``report.html`` (its figures inside it) and ``report.pdf``, private
    (`iaso.privacy`); returns the paths written."""
    figs = figures(result)
    out_dir = make_output_dir(out_dir)
    paths = [out_dir / REPORT_FILE]
    try:
        with output_file(paths[0]) as tmp:
            tmp.write_text(render_html(data, figs), encoding="utf-8")
        if pdf:
            from matplotlib.backends.backend_pdf import PdfPages

            paths.append(out_dir / PDF_FILE)
            with output_file(paths[1]) as tmp, PdfPages(tmp) as doc:
                doc.savefig(_summary_figure(data))
                for _, fig in figs:
                    doc.savefig(fig)
    except OSError as err:
        raise RecordingError(f"{out_dir}: cannot write the report ({err.strerror})") from err
    return paths


def _summary_figure(data: dict[str, Any]) -> Figure:
    fig = Figure(figsize=(8.27, 11.69))
    FigureCanvasAgg(fig)
    lines = ["Timed Up and Go", f"input: {data['input']}",
             f"iaso-mocap {data['software']['version']}", ""]
    for t in data["trials"]:
        why = "; ".join(t["incomplete_because"])
        lines.append(f"Trial {t['index'] + 1}: "
                     + ("complete" if t["complete"] else "incomplete: " + why))
        lines.append(f"  total time: {_total(t['metrics']).replace('&ndash;', '-')}")
        lines += [f"  note: {n}" for n in t["notes"]]
        lines += [f"  {p['phase']:<13} {p['start_s']:7.2f} - {p['end_s']:7.2f} s"
                  for p in t["phases"]]
        lines += [f"  {k}: {v}" for k, v in t["metrics"].items() if k != "gait"]
        for walk, g in (t["metrics"].get("gait") or {}).items():
            lines.append(f"  gait {walk}: {g.get('steps')} steps, cadence "
                         f"{g.get('cadence_steps_per_min')} steps/min, speed "
                         f"{g.get('gait_speed_m_s')} m/s, step width {g.get('step_width_m')} m")
        lines.append("")
    fig.text(0.05, 0.97, "\n".join(lines), va="top", family="monospace", fontsize=7)
    return fig
