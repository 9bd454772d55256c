"""What every TUG phase boundary, pause and measurement means, in words a clinician can
check against the report's plots. The report (`analysis.report`), ``tug.json`` and
``docs/tug.md`` all show these texts; they describe what `analysis.events`,
`analysis.segmentation`, `analysis.pauses`, `analysis.tempo` and `analysis.vertical` do.
"""

from __future__ import annotations

#: Per boundary (in trial order), the physical events it is found from.
BOUNDARY_DEFINITIONS: dict[str, str] = {
    "start": (
        "Start of the sit-to-stand (sitting -> sit-to-stand): the first movement of the "
        "rise, of the head or of the arms: the head leaves its resting position by 2 cm "
        "(from its last moment slower than 0.1 m/s, looking back from its peak before the "
        "pelvis rises); the last moment before the rise with both elbows slower than "
        "0.1 m/s (or than what 90 % of the seated frames read, the landmarks' own noise "
        "there, up to 0.2 m/s). Where one camera's depth makes the shoulder and hip lines "
        "noise (and the elbows with them), the head's two moments and the trunk's forward "
        "rotation rate back below 10 deg/s."),
    "standing": (
        "Standing (sit-to-stand -> walk out): the pelvis is 0.55 leg lengths in front of the "
        "seat, or within 3 % of its standing height (its median height from rising to "
        "sitting down)."),
    "turn_start": (
        "Start of the turn (walk out -> turn): the shoulder line starts to rotate (more "
        "than 10 deg from facing along the walkway: the last frame seen facing along it, "
        "back from the turn point, not one filled across a stretch without tracking), or "
        "the pelvis is 0.3 m from the point farthest from the chair. A turn never starts "
        "inside a standing stop: a turn found starting less than 0.5 s before a stop "
        "starts after it, unless the body had already turned 10 deg by the stop (then the "
        "stop is a freeze within the turn). Where the shoulder and hip lines are too noisy "
        "to read (one camera, most pairs), their turning is not checked, and a turn found "
        "before a stop made within 0.3 m of the farthest point also starts after it."),
    "turn_end": (
        "End of the turn (turn -> walk back): the pelvis passes the point farthest from the "
        "chair, the walking direction is within 30 deg of straight back to the chair (above "
        "0.3 m/s), or the hip line is back within 15 deg of facing along the walkway."),
    "approach": (
        "Start of the turn to sit (walk back -> turn to sit): the pelvis is 1 m from the "
        "seat, the hip line turns more than 15 deg within 1.6 m of it (looking back from "
        "its peak, so a moment of landmark noise before it does not count), or the onset "
        "of the hip and shoulder rotation (below 5 deg, looking back from its peak). A stop "
        "just after it is treated as for the turn's start."),
    "seated": (
        "Seated (turn to sit -> sitting): the pelvis is down and moves vertically slower "
        "than 0.05 m/s, the head is slower than 0.1 m/s with the pelvis down, the trunk "
        "rotates slower than 20 deg/s after leaning back 15 deg, or both wrists are within "
        "5 cm of where they rest seated after the trial (not where the lines are noise; "
        "where no frame is that "
        "quiet, the limit is 3 times the rate's own noise while seated after the trial: a "
        "person sitting still does not move, so that is the landmarks' noise). Down: within "
        "10 % of the "
        "standing height of the seat: the pelvis's level 2 s after it comes below the "
        "sit/stand midpoint, or its lowest rest after the trial where that is 15 % lower "
        "(a hold on the way down is not the seat)."),
}

#: How the events become a boundary, and what seen / estimated / missing mean.
BOUNDARY_RULE = (
    "Each boundary is the mean of its events (the start, one end of the total time, their "
    "median), each shifted by the labelling convention "
    "learnt from labelled trials (the model's offset, in seconds); the standing, turn and "
    "approach are then moved by at most "
    "0.2 s by the votes of the frames within 0.4 s of them (a linear model of the body "
    "signals around it, also learnt). Where the shoulder and hip lines lie more than 12 "
    "deg from across the walkway while the person walks (their orientations are then "
    "noise, as one camera's depth gives them), the events made of them and of the elbows "
    "and wrists are not used, the start and seated are the median of their events, "
    "and the votes, of every boundary, read every signal but the lines: the turn and the "
    "approach are timed from the walking path alone. "
    "The events are found on a copy of the recording "
    "with the stops taken out and the tempo brought to that of the labelled trials; the "
    "boundaries are then put back on the recording's own time line.")

STATUS_DEFINITIONS: dict[str, str] = {
    "seen": "found in the recording, with at least 1 s of sitting before the start and "
            "after the seated boundary",
    "estimated": "put at the recording's first (or last) frame because the recording "
                 "begins mid-rise (or ends before the person is seated): the total time is "
                 "then a lower bound ('at least'); or found with less than 0.5 s of sitting "
                 "before the start (0.3 s after the seated boundary), too little to be sure "
                 "the movement had not begun (or ended); or found in a stretch of at least "
                 "0.2 s in which the person was not tracked (or at its first frame after), "
                 "where the landmarks are filled by straight lines",
    "missing": "not found; the phases on either side are left unlabelled",
}

PAUSE_DEFINITION = (
    "Pause: at least 1 s upright with the pelvis slower than 0.1 m/s over the floor and the "
    "body turning slower than 15 deg/s; a moment of at most 0.3 s faster than that inside "
    "it does not end it. For a patient more than 1.5 times slower than the labelled trials "
    "(the tempo) the 0.1 m/s shrinks by 1.5 / tempo (at least twice the landmarks' speed "
    "noise), read over windows tempo / 1.5 times as long: their slow turns and first steps "
    "are not stops. A moment of up to 1 s in which the pelvis stays within 10 cm of where it "
    "stood and the body within 10 deg of the way it faced does not end a stop either. "
    "A standing stop of any length is a pause and never "
    "part of the turn or of the walk's timing; scored against 6-phase labels it counts as "
    "the walk it interrupts.")

TEMPO_DEFINITION = (
    "Tempo: the median ratio of the rise (pelvis from 20 % to 80 % of the way up), the "
    "sitting down (80 % to 20 % of the way down) and the time upright to the same "
    "movements of the labelled trials; 2 means twice as slow. A rise or a sitting down (its "
    "still moments left out) or a turn (from the shoulder line starting to rotate to the "
    "walk back at 0.3 m/s) more than 1.5 times slower or faster than that is timed at its "
    "own tempo (own_tempo), over the stretch around it where the labelled trials put its "
    "boundaries, unless a stop or a gap in tracking interrupts it.")

VERTICAL_DEFINITION = (
    "Vertical: the mean ankle-to-shoulder direction while the body is extended, tilted along "
    "the walking direction so that the pelvis stays at one height while walking (1 m of "
    "walking needed, faster than 0.3 m/s or, for a slower patient, than 30 % of their own "
    "walking speed). The given up axis is only a hint; more than 20 deg off it is reported.")

MEASURE_DEFINITIONS: dict[str, str] = {
    "total_time_s": "start to seated, seconds, stops included",
    "phase_durations_s": "seconds per phase (pauses listed apart)",
    "steps": "extremes of the ankle separation along the direction of travel in each walk",
    "cadence_steps_per_min": "steps of both walks per minute of walking",
    "gait_speed_m_s": "median speed along the walkway in each walk",
    "turn_duration_s": "duration of the turn phase",
    "turn_angle_deg": "change of the body heading (or of the walking direction for a sensor "
                      "that cannot see the back, taken along the path walked for a walker "
                      "slower than 0.83 m/s) over the turn; none from a walking direction "
                      "that turns by over 360 deg (a pelvis path that loops where the "
                      "sensor lost the turning body)",
    "turn_peak_velocity_deg_s": "fastest rate of the body heading over the turn; not given "
                                "where the turn angle comes from the walking direction (its "
                                "rate near the turn point is the pelvis's path bending, not "
                                "the body turning)",
    "walk_distance_m": "pelvis distance from the seat to the farthest point",
}

RATES_DEFINITION = (
    "Rates (speeds, the trunk's pitch rate, the pelvis's vertical speed): the slope of a "
    "local quadratic fit over 0.3 s, longer where the recording's landmark jitter would "
    "leave more than 0.03 m/s of noise in a speed (up to 0.7 s). The jitter is measured "
    "from the frame-to-frame second differences of the body's landmarks.")
