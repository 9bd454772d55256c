"""Joint angles from cam01+cam02 against all four cameras on the pose2sim demo.

The take is triangulated with the rig refined on its own landmarks (`calibration.refine`),
measured honestly as `scripts/evaluate_triangulation.py` does: the first half of the frames
with the rig refined on the second half and the other way round, both camera sets processed
offline (`triangulation.offline.process_offline`) over the whole take. The angles of
`kinematics.angles` are computed from each, and for every angle the script prints the RMSE
(degrees) of the pair against the four cameras over the frames where both are defined,
with the largest difference and the four-camera range of motion for scale, then the
issue's target: RMSE <= 3 deg for hip and knee flexion, <= 4 deg for the others. Then,
for each group of landmarks, the RMSE with that group taken from the four cameras in the
pair (and the pair's mean distance from them): what each group's difference costs.

Run: ``GLOG_minloglevel=2 .venv/bin/python scripts/evaluate_angles.py [--pose-model heavy]
[--cache /tmp/iaso_demo_kp_heavy.npz]`` (default heavy, as the triangulation evaluation of
the issue's targets; ``make models`` installs it).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from calibration.importers import qualisys  # noqa: E402
from capture.pose_models import MODELS  # noqa: E402
from iaso.skeleton import Landmark  # noqa: E402
from kinematics.angles import ANGLE_NAMES, joint_angles  # noqa: E402
from scripts.evaluate_triangulation import demo_keypoints  # noqa: E402
from tests.triangulation.demo_take import FIRST, FPS, SECOND  # noqa: E402

#: The issue's targets: hip and knee flexion within 3 degrees, every other angle within 4.
STRICT = {f"{s}_{j}_flexion_deg" for s in ("left", "right") for j in ("hip", "knee")}


def target_deg(name: str) -> float:
    return 3.0 if name in STRICT else 4.0


#: Landmark groups whose cost to the angles `explain` prints.
GROUPS = {
    "hips": (Landmark.LEFT_HIP, Landmark.RIGHT_HIP),
    "shoulders": (Landmark.LEFT_SHOULDER, Landmark.RIGHT_SHOULDER),
    "knees": (Landmark.LEFT_KNEE, Landmark.RIGHT_KNEE),
    "ankles and feet": tuple(lm for lm in Landmark if lm.name.endswith(
        ("ANKLE", "HEEL", "FOOT_INDEX"))),
    "elbows and wrists": tuple(lm for lm in Landmark if lm.name.endswith(("ELBOW", "WRIST"))),
}


def cross_validated_points(rig, kp, wl, halves=None) -> tuple[np.ndarray, np.ndarray]:
    """Processed points (F, 33, 3) of all four cameras and of cam01+cam02, each half of
    the take from the rig refined on the other half (``halves``: `refined_halves`)."""
    sets = cross_validated_sets(rig, kp, wl, {"four": (tuple(range(len(rig))), None),
                                              "two": ((0, 1), None)}, halves)
    return sets["four"], sets["two"]


def refined_halves(rig, kp) -> list[tuple[object, slice]]:
    """(the rig refined on one half of the take, the other half's frames), for both halves."""
    from calibration.refine import refine_rig

    return [(refine_rig(rig, kp[:, refined_on]).rig, measured)
            for refined_on, measured in ((SECOND, FIRST), (FIRST, SECOND))]


def cross_validated_sets(rig, kp, wl, variants, halves=None) -> dict[str, np.ndarray]:
    """`cross_validated_points` for other camera sets and settings: {name: points (F, 33,
    3)} for each ``name: (camera indices, OfflineSettings or None)`` of ``variants``, each
    half of the take from the rig refined on the other half (``halves``, by default
    `refined_halves`)."""
    from triangulation.offline import process_offline

    out = {name: np.full((kp.shape[1], len(Landmark), 3), np.nan) for name in variants}
    for refined, measured in halves or refined_halves(rig, kp):
        for name, (cams, settings) in variants.items():
            cams = list(cams)
            out[name][measured] = process_offline(refined.subset(cams), kp[cams], wl[cams],
                                                  FPS, settings).points[measured]
    return out


#: The angles the reference's resolution is printed for: the issue's 3-degree ones and the
#: trunk flexion they are measured against.
RESOLVED = ("left_hip_flexion_deg", "right_hip_flexion_deg", "left_knee_flexion_deg",
            "right_knee_flexion_deg", "trunk_flexion_deg")


def reference_variants(n_cams: int) -> dict[str, tuple[tuple[int, ...], object]]:
    """The four cameras with one left out, and with the robust triangulation's view gate
    (`RobustSettings.max_reprojection_px`, 10 px shipped) halved and doubled."""
    from triangulation.offline import OfflineSettings
    from triangulation.robust import RobustSettings

    every = tuple(range(n_cams))
    out: dict[str, tuple[tuple[int, ...], object]] = {
        f"without cam{c + 1:02d}": (tuple(i for i in every if i != c), None)
        for c in every}
    for gate in (5.0, 20.0):
        out[f"view gate {gate:.0f} px"] = (every, OfflineSettings(
            robust=RobustSettings(max_reprojection_px=gate)))
    return out


def resolution(rig, kp, wl, four_pts: np.ndarray, two_pts: np.ndarray,
               halves=None) -> dict[str, float]:
    """Print how far the four-camera reference itself moves when one of its cameras is left
    out, or its view gate is changed (RMSE against the shipped reference, degrees), and
    which views its hips and knees rest on; return the largest such move per angle of
    `RESOLVED`. A pair cannot be scored against the reference more finely than that."""
    up = rig.up_axis
    four = joint_angles(four_pts, up)
    cols = [ANGLE_NAMES.index(n) for n in RESOLVED]
    print("\n== how well the reference itself is known: RMSE (deg) of the four-camera result "
          "changed one way, against the shipped one")
    print(f"{'':22s}" + " ".join(f"{n.removesuffix('_flexion_deg'):>10s}" for n in RESOLVED))
    print(f"{'cam01+cam02 (scored)':22s}" + " ".join(
        f"{v:10.1f}" for v in _rmse(joint_angles(two_pts, up), four)[cols]))
    worst = np.zeros(len(RESOLVED))
    halves = halves or refined_halves(rig, kp)
    for name, pts in cross_validated_sets(rig, kp, wl, reference_variants(len(rig)),
                                          halves).items():
        r = _rmse(joint_angles(pts, up), four)[cols]
        worst = np.maximum(worst, r)
        print(f"{name:22s}" + " ".join(f"{v:10.1f}" for v in r))
    print(f"{'largest move':22s}" + " ".join(f"{v:10.1f}" for v in worst))
    _views_used(rig, kp, wl, halves)
    return dict(zip(RESOLVED, worst.tolist(), strict=True))


def _views_used(rig, kp, wl, halves) -> None:
    """Print, for the hips and knees, the share of frames in which each camera's view is
    one of those the four-camera triangulation kept (``halves``: `refined_halves`)."""
    from triangulation.robust import triangulate_robust

    used = np.zeros((len(rig), kp.shape[1], len(Landmark)), dtype=bool)
    for refined, measured in halves:
        used[:, measured] = triangulate_robust(refined, kp, wl).used[:, measured]
    print("share of frames each camera's view is kept in the four-camera triangulation:")
    for lm in (*GROUPS["hips"], *GROUPS["knees"]):
        print(f"  {lm.name.lower():12s}" + "  ".join(
            f"{name} {100 * used[c, :, lm].mean():3.0f} %"
            for c, name in enumerate(rig.names)))


def _rmse(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per column RMSE (K,) over the rows where both are defined."""
    d = a - b
    with np.errstate(invalid="ignore"):
        return np.sqrt(np.nanmean(d ** 2, axis=0))


def explain(four_pts: np.ndarray, two_pts: np.ndarray, up_axis: str) -> None:
    """Print what each landmark group costs: the pair's RMSE with that group's landmarks
    taken from the four cameras instead, and the pair's mean offset of those landmarks."""
    four = joint_angles(four_pts, up_axis)
    print("\n== where the difference comes from: RMSE (deg) with one group of the pair's "
          "landmarks replaced by the four cameras'")
    cols = [n.removesuffix("_deg").replace("_flexion", "_flex").replace("_abduction", "_abd")
            .replace("dorsiflexion", "dorsi").replace("shoulder", "sho") for n in ANGLE_NAMES]
    print(f"{'':22s}" + " ".join(f"{c[:9]:>9s}" for c in cols))
    print(f"{'none (the pair)':22s}" + " ".join(
        f"{v:9.1f}" for v in _rmse(joint_angles(two_pts, up_axis), four)))
    for name, lms in GROUPS.items():
        mixed = two_pts.copy()
        mixed[:, list(lms)] = four_pts[:, list(lms)]
        off = np.nanmean(np.linalg.norm((two_pts - four_pts)[:, list(lms)], axis=-1))
        print(f"{name + f' ({100 * off:.1f} cm)':22s}" + " ".join(
            f"{v:9.1f}" for v in _rmse(joint_angles(mixed, up_axis), four)))


def report(four: np.ndarray, two: np.ndarray) -> bool:
    """Print the table; True when every angle meets its target."""
    print(f"{'angle':32s} {'frames':>6s} {'RMSE':>6s} {'max':>6s} {'range (4 cams)':>15s}"
          f"  target")
    ok_all = True
    for k, name in enumerate(ANGLE_NAMES):
        both = np.isfinite(four[:, k]) & np.isfinite(two[:, k])
        d = two[both, k] - four[both, k]
        if not d.size:
            print(f"{name:32s} {0:6d}   n/a")
            ok_all = False
            continue
        rmse = float(np.sqrt(np.mean(d ** 2)))
        ok = rmse <= target_deg(name)
        ok_all &= ok
        lo, hi = np.nanmin(four[:, k]), np.nanmax(four[:, k])
        print(f"{name:32s} {int(both.sum()):6d} {rmse:6.2f} {np.max(np.abs(d)):6.2f} "
              f"{lo:7.1f}..{hi:5.1f}   <= {target_deg(name):.0f}  {'ok' if ok else 'MISSED'}")
    return ok_all


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pose-model", choices=tuple(MODELS), default="heavy")
    parser.add_argument("--cache", type=Path, help="npz cache of the MediaPipe output")
    args = parser.parse_args()
    from capture.samples import fetch_demo

    demo = fetch_demo()
    rig = qualisys.read(demo / "calibration" / "Calib.qca.txt")
    kp, wl = demo_keypoints(demo, args.cache, args.pose_model)
    print(f"pose2sim demo: {kp.shape[1]} frames at 60 fps, {args.pose_model} pose model; "
          f"cam01+cam02 vs all four, each half with the rig refined on the other half")
    halves = refined_halves(rig, kp)
    four_pts, two_pts = cross_validated_points(rig, kp, wl, halves)
    ok = report(joint_angles(four_pts, rig.up_axis), joint_angles(two_pts, rig.up_axis))
    print("all angles within target" if ok else "some angles miss their target")
    explain(four_pts, two_pts, rig.up_axis)
    worst = resolution(rig, kp, wl, four_pts, two_pts, halves)
    coarse = [n for n in STRICT if worst[n] > target_deg(n)]
    print("the reference resolves every 3-degree target" if not coarse else
          "the reference itself moves more than the target for: " + ", ".join(
              f"{n} ({worst[n]:.1f} deg)" for n in sorted(coarse)))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
