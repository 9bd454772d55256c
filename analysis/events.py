"""Physical events that bound the TUG phases, found inside one standing bout.

Each phase boundary has two to four independent *detectors*, each a threshold crossing
on one signal. A detector returns the frame (float) of its event, NaN when it does not
fire. `analysis.segmentation` adds to each a fixed offset (the labelling convention, e.g.
the labellers of the Kinect trials end "turn to sit" 0.6 s after the pelvis stops on the
seat, while the trunk settles back) and takes the mean (for the start, the median, so
that one detector fooled by a tracking glitch does not move the total time), which the
frames' votes then move by at most 0.2 s between the standing and the approach. Pure
numpy.

The start's events are of two parts of the body, whose onsets err apart: the head's and
the arms' (their errors against the labels correlate 0.35 over the dev trials,
`scripts/evaluate_tug.py --events`). The head's quiet moment and the trunk's rotation onset
are the head's onset found again (0.99 and 0.93 with ``head_moves``:
`HEAD_ONSET_DETECTORS`); beside the arms they would make it the median, so they count only
where the arms' event is left out. Held out on the dev trials, the start errs 0.106 s
against 0.112 s for the head's and trunk's events voted. Likewise the seated boundary
takes the wrists coming to rest besides the pelvis, head and trunk settling: 0.127 s
against 0.145 s. Neither is voted where the limbs' events count: the votes read no arms,
and moved them away from the labels (the start from 0.091 to 0.109 s, the seated from
0.126 to 0.147 s, measured with the knees' onset in the start). The knees leaving their
seated place made the start better still as recorded (0.098 s) but fired up to 1.2 s
early where the landmarks wander by 2 cm (a pose model's), and are not used.

Where the shoulder and hip lines are noise (`lines_reliable`: one camera's depth, or a
0.5 m pair's at 4 m), the elbows and wrists are placed as badly, and a limit on their speed
or place raised to that noise finds them late (through one camera with a pose model's
errors the start came 0.21 s late on average): there the limbs' events are left out with
the lines' (`LIMB_DETECTORS`), the start is the median of the head's and trunk's onsets,
the seated the median of its three, and both are voted as the rest.

A limit on the elbows' speed or on the wrists' distance from where they rest is at least
what 90 % of the seated frames read, up to twice the limit (`_at_rest`): a person sitting
still does not move, so that is the landmarks' noise.

==========  =======================  ================================================
boundary    detector                 event
==========  =======================  ================================================
start       head_moves               head 2 cm forward/back of its last quiet position
                                     (speed < 0.1 m/s, back from its fastest motion
                                     in the 2 s before the rise)
            elbows_move              the last frame, back from the rise, with both
                                     elbows slower than 0.1 m/s
            trunk_speeds_up          last frame with trunk pitch rate < 10 deg/s, back
                                     from the fastest lean before the rise (without
                                     the limbs only)
            head_speeds_up           the same for the head speed (< 0.1 m/s; without
                                     the limbs only)
standing    path_leaves_chair        pelvis 0.55 leg lengths from the seat
            height_reaches_standing  pelvis within 3 % of its standing height (its
                                     median from rising to sitting down)
turn_start  shoulders_rotate         shoulder line starts to turn (> 10 deg from the
                                     walkway normal), back from the turn point; only
                                     frames whose shoulders and hips were tracked
            near_turn_point          pelvis 0.3 m before the farthest point
turn_end    turn_point               the farthest point from the chair
            heads_back               travel within 30 deg of "back to the chair", faster
                                     than 0.3 m/s
            hips_square              hip line back within 15 deg of the walkway normal
approach    near_chair               pelvis 1.0 m from the seat
            hips_rotate              hip line > 15 deg off, once within 1.6 m
                                     (back from its peak)
            body_rotates             onset (< 5 deg) of the hip + shoulder rotation
seated      height_settles           pelvis down and vertical speed < 0.05 m/s
            head_settles             head speed < 0.1 m/s with the pelvis down
            trunk_settles            trunk pitch rate < 20 deg/s after a 15 deg drop
            wrists_rest              both wrists within 5 cm of where they rest seated
                                     after the trial
==========  =======================  ================================================

The line orientations are axial (0-90 degrees, blind to left/right swaps), so they work
for sensors that mirror a person walking away (a Kinect) as for multi-view MediaPipe.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from analysis.features import TugSignals
from analysis.signals import walking_pace
from iaso.stats import robust_sd

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

#: Phase boundaries in trial order.
BOUNDARIES = ("start", "standing", "turn_start", "turn_end", "approach", "seated")

#: Detector names per boundary (see `detect_events`).
DETECTORS: dict[str, tuple[str, ...]] = {
    "start": ("head_moves", "elbows_move", "trunk_speeds_up", "head_speeds_up"),
    "standing": ("path_leaves_chair", "height_reaches_standing"),
    "turn_start": ("shoulders_rotate", "near_turn_point"),
    "turn_end": ("turn_point", "heads_back", "hips_square"),
    "approach": ("near_chair", "hips_rotate", "body_rotates"),
    "seated": ("height_settles", "head_settles", "trunk_settles", "wrists_rest"),
}


#: Detectors made of the shoulder and hip lines' orientations, left out where those are
#: noise (`lines_reliable`).
LINE_DETECTORS = frozenset({"shoulders_rotate", "hips_square", "hips_rotate", "body_rotates"})
#: Detectors made of the elbows' and wrists' places, left out with the lines: where a
#: camera's depth makes the lines noise, it moves these landmarks by as much (through one
#: camera with a pose model's errors the start was found 0.21 s late on average with them).
LIMB_DETECTORS = frozenset({"elbows_move", "wrists_rest"})
#: The start's events that are the head's onset found again (their errors correlate
#: 0.92-0.99 with ``head_moves``'s over the dev trials: `scripts/evaluate_tug.py --events`),
#: used only where the limbs' are not: beside the arms' onset they would make the head's
#: onset the start's median.
HEAD_ONSET_DETECTORS = frozenset({"trunk_speeds_up", "head_speeds_up"})
#: While walking straight the shoulder and hip lines lie across the walkway, swinging a few
#: degrees with the gait: the mean of the two lines' median deviation from the walkway
#: normal over the walking frames is 2-10 deg on the dev Kinect trials as they are, with
#: 2 cm of noise or drift, and 14-30 deg when one camera's depth (a pose model's, 8 cm)
#: orients them (`analysis.variations.seen_by_one_camera`). Over this, they are noise.
MAX_LINE_NOISE_DEG = 12.0


def line_noise_deg(sig: TugSignals) -> float:
    """How far the shoulder and hip lines lie from across the walkway while the person
    walks (mean of the two medians over the frames walked at least half the recording's
    walking pace, the 90th percentile of its speed along the walkway; degrees; NaN
    without walking)."""
    v = np.abs(sig.forward_velocity)
    pace = walking_pace(v)
    if np.isnan(pace):
        return float("nan")
    walking = v >= max(0.1, 0.5 * pace)
    if not walking.any():
        return float("nan")
    return float(np.nanmedian(sig.line_dev_deg[walking]) / 2
                 + np.nanmedian(sig.hip_line_dev_deg[walking]) / 2)


def lines_reliable(noise_deg: float) -> bool:
    """Whether line orientations of ``noise_deg`` (`line_noise_deg`) are trusted (NaN:
    nothing to judge by, trusted)."""
    return not noise_deg > MAX_LINE_NOISE_DEG


@dataclass(frozen=True)
class Bout:
    """One standing bout and its surroundings, frame indices into the recording.

    ``rise``/``sit`` are the first/last upright frames; ``rest_before``/``rest_after`` are
    the sitting frames used as the seated baseline (empty slices when not sitting);
    ``turn`` is the frame farthest from the chair (or -1 when the person did not walk);
    ``chair_m`` is the chair position along the walking axis.
    """

    rise: int
    sit: int
    rest_before: slice
    rest_after: slice
    turn: int
    chair_m: float


def first_true(cond: BoolArray, start: int, step: int = 1, stop: int | None = None) -> float:
    """First index from ``start`` (walking by ``step``) where ``cond`` holds; NaN if none
    before ``stop`` (exclusive; default: the end of the array in that direction)."""
    n = len(cond)
    if stop is None:
        stop = n if step > 0 else -1
    i = start
    while (i < stop if step > 0 else i > stop) and 0 <= i < n:
        if cond[i]:
            return float(i)
        i += step
    return float("nan")


@dataclass(frozen=True)
class Thresholds:
    """Thresholds of the detectors (physical units, see `detect_events`)."""

    head_move_m: float = 0.02
    pitch_rate_quiet: float = 10.0
    head_speed_quiet: float = 0.1
    elbow_speed_quiet: float = 0.1
    leave_chair_legs: float = 0.55
    standing_margin_rel: float = 0.03
    shoulder_turn_deg: float = 10.0
    turn_point_before_m: float = 0.3
    heading_back_deg: float = 30.0
    heading_back_speed: float = 0.3
    hip_square_deg: float = 15.0
    near_chair_m: float = 1.0
    approach_from_m: float = 1.6
    hip_turn_deg: float = 15.0
    body_turn_onset_deg: float = 5.0
    settle_height_rate: float = 0.05
    settle_head_speed: float = 0.1
    settle_pitch_rate: float = 20.0
    settle_pitch_drop_deg: float = 15.0
    wrist_rest_m: float = 0.05


def detect_events(sig: TugSignals, bout: Bout, th: Thresholds | None = None) -> dict[str, float]:
    """Frames of every detector's event in one bout (NaN where it does not fire).

    Parameters
    ----------
    sig : TugSignals
    bout : Bout
    th : Thresholds, optional

    Returns
    -------
    dict of str to float
        Detector name (see `DETECTORS`) to frame index.
    """
    th = th or Thresholds()
    ev: dict[str, float] = {}
    if bout.rest_before.stop is not None and bout.rest_before.stop > bout.rest_before.start:
        ev.update(_start_events(sig, bout, th))
    ev.update(_standing_events(sig, bout, th))
    if bout.turn >= 0:
        ev.update(_turn_events(sig, bout, th))
        ev.update(_approach_events(sig, bout, th))
    if bout.rest_after.stop is not None and bout.rest_after.stop > bout.rest_after.start:
        ev.update(_seated_events(sig, bout, th))
    return ev


#: A limit on a magnitude (a speed, a distance from a resting position) is at least what
#: this share of the seated frames reads (`_at_rest`), and at most this many times itself:
#: a recording that begins mid-rise has no rest, and its first frames, moving, would
#: otherwise raise the limit until the rise itself read quiet.
AT_REST_QUANTILE = 0.9
AT_REST_MAX = 2.0


def _at_rest(x: FloatArray, rest: slice, limit: float) -> float:
    """``limit``, or what `AT_REST_QUANTILE` of ``x`` reads over the seated ``rest`` if
    more, up to `AT_REST_MAX` times ``limit``: a person sitting still does not move, so
    that is the landmarks' noise."""
    r = x[rest]
    r = r[np.isfinite(r)]
    if not len(r):
        return limit
    return min(max(limit, float(np.quantile(r, AT_REST_QUANTILE))), AT_REST_MAX * limit)


def _start_events(sig: TugSignals, b: Bout, th: Thresholds) -> dict[str, float]:
    """Where the head has moved ``head_move_m`` from its last quiet frame before the
    sit-to-stand (back from its fastest motion in the 2 s before the rise); the last frame
    before the rise with both elbows quiet; the last quiet frames of the trunk's rotation
    and of the head (`HEAD_ONSET_DETECTORS`)."""
    lo = b.rest_before.start
    window = max(lo, b.rise - int(2 * sig.fps))
    pitch_rate = sig.rate(sig.trunk_pitch_deg)

    def quiet_before(rate: FloatArray, quiet: float) -> float:
        peak = window + int(np.argmax(rate[window:b.rise + 1]))
        return first_true(rate < quiet, peak, -1, lo - 1)

    head_quiet = quiet_before(sig.head_speed, th.head_speed_quiet)
    moved = float("nan")
    if not np.isnan(head_quiet):
        q = int(head_quiet)
        moved = first_true(np.abs(sig.head_path_m - sig.head_path_m[q]) > th.head_move_m,
                           q, 1, b.rise + 1)
    return {
        "head_moves": moved,
        "trunk_speeds_up": quiet_before(pitch_rate, th.pitch_rate_quiet),
        "head_speeds_up": head_quiet,
        "elbows_move": first_true(
            sig.elbow_speed < _at_rest(sig.elbow_speed, b.rest_before, th.elbow_speed_quiet),
            b.rise, -1, lo - 1),
    }


def _standing_events(sig: TugSignals, b: Bout, th: Thresholds) -> dict[str, float]:
    """The pelvis far enough from the seat, and within ``standing_margin_rel`` of its
    standing height: the median of its height from rising to sitting down. (An upper
    quantile moved with the noise of the height and with the walk's share of the bout: with
    2 cm of joint noise one trial's standing came 1.4 s late.)"""
    s0 = sig.path_m - b.chair_m
    upright = sig.height_rel[b.rise:b.sit + 1]
    stand = float(np.median(upright)) if len(upright) else 1.0
    return {
        "path_leaves_chair": first_true(s0 > th.leave_chair_legs * sig.leg_length_m, b.rise,
                                        1, b.sit),
        "height_reaches_standing": first_true(
            sig.height_rel > stand - th.standing_margin_rel, b.rise, 1, b.sit),
    }


def _turn_events(sig: TugSignals, b: Bout, th: Thresholds) -> dict[str, float]:
    s0 = sig.path_m - b.chair_m
    r = b.turn
    dev = sig.line_dev_deg
    v = sig.forward_velocity
    lateral = sig.velocity_xy @ np.array([-sig.axis_xy[1], sig.axis_xy[0]])
    # direction of travel within heading_back_deg of "back to the chair"
    back = (np.degrees(np.arctan2(np.abs(lateral), np.maximum(-v, 1e-3))) < th.heading_back_deg)
    back &= -v > th.heading_back_speed
    lo = max(b.rise, r - int(sig.fps / 2))
    hip_peak = lo + int(np.argmax(sig.hip_line_dev_deg[lo:min(b.sit, r + int(sig.fps)) + 1]))
    return {
        "shoulders_rotate": first_true((dev < th.shoulder_turn_deg) & sig.lines_seen, r, -1,
                                       b.rise),
        "near_turn_point": first_true(s0 < s0[r] - th.turn_point_before_m, r, -1, b.rise),
        "turn_point": float(r),
        "heads_back": first_true(back, r, 1, b.sit),
        "hips_square": first_true(sig.hip_line_dev_deg < th.hip_square_deg, hip_peak, 1, b.sit),
    }


def _approach_events(sig: TugSignals, b: Bout, th: Thresholds) -> dict[str, float]:
    s0 = sig.path_m - b.chair_m
    start = first_true(s0 < th.approach_from_m, b.turn, 1, b.sit)
    if np.isnan(start):
        return {}
    near = first_true(s0 < th.near_chair_m, b.turn, 1, b.sit + 1)
    hips = _rises_through(sig.hip_line_dev_deg, th.hip_turn_deg, int(start), b.sit + 1)
    body = (sig.hip_line_dev_deg + sig.line_dev_deg) / 2
    peak = int(start) + int(np.argmax(body[int(start):b.sit + 1]))
    rotates = first_true(body < th.body_turn_onset_deg, peak, -1, int(start) - 1)
    return {"near_chair": near, "hips_rotate": hips, "body_rotates": rotates}


def _rises_through(x: FloatArray, level: float, start: int, stop: int) -> float:
    """Where ``x`` last rises above ``level`` before its peak in ``start:stop``: back from
    the peak, the frame after the last one at or below it (``start`` when there is none);
    NaN when the peak stays at or below it. Searching back from the peak, a moment of
    landmark noise above ``level`` before the movement does not fire it: with 2 cm of
    noise that wanders over 0.3 s, a hip line (two landmarks 20 cm apart) swings past
    15 deg, and the first crossing after ``start`` came 0.54 s before the body turned, on
    average."""
    if stop <= start:
        return float("nan")
    peak = start + int(np.argmax(x[start:stop]))
    if not x[peak] > level:
        return float("nan")
    below = first_true(x <= level, peak, -1, start - 1)
    return float(start) if np.isnan(below) else below + 1.0


#: A settled signal's rate lies within this many of its robust standard deviations while
#: seated, where no frame is quiet at the detector's own limit (`_settles`).
SETTLED_SD = 3.0


def _noise_level(rate: FloatArray, rest: slice) -> float:
    """`SETTLED_SD` times the robust standard deviation of ``rate`` over the seated
    ``rest``: its own noise there (a person sitting still does not move); 0 with under
    three frames."""
    r = rate[rest]
    r = r[np.isfinite(r)]
    if len(r) < 3:
        return 0.0
    return SETTLED_SD * robust_sd(r)


def _settles(quiet_at, level: float, noise: float) -> float:
    """``quiet_at(limit)``, the first frame quiet under a limit, at ``level``; where no frame
    is quiet at it (a pose model's landmarks seen by one camera can be noisier than that
    while seated), at the rate's ``noise`` level (`_noise_level`) if that is higher."""
    f = quiet_at(level)
    return quiet_at(noise) if np.isnan(f) and noise > level else f


def _seated_events(sig: TugSignals, b: Bout, th: Thresholds) -> dict[str, float]:
    rest = b.rest_after
    low = sig.height_rel < float(np.median(sig.height_rel[rest])) + 0.1
    dh = sig.rate(sig.height_m)
    dhead = sig.rate(sig.head_height_m)
    pitch = sig.trunk_pitch_deg
    pitch_rate = sig.rate(pitch)
    lo = max(b.rise, b.sit - int(sig.fps))
    peak = lo + int(np.argmax(pitch[lo:min(rest.stop, b.sit + int(sig.fps))]))
    stop = rest.stop
    rest_wrists = np.median(sig.wrists_m[rest], axis=0)
    wrists_off = np.linalg.norm(sig.wrists_m - rest_wrists, axis=2).max(axis=1)
    return {
        "wrists_rest": first_true(wrists_off < _at_rest(wrists_off, rest, th.wrist_rest_m),
                                  b.sit, 1, stop),
        "height_settles": _settles(
            lambda q: first_true(low & (np.abs(dh) < q), b.sit, 1, stop),
            th.settle_height_rate, _noise_level(dh, rest)),
        "head_settles": _settles(
            lambda q: first_true(low & (sig.head_speed < q) & (dhead > -q), b.sit, 1, stop),
            th.settle_head_speed, _noise_level(dhead, rest)),
        "trunk_settles": _settles(
            lambda q: first_true((np.abs(pitch_rate) < q) & (pitch < pitch[peak]
                                                             - th.settle_pitch_drop_deg),
                                 peak, 1, stop),
            th.settle_pitch_rate, _noise_level(pitch_rate, rest)),
    }
