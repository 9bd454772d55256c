"""Does every runtime dependency resolve as a binary wheel for the robot (aarch64, Python 3.10)?

Reads ``[project].dependencies`` (and the ``ros`` extra) from pyproject.toml, evaluates their
environment markers for Linux/aarch64/CPython 3.10, and runs for each one::

    pip download --only-binary=:all: --platform manylinux2014_aarch64 \\
        --python-version 3.10 --no-deps -d TMP "<requirement>"

``--glibc 2.31`` (JetPack 5 is Ubuntu 20.04, glibc 2.31) also accepts the newer
``manylinux_2_X_aarch64`` wheels up to that glibc. Prints one line per requirement and exits
1 when any does not resolve. Needs the package index (the only network access).

    .venv/bin/python scripts/check_aarch64_deps.py [--glibc 2.31] [--no-extra]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

try:
    from packaging.requirements import Requirement
except ModuleNotFoundError:  # pip always carries a copy
    from pip._vendor.packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[1]
TARGET_ENV = {"python_version": "3.10", "python_full_version": "3.10.12",
              "platform_machine": "aarch64", "sys_platform": "linux", "os_name": "posix",
              "platform_system": "Linux", "implementation_name": "cpython",
              "platform_python_implementation": "CPython", "extra": ""}


def runtime_requirements(pyproject: Path, extras: list[str]) -> list[str]:
    """Requirements that apply on the target (markers evaluated for aarch64 / 3.10)."""
    project = tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]
    reqs = list(project.get("dependencies", []))
    for extra in extras:
        reqs += project.get("optional-dependencies", {}).get(extra, [])
    out = []
    for text in reqs:
        req = Requirement(text)
        if req.marker is None or req.marker.evaluate(TARGET_ENV):
            req.marker = None
            out.append(str(req))
    return out


def platforms(glibc: str | None) -> list[str]:
    tags = ["manylinux2014_aarch64"]
    if glibc:
        major, minor = (int(x) for x in glibc.split("."))
        tags += [f"manylinux_{major}_{m}_aarch64" for m in range(17, minor + 1)]
    return tags


def resolve(req: str, tags: list[str], dest: Path) -> tuple[bool, str]:
    """(resolved, wheel file name or pip's last error line)."""
    cmd = [sys.executable, "-m", "pip", "download", "--only-binary=:all:", "--python-version",
           "3.10", "--no-deps", "--quiet", "-d", str(dest)]
    for tag in tags:
        cmd += ["--platform", tag]
    before = set(dest.iterdir())
    proc = subprocess.run([*cmd, req], capture_output=True, text=True)
    if proc.returncode == 0:
        new = sorted(p.name for p in set(dest.iterdir()) - before)
        return True, ", ".join(new) or "(already downloaded)"
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    return False, lines[-1] if lines else f"pip exited {proc.returncode}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--glibc", metavar="X.Y",
                        help="also accept manylinux_X_Y wheels up to this glibc (e.g. 2.31)")
    parser.add_argument("--no-extra", action="store_true", help="skip the [ros] extra")
    parser.add_argument("--pyproject", type=Path, default=ROOT / "pyproject.toml")
    args = parser.parse_args(argv)
    reqs = runtime_requirements(args.pyproject, [] if args.no_extra else ["ros"])
    tags = platforms(args.glibc)
    print(f"target: CPython 3.10, platforms {', '.join(tags)}")
    failed = []
    with tempfile.TemporaryDirectory() as tmp:
        for req in reqs:
            ok, detail = resolve(req, tags, Path(tmp))
            print(f"  {'ok  ' if ok else 'FAIL'} {req:28s} {detail}", flush=True)
            if not ok:
                failed.append(req)
    if failed:
        print(f"{len(failed)} of {len(reqs)} do not resolve: {', '.join(failed)} "
              "(see docs/robot.md for building them on the Jetson)")
        return 1
    print(f"all {len(reqs)} resolve")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
