"""Imports go down the layers written in DEVELOPERS.md (section "Layers"), never up."""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
#: The ``iaso`` command: it loads every package's ``cli`` module by name.
ENTRY_POINTS = {"iaso.cli", "iaso.__main__"}


def layers(text: str) -> dict[str, int]:
    """Package -> level from the numbered list of the "Layers" section: ``N. `pkg`: ...``."""
    section = text.split("\n## Layers\n", 1)[1].split("\n## ", 1)[0]
    out: dict[str, int] = {}
    for line in section.splitlines():
        if m := re.match(r"(\d+)\. (.*?):", line):
            for name in re.findall(r"`(\w+)`", m.group(2)):
                out[name] = int(m.group(1))
    return out


def packages() -> list[str]:
    """The top-level packages ``pyproject.toml`` ships."""
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    include = conf["tool"]["setuptools"]["packages"]["find"]["include"]
    return sorted(p.rstrip("*") for p in include)


def imported(path: Path) -> set[str]:
    """Absolute module names ``path`` imports anywhere (in functions too), including literal
    ``importlib.import_module("...")`` calls."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "import_module"
              and node.args and isinstance(node.args[0], ast.Constant)):
            names.add(str(node.args[0].value))
    return names


def wrong_way(level: dict[str, int]) -> list[str]:
    found = []
    for pkg in level:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            if module in ENTRY_POINTS:
                continue
            for name in sorted(imported(path)):
                top = name.split(".")[0]
                if top in level and top != pkg and level[top] >= level[pkg]:
                    found.append(f"{path.relative_to(ROOT)} imports {name} "
                                 f"({top} is layer {level[top]}, {pkg} {level[pkg]})")
    return found


def test_every_package_has_a_layer():
    level = layers((ROOT / "DEVELOPERS.md").read_text(encoding="utf-8"))
    assert sorted(level) == packages()


def test_no_package_imports_one_on_its_own_layer_or_above():
    level = layers((ROOT / "DEVELOPERS.md").read_text(encoding="utf-8"))
    assert wrong_way(level) == []


def test_the_check_sees_imports_inside_functions_and_by_name(tmp_path):
    path = tmp_path / "m.py"
    path.write_text("import importlib\n\ndef f():\n    from capture.pose import x\n"
                    "    importlib.import_module('robot.cli')\n")
    assert imported(path) == {"importlib", "capture.pose", "robot.cli"}
    assert layers("x\n## Layers\n\n1. `a`: core `b`\n2. `c`, `d`: top\n## Next\n3. `e`: no\n") \
        == {"a": 1, "c": 2, "d": 2}
