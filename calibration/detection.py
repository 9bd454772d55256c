"""Finding a board in an image: corners with sub-pixel refinement, a consistent corner
order, and a reason when nothing is found.

Corner order: OpenCV's chessboard finder may start at any corner and run either way. A
camera sees the printed side, so the image orientation of (corner 0 -> 1, corner 0 -> next
row) is fixed; it is made clockwise (board x right, y down, as printed) and, on boards that a
half turn does not map onto themselves, the square inside corner 0 is made dark, as printed.
Every camera then agrees on which physical corner is which: without this a stereo pair can
pair mirrored corners and put the board, or the cameras, on the wrong side of the floor.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from calibration.boards import Board, cv_charuco_board, cv_dictionary
from iaso.progress import Report, no_progress

log = logging.getLogger(__name__)

MAX_DETECT_SIDE = 1280  # chessboards are searched on an image no larger than this
_CHESS_FLAGS = (cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
                | cv2.CALIB_CB_FAST_CHECK)
_SUBPIX = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_MAX_ITER, 40, 0.001)
MIN_CHARUCO_CORNERS = 4


@dataclass(frozen=True)
class Detection:
    """The board corners seen in one frame.

    Attributes
    ----------
    frame : int
        Frame index in its source.
    name : str
        Image file name or ``video#frame``.
    ids : ndarray of shape (N,)
        Indices into ``board.object_points()``.
    corners_px : ndarray of shape (N, 2)
        Sub-pixel corner positions.
    image_size : (width, height)
    sharpness : float
        Variance of the Laplacian inside the board's bounding box.
    """

    frame: int
    name: str
    ids: npt.NDArray[np.int64]
    corners_px: npt.NDArray[np.float64]
    image_size: tuple[int, int]
    sharpness: float

    @property
    def n(self) -> int:
        return int(self.ids.size)


def to_gray(image: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)


def detect(board: Board, image: npt.NDArray[np.uint8], frame: int = 0,
           name: str = "") -> Detection | None:
    """Find ``board`` in ``image`` (RGB, as `calibration.frames` reads it, or grey); None
    when it is not there."""
    gray = to_gray(image)
    if board.kind == "chessboard":
        found = _detect_chessboard(board, gray)
    else:
        found = _detect_charuco(board, gray)
    if found is None:
        return None
    ids, corners = found
    return Detection(frame, name or f"frame {frame}", ids, corners,
                     (gray.shape[1], gray.shape[0]), _sharpness(gray, corners))


def _find_grid(gray: npt.NDArray[np.uint8], grid: tuple[int, int],
               max_side: int = MAX_DETECT_SIDE) -> npt.NDArray[np.float64] | None:
    scale = min(1.0, max_side / max(gray.shape))
    small = gray if scale == 1.0 else cv2.resize(gray, None, fx=scale, fy=scale,
                                                 interpolation=cv2.INTER_AREA)
    ok, corners = cv2.findChessboardCorners(small, grid, flags=_CHESS_FLAGS)
    if not ok:
        return None
    return corners.reshape(-1, 2).astype(np.float64) / scale


def _detect_chessboard(board: Board, gray: npt.NDArray[np.uint8]):
    corners = _find_grid(gray, board.corner_grid)
    if corners is None:
        return None
    cols, rows = board.corner_grid
    grid = corners.reshape(rows, cols, 2)
    spacing = np.median(np.linalg.norm(np.diff(grid, axis=1), axis=-1))
    win = int(np.clip(spacing * 0.3, 3, 15))
    refined = cv2.cornerSubPix(gray, corners.astype(np.float32).reshape(-1, 1, 2),
                               (win, win), (-1, -1), _SUBPIX).reshape(rows, cols, 2)
    refined = canonical_order(refined.astype(np.float64), gray, board.symmetric)
    return np.arange(board.n_corners), refined.reshape(-1, 2)


def canonical_order(grid: npt.NDArray[np.float64], gray: npt.NDArray[np.uint8] | None,
                    symmetric: bool) -> npt.NDArray[np.float64]:
    """Reorder a (rows, cols, 2) corner grid as printed (see the module docstring)."""
    x_axis = grid[0, -1] - grid[0, 0]
    y_axis = grid[-1, 0] - grid[0, 0]
    if x_axis[0] * y_axis[1] - x_axis[1] * y_axis[0] < 0:  # mirrored: reverse the rows
        grid = grid[::-1]
    if symmetric or gray is None:
        return grid
    if _square_brightness(gray, grid, 0, 0) > _square_brightness(gray, grid, 0, 1):
        grid = grid[::-1, ::-1]  # half turn: corner 0 must touch a dark inner square
    return grid


def _square_brightness(gray: npt.NDArray[np.uint8], grid: npt.NDArray[np.float64],
                       r: int, c: int) -> float:
    quad = np.array([grid[r, c], grid[r, c + 1], grid[r + 1, c + 1], grid[r + 1, c]])
    centre = quad.mean(axis=0)
    inner = (centre + 0.5 * (quad - centre)).astype(np.int32)  # stay off the edges
    mask = np.zeros(gray.shape, np.uint8)
    cv2.fillConvexPoly(mask, inner, 1)
    vals = gray[mask > 0]
    return float(vals.mean()) if vals.size else 0.0


def _detect_charuco(board: Board, gray: npt.NDArray[np.uint8]):
    img = 255 - gray if board.inverted else gray
    detector = cv2.aruco.CharucoDetector(cv_charuco_board(board))
    corners, ids, _, _ = detector.detectBoard(img)
    if ids is None or len(ids) < MIN_CHARUCO_CORNERS:
        return None
    return ids.reshape(-1).astype(np.int64), corners.reshape(-1, 2).astype(np.float64)


def _sharpness(gray: npt.NDArray[np.uint8], corners: npt.NDArray[np.float64]) -> float:
    x0, y0 = np.floor(corners.min(axis=0)).astype(int)
    x1, y1 = np.ceil(corners.max(axis=0)).astype(int)
    roi = gray[max(y0, 0):y1 + 1, max(x0, 0):x1 + 1]
    if roi.size < 16:
        return 0.0
    return float(cv2.Laplacian(roi, cv2.CV_64F).var())


def diagnose(board: Board, image: npt.NDArray[np.uint8]) -> str:
    """Why ``board`` is not found in ``image``: the likely reason, in one phrase."""
    gray = to_gray(image)
    if board.kind == "chessboard":
        return _diagnose_chessboard(board, gray)
    return _diagnose_charuco(board, gray)


def _diagnose_chessboard(board: Board, gray: npt.NDArray[np.uint8]) -> str:
    cols, rows = board.corner_grid
    tries = sorted({(c, r) for c in range(max(3, cols - 3), cols + 4)
                    for r in range(max(3, rows - 3), rows + 4)} - {(cols, rows), (rows, cols)},
                   key=lambda g: -g[0] * g[1])
    for grid in tries:
        if _find_grid(gray, grid, max_side=800) is not None:
            return (f"a chessboard with {grid[0]}x{grid[1]} inner corners is visible, not "
                    f"{cols}x{rows}: wrong corner count? (count inner corners, where four "
                    f"squares meet; try --board chessboard:{grid[0]}x{grid[1]}:"
                    f"{board.square_m * 1000:g})")
    return _generic_reason(gray)


def check_corner_count(board: Board, det: Detection, image: npt.NDArray[np.uint8]) -> None:
    """Refuse a chessboard found as part of a larger one (OpenCV finds an 8x6 grid inside a
    9x6 board): the corners would be numbered from an arbitrary sub-grid. Run once per
    source (two searches at 640 px, ~0.2 s)."""
    from iaso.errors import BoardNotFoundError

    if board.kind != "chessboard":
        return
    gray = to_gray(image)
    cols, rows = board.corner_grid
    for g in ((cols + 1, rows), (cols, rows + 1)):
        if _find_grid(gray, g, max_side=640) is not None:
            raise BoardNotFoundError(
                f"{det.name}: wrong corner count: --board says {cols}x{rows} inner corners but "
                f"the board has at least {g[0]}x{g[1]} (count the inner corners, where four "
                f"squares meet; try --board chessboard:{g[0]}x{g[1]}:{board.square_m * 1000:g})")


def _generic_reason(gray: npt.NDArray[np.uint8]) -> str:
    lo, hi = np.percentile(gray, (0.1, 99.9))
    if hi - lo < 40:
        return "the image has almost no contrast (lens covered, too dark or overexposed)"
    small = cv2.resize(gray, (640, round(640 * gray.shape[0] / gray.shape[1])))
    if cv2.Laplacian(small, cv2.CV_64F).var() < 15:
        return "the image is blurred (out of focus or moving)"
    return ("no board visible: board too small in the frame (it should fill at least a fifth "
            "of the width), partly outside it, at a steep angle, or covered")


def _diagnose_charuco(board: Board, gray: npt.NDArray[np.uint8]) -> str:
    params = cv2.aruco.DetectorParameters()
    own = cv_dictionary(board.dictionary or "")
    for polarity, img in (("as given", 255 - gray if board.inverted else gray),
                          ("inverted", gray if board.inverted else 255 - gray)):
        _, ids, _ = cv2.aruco.ArucoDetector(own, params).detectMarkers(img)
        if ids is None:
            continue
        n_markers = (board.squares[0] * board.squares[1]) // 2
        on_board = int((ids.ravel() < n_markers).sum())
        if polarity == "inverted":
            hint = "remove ':inverted'" if board.inverted else "add ':inverted'"
            return f"{len(ids)} markers found only with black and white swapped: {hint}"
        if on_board == 0:
            return (f"{len(ids)} {board.dictionary} markers found, but none with ids "
                    f"0..{n_markers - 1} of a {board.columns}x{board.rows} board: wrong board "
                    f"size or a different board")
        return (f"only {on_board} markers found, giving fewer than {MIN_CHARUCO_CORNERS} "
                f"corners: board too small in the frame, partly outside it, or blurred")
    for name in ("DICT_4X4_50", "DICT_5X5_100", "DICT_6X6_250", "DICT_7X7_250",
                 "DICT_ARUCO_ORIGINAL", "DICT_APRILTAG_36h11"):
        if name == board.dictionary:
            continue
        for img in (gray, 255 - gray):
            _, ids, _ = cv2.aruco.ArucoDetector(cv_dictionary(name), params).detectMarkers(img)
            if ids is not None and len(ids) >= 2:
                return f"{len(ids)} markers of another dictionary ({name}) found: wrong dictionary?"
    return _generic_reason(gray)


@dataclass
class SourceDetections:
    """Everything found in one source.

    Attributes
    ----------
    spec : str
        The source as given.
    detections : list of Detection
        Frames where the board was found, in order.
    n_frames : int
        Frames examined.
    image_size : (width, height)
    missing : list of str
        Names of the frames without a board.
    """

    spec: str
    detections: list[Detection]
    n_frames: int
    image_size: tuple[int, int]
    missing: list[str]

    def by_frame(self) -> dict[int, Detection]:
        return {d.frame: d for d in self.detections}


def detect_frames(board: Board, frames, spec: str, *, require: bool = True,
                  progress: Report | None = None) -> SourceDetections:
    """Detect ``board`` in every frame of an iterable of `calibration.frames.Frame`
    (``progress``: `iaso.progress`, told of every frame searched).

    Raises `CalibrationError` when the images differ in size, and `BoardNotFoundError`
    (naming the images and the likely reason) when ``require`` and no frame has the board.
    """
    from iaso.errors import BoardNotFoundError, CalibrationError

    if board.symmetric:
        log.warning("%s: a half turn maps this board onto itself, so its orientation is "
                    "ambiguous between cameras; prefer an odd x even corner count (e.g. 9x6) "
                    "or ChArUco", board.spec())
    found: list[Detection] = []
    missing: list[str] = []
    size: tuple[int, int] | None = None
    first_name, first_missing = "", None
    n = 0
    for fr in frames:
        n += 1
        this = (fr.image.shape[1], fr.image.shape[0])
        if size is None:
            size, first_name = this, fr.name
        elif this != size:
            raise CalibrationError(f"{spec}: images of different sizes: {first_name} is "
                                   f"{size[0]}x{size[1]} but {fr.name} is {this[0]}x{this[1]}; "
                                   f"calibrate each camera resolution separately")
        det = detect(board, fr.image, fr.index, fr.name)
        (progress or no_progress)(n, 0, f"board in {Path(spec).name}")
        if det is not None and not found:
            check_corner_count(board, det, fr.image)
        if det is None:
            missing.append(fr.name)
            if first_missing is None:
                first_missing = fr.image
        else:
            found.append(det)
    if n == 0 or size is None:
        raise CalibrationError(f"{spec}: no frames could be read")
    if require and not found:
        names = ", ".join(missing[:5]) + (f" and {len(missing) - 5} more" if len(missing) > 5
                                          else "")
        reason = diagnose(board, first_missing) if first_missing is not None else ""
        raise BoardNotFoundError(f"{spec}: no {board.describe()} found in any of the {n} "
                                 f"images ({names}); likely reason: {reason}")
    log.info("%s: board found in %d of %d frames", spec, len(found), n)
    return SourceDetections(spec, found, n, size, missing)
