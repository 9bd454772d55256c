"""The pose landmark models: names, the heavy model's installation, its checks and errors."""

from __future__ import annotations

import hashlib
import io
import tarfile

import pytest

from capture import pose_models
from capture.pose import PoseSettings
from iaso.cli import main
from iaso.errors import InputFileError, UsageError


@pytest.fixture
def target(tmp_path, monkeypatch):
    """The heavy model's place moved into tmp_path; (path, fake model bytes whose SHA-256 is
    the one expected)."""
    path = tmp_path / "mediapipe" / "pose_landmark_heavy.tflite"
    path.parent.mkdir()
    data = b"not really a model" * 1000
    monkeypatch.setattr(pose_models, "model_path", lambda name: path.with_name(
        f"pose_landmark_{pose_models.check_model(name)}.tflite"))
    monkeypatch.setattr(pose_models, "HEAVY_SHA256", hashlib.sha256(data).hexdigest())
    monkeypatch.setattr(pose_models, "HEAVY_SIZE", len(data))
    return path, data


def _tarball(path, members: dict[str, bytes]):
    with tarfile.open(path, "w:gz") as tar:
        for name, data in members.items():
            info = tarfile.TarInfo(name)
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
    return path


def test_model_names():
    assert pose_models.MODELS == {"full": 1, "heavy": 2}
    with pytest.raises(UsageError, match="pose model must be one of full, heavy, got 'lite'"):
        PoseSettings(model="lite")
    assert PoseSettings().name == "full"
    # the full model ships in the mediapipe wheel, where the solution looks for it
    assert pose_models.is_installed("full")
    assert pose_models.model_path("full").stat().st_size > 1_000_000


def test_heavy_is_refused_until_installed(target, tmp_path):
    path, data = target
    with pytest.raises(InputFileError) as err:
        PoseSettings(model="heavy")
    assert str(err.value) == (f"{path}: the heavy pose model is not installed; run "
                              "`iaso models install heavy` (uses npm; or --from FILE)")
    task = tmp_path / "m.task"
    task.write_bytes(b"x")
    with pytest.raises(UsageError, match=r"a \.task model and the heavy model exclude each other"):
        PoseSettings(model="heavy", task_model=task)
    path.write_bytes(data[:-1])  # a partial copy is not the model
    assert not pose_models.is_installed("heavy")


def test_install_from_the_model_file_and_from_a_package_tarball(target, tmp_path):
    path, data = target
    model = tmp_path / "pose_landmark_heavy.tflite"
    model.write_bytes(data)
    assert pose_models.install_heavy(model) == path
    assert path.read_bytes() == data and pose_models.is_installed("heavy")
    assert PoseSettings(model="heavy").name == "heavy"
    path.unlink()
    tgz = _tarball(tmp_path / "pose.tgz", {"package/README.md": b"hi",
                                           "package/pose_landmark_heavy.tflite": data})
    assert pose_models.install_heavy(tgz) == path and path.read_bytes() == data
    assert not path.with_name(path.name + ".partial").exists()


def test_install_refuses_a_wrong_file_and_keeps_what_is_there(target, tmp_path, capsys):
    path, _ = target
    wrong = tmp_path / "wrong.tflite"
    wrong.write_bytes(b"something else")
    with pytest.raises(InputFileError, match=r"wrong\.tflite: SHA-256 [0-9a-f]{16}\.\.\. is not "
                       r"the heavy pose model's"):
        pose_models.install_heavy(wrong)
    assert not path.exists()
    empty = _tarball(tmp_path / "empty.tgz", {"package/README.md": b"hi"})
    with pytest.raises(InputFileError, match=r"empty\.tgz: no package/pose_landmark_heavy"
                       r"\.tflite in this tarball"):
        pose_models.install_heavy(empty)
    with pytest.raises(InputFileError, match=r"none\.tgz: file not found"):
        pose_models.install_heavy(tmp_path / "none.tgz")
    assert main(["models", "install", "heavy", "--from", str(wrong)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_install_without_npm_says_so(target, tmp_path, monkeypatch):
    monkeypatch.setattr(pose_models.shutil, "which", lambda name: None)
    with pytest.raises(InputFileError, match=r"npm not found: the heavy pose model comes from "
                       r"the npm package @mediapipe/pose@0\.5\.1675469404"):
        pose_models.install_heavy(cache_dir=tmp_path / "cache")


def test_npm_failure_names_the_cause(target, tmp_path, monkeypatch):
    """An unreachable registry (here a closed local port) fails at once, with npm's reason."""
    import shutil

    if shutil.which("npm") is None:
        pytest.skip("npm is not installed")
    monkeypatch.setenv("npm_config_registry", "http://127.0.0.1:9/")
    with pytest.raises(InputFileError, match=r"npm pack @mediapipe/pose@0\.5\.1675469404 "
                       r"failed: FetchError: request to http://127\.0\.0\.1:9/.* ECONNREFUSED"):
        pose_models.install_heavy(cache_dir=tmp_path / "cache")
    assert not target[0].exists()
    npm_out = ("npm error code E404\nnpm error 404 Not Found - GET https://registry/x\n"
               "npm error A complete log of this run can be found in: /root/.npm/x.log\n")
    assert pose_models._npm_reason(npm_out) == "404 Not Found - GET https://registry/x"
    assert pose_models._npm_reason("") == "no output"


def test_installed_heavy_model_is_the_published_one(heavy_model):
    path = pose_models.model_path(heavy_model)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    assert digest == pose_models.HEAVY_SHA256


def test_models_command_lists_them(capsys):
    assert main(["models"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[:2] for ln in lines] == [["full", "model_complexity=1"],
                                                ["heavy", "model_complexity=2"]]
    with pytest.raises(SystemExit) as stop:
        main(["process", "somewhere", "--pose-model", "lite"])
    assert stop.value.code == 2
    assert "argument --pose-model: invalid choice: 'lite'" in capsys.readouterr().err
