"""The take refinement's solver (`iaso.least_squares` damping, sparse direct steps) against
``scipy.optimize.least_squares`` on the same problems: same residuals, same sparse analytic
Jacobian, same soft-L1 loss and scale, trust region with LSMR steps (the only sparse choice
scipy has). Prints the time and the final cost summed over the windows of a synthetic
4-camera take (`bench_triangulation.scene`), and how far apart the refined points end.

Run: ``.venv/bin/python benchmarks/bench_least_squares.py [--frames 300]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from unittest import mock

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.bench_triangulation import ring, scene
from iaso import least_squares as house
from triangulation import refine
from triangulation.offline import OfflineSettings, process_offline

HOUSE = house.minimise_soft_l1


def _costed(minimise, costs: list[float], evaluations: list[int]):
    """``minimise`` that also records each window's final soft-L1 cost and evaluations."""
    def run(fun_jac, z0, scale, max_iter, rtol=1e-4):
        count = [0]

        def counted(z):
            count[0] += 1
            return fun_jac(z)

        z = minimise(counted, z0, scale, max_iter, rtol)
        costs.append(house.soft_l1_cost(fun_jac(z)[0], scale))
        evaluations.append(count[0])
        return z
    return run


def scipy_minimise(fun_jac, z0, scale, max_iter, rtol=1e-4):
    """The same problem through ``least_squares(method="trf", tr_solver="lsmr")``."""
    cache: dict[bytes, tuple] = {}

    def both(z):
        key = z.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = fun_jac(z)
        return cache[key]

    # scipy's soft_l1 is 2 f^2 (sqrt(1 + (r/f)^2) - 1) (twice ours): the same minimiser
    got = least_squares(lambda z: both(z)[0], z0, jac=lambda z: both(z)[1], loss="soft_l1",
                        f_scale=scale, method="trf", tr_solver="lsmr", ftol=rtol,
                        max_nfev=20 * max_iter)
    return got.x


def run(frames: int) -> None:
    rig = ring(4)
    _, kp, world = scene(rig, frames, seed=2)
    print(f"refinement of a {frames}-frame 4-camera take (process_offline, its windows):")
    results = {}
    for name, minimise in (("iaso.least_squares (sparse LU steps)", HOUSE),
                           ("scipy least_squares trf + lsmr", scipy_minimise)):
        costs: list[float] = []
        evaluations: list[int] = []
        with mock.patch.object(refine, "minimise_soft_l1", _costed(minimise, costs, evaluations)):
            t0 = time.perf_counter()
            out = process_offline(rig, kp, world, 60.0, OfflineSettings())
            elapsed = time.perf_counter() - t0
        results[name] = (elapsed, out.points)
        print(f"  {name:38s} {elapsed:7.2f} s, final cost {sum(costs):12.1f} "
              f"over {len(costs)} windows, {sum(evaluations)} evaluations")
    (t_house, p_house), (t_scipy, p_scipy) = results.values()
    gap = np.linalg.norm(p_house - p_scipy, axis=-1)
    print(f"  scipy / house time: {t_scipy / t_house:.1f}x; points apart: median "
          f"{1000 * np.nanmedian(gap):.2f} mm, max {1000 * np.nanmax(gap):.2f} mm")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    run(parser.parse_args().frames)


if __name__ == "__main__":
    main()
