"""Multi-start L-BFGS-B (``scipy.optimize.minimize``, method ``"L-BFGS-B"``) driven from the
host by the objective's own compiled value-and-gradient.

Why host-driven: a whole L-BFGS-B loop compiled by XLA (:mod:`._jaxopt`) compiles far
longer than the solve runs; here the only compiled program is the objective's
value-and-gradient, which every solver shares (it is also what :func:`._result.finish`
re-evaluates the best point with), so this solver adds no compilation at all. The box is
scipy's true bounds, on the unit box z = (θ − lo)/(hi − lo) (parameters of different ranges
equally scaled). Starts run one after another (each evaluation is one call of the compiled
program).

Stop rule (per start): scipy's — the projected gradient's max-norm in z ≤ ``gtol``, or the
relative decrease of f ≤ ``ftol``, or ``max_steps`` iterations.

Counting: ``evaluations = gradient_evaluations = Σ nfev`` over the starts (each evaluation
computes value and gradient together). Path: the accepted iterates of the best start (scipy's
per-iteration callback), starting at the start.
"""

from __future__ import annotations

import time
from typing import ClassVar

import numpy as np

from ._objective import Objective
from ._result import Solver, TuneResult, finish_starts


class ScipyLBFGSB(Solver):
    """Multi-start L-BFGS-B (scipy) with the stop rule ``max_steps``, ``gtol``, ``ftol``;
    ``record_path``: keep the best start's iterates. See the module docstring."""

    name: ClassVar[str] = "scipy-lbfgsb"
    max_steps: int = 200
    gtol: float = 1e-6
    ftol: float = 1e-12
    record_path: bool = True

    def run(self, objective: Objective, starts: np.ndarray) -> TuneResult:
        return _lbfgsb(objective, starts, self)

    def compile(self, objective: Objective) -> float:
        """Compile the objective's shared value-and-gradient program (all this solver
        runs); the seconds it took."""
        return objective.compile_value_and_grad()


def _lbfgsb(objective: Objective, starts: np.ndarray, options: ScipyLBFGSB) -> TuneResult:
    from scipy.optimize import minimize  # on first use: a slow import that most runs skip

    max_steps, gtol, ftol = options.max_steps, options.gtol, options.ftol
    record_path = options.record_path

    lo, hi = objective.lower, objective.upper
    span = hi - lo
    starts = np.atleast_2d(np.asarray(starts, float))
    # compiles (or loads from the persistent cache) the shared program, if not done yet
    compile_s = objective.compile_value_and_grad()

    def fun(z):
        v, g = objective.value_and_grad(lo + span * z)
        return v, g * span

    thetas, values, nfev, converged, paths = [], [], [], [], []
    t0 = time.perf_counter()
    for s in starts:
        z0 = np.clip((s - lo) / span, 0.0, 1.0)
        path = [list(map(float, lo + span * z0))]

        def record(xk, path=path):  # called with the new iterate after each iteration
            path.append(list(map(float, lo + span * np.asarray(xk))))

        res = minimize(
            fun,
            z0,
            jac=True,
            method="L-BFGS-B",
            bounds=[(0.0, 1.0)] * len(z0),
            callback=record if record_path else None,
            options={"maxiter": int(max_steps), "gtol": float(gtol), "ftol": float(ftol)},
        )
        thetas.append(lo + span * res.x)
        values.append(float(res.fun))
        nfev.append(int(res.nfev))
        converged.append(bool(res.success))
        paths.append(path)
    wall_s = time.perf_counter() - t0
    nfev = np.asarray(nfev)
    result, _ = finish_starts(
        objective,
        "scipy-lbfgsb",
        starts,
        np.asarray(thetas),
        np.asarray(values),
        nfev,
        nfev,
        np.asarray(converged),
        wall_s,
        compile_s,
        paths=paths if record_path else None,
    )
    return result
