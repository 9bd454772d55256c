"""The damping loop on a problem with a known minimum, and where it gives up."""

from __future__ import annotations

import numpy as np

from iaso.least_squares import levenberg_marquardt


def _rosenbrock(x):
    """Residuals (2,) and Jacobian (2, 2) of Rosenbrock's valley: minimum 0 at (1, 1)."""
    r = np.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]])
    J = np.array([[-20.0 * x[0], 10.0], [-1.0, 0.0]])
    return r, J


def _evaluate(x):
    r, J = _rosenbrock(x)
    return float(r @ r), (J.T @ J, J.T @ r)


def _propose(x, normal, lam):
    H, g = normal
    return x + np.linalg.solve(H + lam * np.diag(np.diag(H)), -g)


def test_finds_the_bottom_of_rosenbrocks_valley():
    got = levenberg_marquardt(_evaluate, _propose, np.array([-1.2, 1.0]), max_iter=200,
                              rtol=1e-15)
    np.testing.assert_allclose(got.x, [1.0, 1.0], atol=1e-8)
    assert got.cost < 1e-16 and got.iterations < 200


def test_a_cost_that_cannot_go_down_stops_at_the_start_once_damping_hits_its_ceiling():
    calls = []

    def uphill(x, state, lam):
        calls.append(lam)
        return x + 1.0  # always worse for the cost x^2 from 0

    got = levenberg_marquardt(lambda x: (float(x * x), None), uphill, 0.0, max_iter=1000,
                              rtol=0.0, lam=1.0, lam_up=10.0, lam_max=1e3)
    assert got.x == 0.0 and got.iterations == 4 and calls == [1.0, 10.0, 100.0, 1000.0]


def test_steps_are_counted_accepted_or_not():
    got = levenberg_marquardt(_evaluate, _propose, np.array([-1.2, 1.0]), max_iter=3,
                              rtol=0.0)
    assert got.iterations == 3 and got.cost < _evaluate(np.array([-1.2, 1.0]))[0]
