"""Intrinsic calibration of one camera: choose good views, calibrate, drop outliers,
recalibrate, and describe where in the frame the corners were seen.

View choice (no key presses): blurred views (Laplacian variance under a third of the median)
are dropped; ChArUco views missing corners are used only when there are too few complete ones
(edge corners of partial views are interpolated from fewer markers); near-duplicates (mean
corner shift under 0.2 % of the image diagonal) keep the sharper; above ``max_views`` the
views farthest apart in pose (board outline in the image) are kept. On a live camera a view is
taken when the board has been still for a few frames and differs from every view taken.

With fewer than `FEW_VIEWS` views the principal point is fixed at the image centre: a handful
of views barely constrain it (it trades off against the focal length and the board poses),
and a centre point is a far better guess for today's lenses than a poorly determined one.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import cv2
import numpy as np
import numpy.typing as npt

from calibration.boards import Board
from calibration.detection import Detection
from iaso.errors import CalibrationError
from iaso.rig import Camera

log = logging.getLogger(__name__)

MIN_VIEWS = 4
FEW_VIEWS = 10
MAX_VIEWS = 40
MAX_RMS_PX = 1.0
COVERAGE_GRID = 8
LOW_COVERAGE = 0.25
SIMPLE_MODEL = cv2.CALIB_FIX_ASPECT_RATIO | cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K3


@dataclass
class IntrinsicsResult:
    """A calibrated camera and how well it fits.

    Attributes
    ----------
    camera : Camera
        Intrinsics; rotation and translation zero.
    rms_px : float
        Reprojection RMS over the views kept.
    view_names : list of str
    view_errors_px : ndarray of shape (V,)
        Per-view RMS of the views kept.
    dropped : list of (name, error_px)
        Outlier views removed before the final fit.
    n_detected : int
        Views where the board was found, before selection.
    principal_point_fixed : bool
    coverage : float
        Fraction of the cells of an 8x8 grid over the frame holding a corner.
    """

    camera: Camera
    rms_px: float
    view_names: list[str]
    view_errors_px: npt.NDArray[np.float64]
    dropped: list[tuple[str, float]] = field(default_factory=list)
    n_detected: int = 0
    principal_point_fixed: bool = False
    coverage: float = 0.0
    views: list[Detection] = field(default_factory=list, repr=False)


def _outline(board: Board, det: Detection) -> npt.NDArray[np.float64] | None:
    """The board's outer corners in the image, shape (4, 2), via a homography."""
    obj = board.object_points()[det.ids, :2]
    if det.n < 4:
        return None
    H, _ = cv2.findHomography(obj, det.corners_px, 0)
    if H is None:
        return None
    pts = board.object_points()[:, :2]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    box = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    return cv2.perspectiveTransform(box.reshape(-1, 1, 2), H).reshape(4, 2)


def _shift_px(a: Detection, b: Detection) -> float:
    common, ia, ib = np.intersect1d(a.ids, b.ids, return_indices=True)
    if common.size < 4:
        return np.inf
    return float(np.linalg.norm(a.corners_px[ia] - b.corners_px[ib], axis=1).mean())


def select_views(board: Board, detections: list[Detection], *, max_views: int = MAX_VIEWS,
                 drop_blurred: bool = True) -> list[Detection]:
    """Sharp, complete-enough, non-redundant, well-spread views (see the module docstring).

    ``drop_blurred`` applies the blur test, meant for video (motion blur); the Laplacian
    varies with the board's size in the frame, so hand-picked stills skip it.
    """
    if not detections:
        return []
    views = list(detections)
    if drop_blurred:
        sharp = np.array([d.sharpness for d in detections])
        views = [d for d, s in zip(detections, sharp, strict=True) if s >= np.median(sharp) / 3]
    complete = [d for d in views if d.n == board.n_corners]
    if len(complete) >= FEW_VIEWS or board.kind == "chessboard":
        views = complete
    else:
        views = [d for d in views if d.n >= max(6, board.n_corners // 2)] or views
    diag = float(np.hypot(*views[0].image_size)) if views else 1.0
    kept: list[Detection] = []
    for d in sorted(views, key=lambda v: -v.sharpness):
        if all(_shift_px(d, k) > 0.002 * diag for k in kept):
            kept.append(d)
    kept.sort(key=lambda v: v.frame)
    if len(kept) <= max_views:
        return kept
    return _farthest(board, kept, max_views, diag)


def _farthest(board: Board, views: list[Detection], k: int, diag: float) -> list[Detection]:
    outlines = [_outline(board, v) for v in views]
    ok = [i for i, o in enumerate(outlines) if o is not None]
    feats = np.array([outlines[i].ravel() / diag for i in ok])
    chosen = [int(np.argmax(np.linalg.norm(feats - feats.mean(axis=0), axis=1)))]
    dist = np.linalg.norm(feats - feats[chosen[0]], axis=1)
    while len(chosen) < min(k, len(ok)):
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(feats - feats[nxt], axis=1))
    return sorted((views[ok[i]] for i in chosen), key=lambda v: v.frame)


def _fit(board: Board, views: list[Detection], size: tuple[int, int], fix_pp: bool,
         simple: bool = False):
    obj = [board.object_points()[v.ids].astype(np.float32) for v in views]
    img = [v.corners_px.astype(np.float32) for v in views]
    # Zhang's closed form from the homographies (principal point at the centre): a far
    # guess (f = image width) lets the fit settle in a wrong minimum on wide-angle lenses.
    K0 = cv2.initCameraMatrix2D(obj, img, size)
    K0[0, 2], K0[1, 2] = (size[0] - 1) / 2, (size[1] - 1) / 2
    flags = cv2.CALIB_USE_INTRINSIC_GUESS | (cv2.CALIB_FIX_PRINCIPAL_POINT if fix_pp else 0)
    if simple:
        flags |= SIMPLE_MODEL
    try:
        rms, K, dist, _, _, _, _, per_view = cv2.calibrateCameraExtended(
            obj, img, size, K0, np.zeros(5), flags=flags)
    except cv2.error as err:
        raise CalibrationError(f"OpenCV calibration failed on {len(views)} views "
                               f"({err.err}); the views may be degenerate (all parallel)") from err
    return float(rms), K, dist.ravel(), per_view.ravel()


def calibrate_intrinsics(board: Board, detections: list[Detection], *, name: str = "cam_0",
                         principal_point: str = "auto", max_views: int = MAX_VIEWS,
                         select: bool = True, drop_blurred: bool = True,
                         model: str = "auto") -> IntrinsicsResult:
    """Calibrate one camera from its detections.

    Parameters
    ----------
    principal_point : "auto", "free" or "centre"
        "auto" fixes it at the image centre with fewer than `FEW_VIEWS` views.
    model : "auto", "full" or "simple"
        "full": fx, fy, k1, k2, p1, p2, k3. "simple": fx = fy, k1, k2. "auto" is simple
        when the corners cover less than `LOW_COVERAGE` of the frame: the outer terms
        would then be fitted to noise (and drag the focal length with them).

    Raises `CalibrationError` with fewer than `MIN_VIEWS` usable views.
    """
    if model not in ("auto", "full", "simple"):
        raise CalibrationError(f"model must be auto, full or simple, got {model!r}")
    if principal_point not in ("auto", "free", "centre"):
        raise CalibrationError(f"principal_point must be auto, free or centre, "
                               f"got {principal_point!r}")
    views = (select_views(board, detections, max_views=max_views, drop_blurred=drop_blurred)
             if select else list(detections))
    if len(views) < MIN_VIEWS:
        raise CalibrationError(
            f"{name}: too few views: the board was found in {len(detections)} frames and "
            f"{len(views)} are usable; at least {MIN_VIEWS} (better 15+) are needed: show the "
            f"board at different distances, angles and corners of the frame")
    size = views[0].image_size
    fix_pp = principal_point == "centre" or (principal_point == "auto" and len(views) < FEW_VIEWS)
    if fix_pp and principal_point == "auto":
        log.info("%s: only %d views: principal point fixed at the image centre (few views "
                 "constrain it weakly; --principal-point free estimates it)", name, len(views))
    cover = coverage_fraction(views, size)
    simple = model == "simple" or (model == "auto" and cover < LOW_COVERAGE)
    if simple and model == "auto":
        log.info("%s: corners cover only %.0f%% of the frame: fitting fx = fy, k1, k2 only "
                 "(show the board near the edges and corners for a full model)", name,
                 100 * cover)
    views, (rms, K, dist, errs), dropped = _fit_dropping_outliers(board, views, fix_pp, simple)
    for nm, e in dropped:
        log.info("%s: dropped outlier view %s (%.2f px)", name, nm, e)
    cam = Camera(name, size, K, dist)
    return IntrinsicsResult(cam, rms, [v.name for v in views], errs, dropped, len(detections),
                            fix_pp, coverage_fraction(views, size), views)


def _fit_dropping_outliers(board: Board, views: list[Detection], fix_pp: bool, simple: bool):
    """Fit, drop views over 2.5 x the median error (at most 3 rounds), refit."""
    size = views[0].image_size
    fit = _fit(board, views, size, fix_pp, simple)
    dropped: list[tuple[str, float]] = []
    for _ in range(3):
        errs = fit[3]
        limit = max(2.5 * float(np.median(errs)), 0.3)
        bad = [i for i, e in enumerate(errs) if e > limit]
        if not bad or len(views) - len(bad) < MIN_VIEWS:
            break
        dropped += [(views[i].name, float(errs[i])) for i in bad]
        views = [v for i, v in enumerate(views) if i not in bad]
        fit = _fit(board, views, size, fix_pp, simple)
    return views, fit, dropped


def coverage_fraction(views: list[Detection], size: tuple[int, int]) -> float:
    """Fraction of the 8x8 cells over the frame that hold at least one corner."""
    if not views:
        return 0.0
    pts = np.concatenate([v.corners_px for v in views])
    cells = np.floor(pts / np.array(size, float) * COVERAGE_GRID).astype(int)
    cells = np.clip(cells, 0, COVERAGE_GRID - 1)
    return len({(int(a), int(b)) for a, b in cells}) / COVERAGE_GRID**2


def check_rms(rms_px: float, what: str, *, max_rms_px: float = MAX_RMS_PX,
              accept: bool = False) -> None:
    """Refuse (`CalibrationError`) an RMS above ``max_rms_px`` unless ``accept``."""
    if rms_px <= max_rms_px:
        return
    if not accept:
        raise CalibrationError(
            f"{what}: reprojection RMS {rms_px:.2f} px is above {max_rms_px:g} px: not saved "
            f"(blurred or moving views, wrong board size, or a zoom/focus change); pass "
            f"--accept to save it anyway")
    log.warning("!!! %s: reprojection RMS %.2f px is above %g px; saved only because of "
                "--accept: 3-D from it will be inaccurate !!!", what, rms_px, max_rms_px)


def coverage_image(result: IntrinsicsResult,
                   background: npt.NDArray[np.uint8] | None = None) -> npt.NDArray[np.uint8]:
    """A picture of where corners were seen, shape (H, W, 3) BGR.

    Kept views' corners are drawn per view in colour (board outline joined), on a dimmed
    ``background`` frame if given; empty cells of the 8x8 grid are hatched red, and the
    caption gives RMS and coverage.
    """
    w, h = result.camera.size
    if background is not None and background.shape[:2] == (h, w):
        canvas = (0.35 * (background if background.ndim == 3 else
                          cv2.cvtColor(background, cv2.COLOR_GRAY2BGR))).astype(np.uint8)
    else:
        canvas = np.full((h, w, 3), 30, np.uint8)
    cell = np.array([w, h], float) / COVERAGE_GRID
    seen = np.zeros((COVERAGE_GRID, COVERAGE_GRID), bool)
    for v in result.views:
        c = np.clip(np.floor(v.corners_px / cell).astype(int), 0, COVERAGE_GRID - 1)
        seen[c[:, 1], c[:, 0]] = True
    for r in range(COVERAGE_GRID):
        for q in range(COVERAGE_GRID):
            p0 = (int(q * cell[0]), int(r * cell[1]))
            p1 = (int((q + 1) * cell[0]) - 1, int((r + 1) * cell[1]) - 1)
            if not seen[r, q]:
                overlay = canvas.copy()
                cv2.rectangle(overlay, p0, p1, (0, 0, 160), -1)
                canvas[:] = cv2.addWeighted(overlay, 0.35, canvas, 0.65, 0)
            cv2.rectangle(canvas, p0, p1, (90, 90, 90), 1)
    radius = max(2, round(min(w, h) / 250))
    for k, v in enumerate(result.views):
        hue = int(180 * k / max(len(result.views), 1))
        colour = cv2.cvtColor(np.uint8([[[hue, 220, 255]]]), cv2.COLOR_HSV2BGR)[0, 0].tolist()
        for x, y in v.corners_px:
            cv2.circle(canvas, (round(x), round(y)), radius, colour, -1, cv2.LINE_AA)
    scale = max(w / 1400, 0.45)
    text = (f"{result.camera.name}: {len(result.views)} views, RMS {result.rms_px:.2f} px, "
            f"coverage {100 * result.coverage:.0f}% (red: no corner seen)")
    cv2.putText(canvas, text, (10, round(30 * scale) + 5), cv2.FONT_HERSHEY_SIMPLEX, scale,
                (255, 255, 255), max(1, round(2 * scale)), cv2.LINE_AA)
    return canvas


class LiveViewSelector:
    """Takes views from a live stream when the board is still and new.

    ``offer(det)`` returns True when ``det`` is taken: the board moved less than ``still_px``
    (mean corner shift) over the last ``still_frames`` frames and differs by more than
    ``new_fraction`` of the image diagonal from every view taken so far.
    """

    def __init__(self, *, still_px: float = 2.0, still_frames: int = 3,
                 new_fraction: float = 0.05) -> None:
        self.still_px = still_px
        self.still_frames = still_frames
        self.new_fraction = new_fraction
        self.taken: list[Detection] = []
        self._recent: list[Detection] = []

    def offer(self, det: Detection | None) -> bool:
        if det is None:
            self._recent.clear()
            return False
        self._recent = [*self._recent[-(self.still_frames - 1):], det]
        if len(self._recent) < self.still_frames:
            return False
        if any(_shift_px(a, b) > self.still_px
               for a, b in zip(self._recent, self._recent[1:], strict=False)):
            return False
        diag = float(np.hypot(*det.image_size))
        if any(_shift_px(det, t) < self.new_fraction * diag for t in self.taken):
            return False
        self.taken.append(det)
        self._recent.clear()
        return True
