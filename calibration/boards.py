"""Calibration boards: chessboard and ChArUco, parsed from a spec string or a board TOML,
their 3-D corner model, and a printable image at true scale.

Spec strings::

    chessboard:COLSxROWS:SQUARE_MM               inner corners, e.g. chessboard:9x6:25
    charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT[:inverted]
                                                 squares, e.g. charuco:4x5:54:40.5:DICT_4X4_1000

A board TOML is caliscope's ``charuco.toml`` (``columns``, ``rows``, ``dictionary``,
``square_size_override_cm``, ``aruco_scale``, ``inverted``) or the same keys as the spec
(``kind``, ``columns``, ``rows``, ``square_mm``, ``marker_mm``, ``dictionary``, ``inverted``).

Board frame: origin at the first inner corner (chessboard) or the outer corner next to corner 0
(ChArUco, as OpenCV defines it), x along a row, y down the columns, z = x × y, which
points *into* the board (away from a camera that sees its printed side).
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from iaso.errors import UsageError
from iaso.privacy import make_output_dir, output_file

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

KINDS = ("chessboard", "charuco")
_SPEC_HELP = ("expected chessboard:COLSxROWS:SQUARE_MM (inner corners) or "
              "charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT_4X4_1000[:inverted] (squares)")


@dataclass(frozen=True)
class Board:
    """A planar calibration target.

    Attributes
    ----------
    kind : "chessboard" or "charuco"
    columns, rows : int
        Chessboard: inner corners along x and y. ChArUco: squares along x and y.
    square_m : float
        Side of one square in metres.
    marker_m : float or None
        ChArUco marker side in metres.
    dictionary : str or None
        ChArUco ArUco dictionary name (``DICT_4X4_1000``).
    inverted : bool
        ChArUco printed with black and white swapped (caliscope's option).
    """

    kind: str
    columns: int
    rows: int
    square_m: float
    marker_m: float | None = None
    dictionary: str | None = None
    inverted: bool = False

    def __post_init__(self) -> None:
        # 5.4 cm and 54 mm must compare equal: sizes are kept to the nanometre.
        object.__setattr__(self, "square_m", round(float(self.square_m), 9))
        if self.marker_m is not None:
            object.__setattr__(self, "marker_m", round(float(self.marker_m), 9))
        if self.kind not in KINDS:
            raise UsageError(f"board kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        low = 3 if self.kind == "chessboard" else 2
        if self.columns < low or self.rows < low:
            what = "inner corners" if self.kind == "chessboard" else "squares"
            raise UsageError(f"a {self.kind} needs at least {low}x{low} {what}, "
                             f"got {self.columns}x{self.rows}")
        if not self.square_m > 0:
            raise UsageError(f"board square size must be positive, got {self.square_m} m")
        if self.kind == "charuco":
            if self.marker_m is None or not 0 < self.marker_m < self.square_m:
                raise UsageError(f"ChArUco marker size must be positive and smaller than the "
                                 f"square ({self.square_m * 1000:g} mm), got "
                                 f"{None if self.marker_m is None else self.marker_m * 1000} mm")
            if not self.dictionary or not self.dictionary.startswith("DICT_"):
                raise UsageError(f"ChArUco dictionary must be an OpenCV name like "
                                 f"DICT_4X4_1000, got {self.dictionary!r}")

    @property
    def corner_grid(self) -> tuple[int, int]:
        """Inner corners (along x, along y)."""
        if self.kind == "chessboard":
            return self.columns, self.rows
        return self.columns - 1, self.rows - 1

    @property
    def squares(self) -> tuple[int, int]:
        """Squares (along x, along y)."""
        cx, cy = self.corner_grid
        return cx + 1, cy + 1

    @property
    def n_corners(self) -> int:
        cx, cy = self.corner_grid
        return cx * cy

    @property
    def symmetric(self) -> bool:
        """True when a half turn of the board looks the same (chessboard only): then the
        orientation of a view is ambiguous. ChArUco markers make every corner unique."""
        return self.kind == "chessboard" and (self.columns + self.rows) % 2 == 0

    @property
    def size_m(self) -> tuple[float, float]:
        sx, sy = self.squares
        return sx * self.square_m, sy * self.square_m

    def object_points(self) -> npt.NDArray[np.float64]:
        """Corner positions in the board frame, shape (N, 3) metres, z = 0.

        Chessboard corner ``i + j * cols`` is at ``(i, j) * square``; ChArUco corner ids
        follow OpenCV's ``CharucoBoard.getChessboardCorners`` (origin one square in).
        """
        cx, cy = self.corner_grid
        ij = np.stack(np.meshgrid(np.arange(cx), np.arange(cy)), axis=-1).reshape(-1, 2)
        offset = 0.0 if self.kind == "chessboard" else 1.0
        pts = np.zeros((ij.shape[0], 3))
        pts[:, :2] = (ij + offset) * self.square_m
        return pts

    def spec(self) -> str:
        """The spec string that parses back to this board."""
        if self.kind == "chessboard":
            return f"chessboard:{self.columns}x{self.rows}:{self.square_m * 1000:g}"
        tail = ":inverted" if self.inverted else ""
        return (f"charuco:{self.columns}x{self.rows}:{self.square_m * 1000:g}:"
                f"{(self.marker_m or 0) * 1000:g}:{self.dictionary}{tail}")

    def describe(self) -> str:
        if self.kind == "chessboard":
            return (f"chessboard with {self.columns}x{self.rows} inner corners, "
                    f"{self.square_m * 1000:g} mm squares")
        inv = ", inverted" if self.inverted else ""
        return (f"ChArUco {self.columns}x{self.rows} squares, {self.square_m * 1000:g} mm "
                f"squares, {(self.marker_m or 0) * 1000:g} mm markers, {self.dictionary}{inv}")


def parse_board(spec: str) -> Board:
    """A `Board` from a spec string or the path of a board TOML.

    Raises `UsageError` naming what was expected.
    """
    text = spec.strip()
    if text.lower().endswith(".toml"):
        return load_board_toml(Path(text))
    parts = text.split(":")
    kind = parts[0].lower()
    if kind not in KINDS:
        raise UsageError(f"--board {spec!r}: {_SPEC_HELP}")
    m = re.fullmatch(r"(\d+)[xX](\d+)", parts[1]) if len(parts) > 1 else None
    if m is None:
        raise UsageError(f"--board {spec!r}: size must be COLSxROWS like 9x6; {_SPEC_HELP}")
    cols, rows = int(m.group(1)), int(m.group(2))
    try:
        numbers = [float(v) for v in parts[2:4 if kind == "charuco" else 3]]
    except ValueError as err:
        raise UsageError(f"--board {spec!r}: sizes must be millimetres; {_SPEC_HELP}") from err
    if kind == "chessboard":
        if len(parts) != 3:
            raise UsageError(f"--board {spec!r}: {_SPEC_HELP}")
        return Board("chessboard", cols, rows, numbers[0] / 1000)
    if len(parts) not in (5, 6) or len(numbers) != 2:
        raise UsageError(f"--board {spec!r}: {_SPEC_HELP}")
    inverted = len(parts) == 6
    if inverted and parts[5].lower() != "inverted":
        raise UsageError(f"--board {spec!r}: the last field may only be 'inverted'")
    return Board("charuco", cols, rows, numbers[0] / 1000, numbers[1] / 1000,
                 parts[4].upper(), inverted)


def load_board_toml(path: Path) -> Board:
    """Read caliscope's ``charuco.toml`` or this project's board TOML."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as err:
        raise UsageError(f"{path}: board file not found") from err
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise UsageError(f"{path}: cannot read board TOML ({err})") from err
    data = data.get("charuco", data)
    try:
        return _board_from_dict(data)
    except KeyError as err:
        raise UsageError(f"{path}: board field {err.args[0]} is missing") from err
    except (TypeError, ValueError) as err:
        raise UsageError(f"{path}: malformed board field ({err})") from err


def _board_from_dict(data: dict[str, Any]) -> Board:
    kind = str(data.get("kind", "charuco" if "dictionary" in data else "chessboard"))
    cols, rows = int(data["columns"]), int(data["rows"])
    if "square_mm" in data:
        square_m = float(data["square_mm"]) / 1000
    elif "square_size_override_cm" in data:
        square_m = float(data["square_size_override_cm"]) / 100
    else:  # caliscope without override: the board fills board_width x board_height
        unit = {"inch": 0.0254, "cm": 0.01, "mm": 0.001}[str(data.get("units", "inch"))]
        square_m = min(float(data["board_width"]) / cols, float(data["board_height"]) / rows) * unit
    if kind == "chessboard":
        return Board("chessboard", cols, rows, square_m)
    if "marker_mm" in data:
        marker_m = float(data["marker_mm"]) / 1000
    else:
        marker_m = square_m * float(data.get("aruco_scale", 0.75))
    return Board("charuco", cols, rows, square_m, marker_m, str(data["dictionary"]),
                 bool(data.get("inverted", False)))


def cv_dictionary(name: str):  # -> cv2.aruco.Dictionary
    """The OpenCV ArUco dictionary called ``name``; `UsageError` lists the valid names."""
    import cv2

    value = getattr(cv2.aruco, name, None)
    if not isinstance(value, int):
        names = ", ".join(n for n in dir(cv2.aruco) if n.startswith("DICT_") and n.isupper())
        raise UsageError(f"unknown ArUco dictionary {name!r}; expected one of {names}")
    return cv2.aruco.getPredefinedDictionary(value)


def cv_charuco_board(board: Board):  # -> cv2.aruco.CharucoBoard
    import cv2

    return cv2.aruco.CharucoBoard(board.squares, board.square_m, board.marker_m,
                                  cv_dictionary(board.dictionary or ""))


def render_board(board: Board, *, dpi: int = 300) -> npt.NDArray[np.uint8]:
    """A printable greyscale image of the board at ``dpi``, shape (H, W).

    A white margin of one square surrounds the pattern (detectors need it); below it the
    spec, the square size to check with a ruler, and a 50 mm scale bar.
    """
    import cv2

    sx, sy = board.squares
    sq = max(round(board.square_m * dpi / 0.0254), 8)  # whole pixels: exact pattern
    px_per_m = sq / board.square_m
    w, h = sx * sq, sy * sq
    if board.kind == "chessboard":
        xs = np.floor(np.arange(w) / sq).astype(int)
        ys = np.floor(np.arange(h) / sq).astype(int)
        pattern = np.where((xs[None, :] + ys[:, None]) % 2 == 0, 0, 255).astype(np.uint8)
    else:
        pattern = cv_charuco_board(board).generateImage((w, h), marginSize=0, borderBits=1)
        if board.inverted:
            pattern = 255 - pattern
    margin = max(round(sq / 2), round(0.008 * px_per_m))
    scale = max(w / 900, 0.35)  # text fills about half the board's width
    text_h = round(130 * scale)
    page = np.full((h + 2 * margin + text_h, w + 2 * margin), 255, np.uint8)
    page[margin:margin + h, margin:margin + w] = pattern
    thick = max(1, round(2 * scale))
    y0 = margin + h + round(margin * 0.4) + round(22 * scale)
    lines = [board.spec(), f"square {board.square_m * 1000:g} mm: check with a ruler "
             f"(print at 100 %, no 'fit to page')"]
    for k, line in enumerate(lines):
        cv2.putText(page, line, (margin, y0 + k * round(34 * scale)), cv2.FONT_HERSHEY_SIMPLEX,
                    scale * (1.0 if k == 0 else 0.7), 0, thick, cv2.LINE_AA)
    bar = round(0.05 * px_per_m)
    yb = y0 + 2 * round(34 * scale)
    if margin + bar < page.shape[1]:
        cv2.rectangle(page, (margin, yb), (margin + bar, yb + round(8 * scale)), 0, -1)
        cv2.putText(page, "50 mm", (margin + bar + round(10 * scale), yb + round(10 * scale)),
                    cv2.FONT_HERSHEY_SIMPLEX, scale * 0.6, 0, thick, cv2.LINE_AA)
    return page


def board_dpi(board: Board, dpi: int) -> float:
    """The exact resolution of `render_board` (squares are whole pixels)."""
    return max(round(board.square_m * dpi / 0.0254), 8) * 0.0254 / board.square_m


def save_board(board: Board, path: str | Path, *, dpi: int = 300) -> Path:
    """Write the board as PNG (dpi recorded) or PDF (page of the board's true size)."""
    from PIL import Image

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".png", ".pdf"):
        raise UsageError(f"{path}: board output must end in .png or .pdf")
    image = Image.fromarray(render_board(board, dpi=dpi))
    dpi = board_dpi(board, dpi)
    try:
        make_output_dir(path.parent)
        with output_file(path) as tmp:
            if suffix == ".pdf":
                image.save(tmp, "PDF", resolution=dpi)
            else:
                image.save(tmp, "PNG", dpi=(dpi, dpi))
    except OSError as err:
        from iaso.errors import RecordingError

        raise RecordingError(f"{path}: cannot write board image ({err})") from err
    return path
