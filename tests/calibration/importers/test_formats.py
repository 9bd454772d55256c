"""The registry: one module per format, the options each takes, refusals before any file is read."""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import calibration.importers as importers
from calibration.importers import FORMATS
from iaso.errors import UsageError


def test_every_format_module_is_listed_and_every_listed_module_reads():
    modules = {m.name for m in pkgutil.iter_modules(importers.__path__)} - {"blocks"}
    assert {f.module for f in FORMATS.values()} == modules
    for fmt in FORMATS.values():
        assert callable(importlib.import_module(f"calibration.importers.{fmt.module}").read)


def test_the_command_line_choices_are_the_registry(capsys):
    from iaso.cli import main

    with pytest.raises(SystemExit):
        main(["calibration", "import", "--from", "kalibr", "x"])
    err = capsys.readouterr().err
    assert all(f"'{name}'" in err for name in FORMATS)


def test_options_a_format_does_not_take_or_needs_are_refused(tmp_path):
    with pytest.raises(UsageError, match="--unit-m does not apply to qualisys"):
        importers.read("qualisys", tmp_path / "x.qca.txt", unit_m=0.01)
    with pytest.raises(UsageError, match="--unit-m and --size do not apply to caliscope"):
        importers.read("caliscope", tmp_path / "c.toml", unit_m=0.01, size=(2, 2))
    with pytest.raises(UsageError, match="--unit-m is required for temugeb"):
        importers.read("temugeb", tmp_path)
    with pytest.raises(UsageError, match="must be one of qualisys, bodypose3d"):
        importers.read("kalibr", tmp_path)
