"""Levenberg-Marquardt damping, once, for the robust solvers that build their own steps.

The bundle adjustments and the take refinement each know how to form and solve their
normal equations fastest (dense, sparse LU on a banded matrix, Schur complement of the
points); what they share is the damping loop: propose a step with damping ``lam``, keep it
if the cost went down (then trust the model more, ``lam / lam_down``), otherwise damp harder
(``lam * lam_up``) and try again from the same point (Nocedal & Wright, *Numerical
Optimization*, 2nd ed., section 10.3; Triggs et al., *Bundle adjustment: a modern
synthesis*, 2000, section 6 for the robust reweighting the callers do).

``scipy.optimize.least_squares`` does the same with a trust region, but its steps either go
through LSMR (slow to converge on these problems) or a dense SVD (a few hundred to tens of
thousands of parameters): `benchmarks/bench_least_squares.py` measures both against this.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np
import numpy.typing as npt
from scipy.sparse import diags, spmatrix
from scipy.sparse.linalg import splu

X = TypeVar("X")
S = TypeVar("S")


@dataclass(frozen=True)
class Solution(Generic[X, S]):
    """Where the loop stopped: ``x``, the caller's ``state`` there, its ``cost`` and the
    number of steps tried (accepted or not)."""

    x: X
    state: S
    cost: float
    iterations: int


def levenberg_marquardt(
    evaluate: Callable[[X], tuple[float, S]],
    propose: Callable[[X, S, float], X],
    x0: X, *, max_iter: int, rtol: float, lam: float = 1e-3, lam_up: float = 4.0,
    lam_down: float = 3.0, lam_min: float = 1e-9, lam_max: float = 1e8,
) -> Solution[X, S]:
    """Minimise a cost from ``x0`` by damped steps.

    Parameters
    ----------
    evaluate : x -> (cost, state)
        The cost at ``x`` and whatever ``propose`` needs there (residuals, Jacobian); the
        state may cache the normal equations, since rejected steps propose again from it.
    propose : (x, state, lam) -> x_trial
        The damped Gauss-Newton step's destination.
    max_iter : int
        Steps tried, accepted or rejected.
    rtol : float
        Stop when an accepted step lowers the cost by no more than ``rtol * cost``.
    lam, lam_up, lam_down, lam_min, lam_max : float
        Initial damping, its factors after a rejected and an accepted step, its floor, and
        the ceiling at which the loop gives up (the cost cannot be lowered from ``x``).
    """
    x = x0
    cost, state = evaluate(x)
    it = 0
    while it < max_iter:
        it += 1
        trial = propose(x, state, lam)
        new_cost, new_state = evaluate(trial)
        if new_cost < cost:
            converged = cost - new_cost <= rtol * cost
            x, cost, state = trial, new_cost, new_state
            lam = max(lam / lam_down, lam_min)
            if converged:
                break
        else:
            lam *= lam_up
            if lam > lam_max:
                break
    return Solution(x, state, cost, it)


def soft_l1_cost(r: npt.NDArray[np.float64], scale: float) -> float:
    """``scale^2 * sum(sqrt(1 + (r / scale)^2) - 1)``: quadratic for small residuals,
    linear beyond ``scale`` (scipy's ``soft_l1`` loss)."""
    return float(scale ** 2 * np.sum(np.sqrt(1.0 + (r / scale) ** 2) - 1.0))


def minimise_soft_l1(
    fun_jac: Callable[[npt.NDArray[np.float64]],
                      tuple[npt.NDArray[np.float64], spmatrix]],
    z0: npt.NDArray[np.float64], scale: float, max_iter: int, rtol: float = 1e-4,
) -> npt.NDArray[np.float64]:
    """Minimise the soft-L1 cost of ``fun_jac(z) -> (r, sparse J)`` from ``z0``.

    Iteratively reweighted Gauss-Newton (weights ``1 / sqrt(1 + (r / scale)^2)``, the
    soft-L1 influence) with `levenberg_marquardt` damping; each step is one sparse direct
    solve of the normal equations (banded where residuals tie neighbouring frames only),
    which converges in far fewer iterations than an iterative (LSMR) trust-region step.
    Used by the take refinement (`triangulation.refine`) and the single-camera skeleton
    fit (`monocular.skeleton_fit`).
    """
    def evaluate(z):
        r, J = fun_jac(z)
        w = 1.0 / np.sqrt(1.0 + (r / scale) ** 2)
        JtW = J.T.multiply(w[None, :]).tocsr()
        return soft_l1_cost(r, scale), ((JtW @ J).tocsc(), JtW @ r)

    def propose(z, normal, lam):
        A, g = normal
        # symmetric mode with a minimum-degree ordering of A + A^T: ~10x faster than the
        # default column ordering on these arrow-banded normal equations
        step = splu((A + diags(lam * (A.diagonal() + 1e-12))).tocsc(),
                    permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True}).solve(-g)
        return z + step

    return levenberg_marquardt(evaluate, propose, z0, max_iter=max_iter, rtol=rtol,
                               lam_min=1e-7, lam_max=np.inf).x
