"""Progress reports: drawn on a terminal, nothing under -q or into a file or pipe."""

from __future__ import annotations

import io

import numpy as np

from iaso.progress import ProgressBar, for_command


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_bars_are_drawn_on_a_terminal_and_cleared_at_the_end():
    term = _Terminal()
    with for_command(quiet=False, file=term) as bar:
        assert bar.enabled
        for i in range(1, 11):
            bar(i, 10, "pose (full model)")
        bar(3, 0, "board in cam0.mp4")  # no known total
    text = term.getvalue()
    assert "pose (full model)" in text and "10/10" in text and "board in cam0.mp4" in text


def test_nothing_under_quiet_or_when_not_a_terminal():
    for bar in (for_command(quiet=True, file=_Terminal()), for_command(quiet=False,
                                                                      file=io.StringIO())):
        assert not bar.enabled
        with bar:
            bar(1, 2, "x")
    quiet = _Terminal()
    with ProgressBar(enabled=False, file=quiet) as bar:
        bar(1, 2, "x")
    assert quiet.getvalue() == ""


def test_the_live_labeller_reports_every_frame_it_labels():
    from classifier.labelling import label_recording
    from classifier.model import default_model
    from tests.classifier import skeletons as sk

    points, t, _ = sk.sequence([("standing", 2.0), ("sitting", 2.0)])
    seen = []
    label_recording(points, t, "+z", default_model(), offline=False,
                    progress=lambda done, total, what: seen.append((done, total, what)))
    assert seen[-1] == (len(t), len(t), "posture (live labeller)")
    assert np.all(np.diff([d for d, _, _ in seen]) > 0)
