"""Multi-start L-BFGS-B (``jaxopt.LBFGSB``) with the box as true bounds.

The solver works on the unit box z = (θ − lo) / (hi − lo) ∈ [0, 1]^d so that parameters of
different ranges are equally scaled; iterates are projected into the box by the solver.
Multi-start: ``jax.vmap`` over ``LBFGSB.run`` (one compiled program for all starts, compiled
once per objective static key, stop rule and shapes).

Stop rule (per start): the projected-gradient norm in z falls to ``gtol``, or the line
search fails (``stop_if_linesearch_fails=True``: no further progress), or ``max_steps``
iterations.

Counting: from the solver state — ``evaluations = Σ state.num_fun_eval`` and
``gradient_evaluations = Σ state.num_grad_eval`` over the starts (jaxopt counts the initial
evaluation and every line-search trial; each trial computes value and gradient together).

Path: the best start replayed with ``init_state``/``update`` in a Python loop over a
compiled update (same iteration; not included in the timings).
"""

from __future__ import annotations

import dataclasses
import functools
import time
import warnings
from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from ._objective import Objective, objective_value
from ._result import Solver, TuneResult, compiled, finish_starts


@functools.cache
def _programs(static, max_steps: int, gtol: float):
    """(solver, batched run, replay init, replay update) for one static key."""

    def fun(z, data):
        lo, hi = data["lower"], data["upper"]
        return objective_value(static, lo + (hi - lo) * z, data)

    with warnings.catch_warnings():
        # jaxopt is unmaintained (its own warning says so); it stays behind this one module
        # so it can be swapped (e.g. for optax's L-BFGS with projection) without touching
        # callers. Imported on first use: it imports scipy.optimize and more.
        warnings.simplefilter("ignore", DeprecationWarning)
        import jaxopt

    solver = jaxopt.LBFGSB(
        fun=fun, maxiter=int(max_steps), tol=float(gtol), stop_if_linesearch_fails=True
    )

    def bounds(z):
        return jnp.zeros_like(z), jnp.ones_like(z)

    def one(z, data):
        res = solver.run(z, bounds(z), data)
        s = res.state
        return res.params, s.value, s.num_fun_eval, s.num_grad_eval, s.error <= solver.tol

    run = jax.jit(jax.vmap(one, in_axes=(0, None)))
    init = jax.jit(lambda z, data: solver.init_state(z, bounds(z), data))
    update = jax.jit(lambda z, s, data: solver.update(z, s, bounds(z), data))
    return solver, run, init, update


def replay_path(objective: Objective, z0, max_steps: int, gtol: float) -> list[list[float]]:
    """θ iterates of one start, starting at the start."""
    solver, _, init, update = _programs(objective.static, max_steps, gtol)
    lo, hi, data = objective.lower, objective.upper, objective.data
    z = jnp.asarray(z0)
    state = init(z, data)
    path = [(lo + (hi - lo) * np.asarray(z)).tolist()]
    for _ in range(max_steps):
        if float(state.error) <= solver.tol or bool(state.failed_linesearch):
            break
        z, state = update(z, state, data)
        path.append((lo + (hi - lo) * np.asarray(z)).tolist())
    return path


class JaxoptLBFGSB(Solver):
    """Multi-start L-BFGS-B (``jaxopt.LBFGSB``) with the stop rule ``max_steps``, ``gtol``;
    ``record_path``: replay the best start's iterates. See the module docstring."""

    name: ClassVar[str] = "jaxopt-lbfgsb"
    max_steps: int = 200
    gtol: float = 1e-6
    record_path: bool = True

    def run(self, objective: Objective, starts: np.ndarray) -> TuneResult:
        key = (objective.static, int(self.max_steps), float(self.gtol))
        _, run, *_ = _programs(*key)
        lo, hi = objective.lower, objective.upper
        z0 = jnp.asarray((np.asarray(starts) - lo) / (hi - lo))
        exe, compile_s = compiled((self.name, key), run, z0, objective.data)
        t0 = time.perf_counter()
        out = jax.block_until_ready(exe(z0, objective.data))
        wall_s = time.perf_counter() - t0
        z, f, nf, ng, ok = (np.asarray(x) for x in out)
        thetas = lo + (hi - lo) * z
        result, best = finish_starts(
            objective, self.name, starts, thetas, f, nf, ng, ok, wall_s, compile_s
        )
        if self.record_path:
            path = replay_path(objective, z0[best], *key[1:])
            result = dataclasses.replace(result, path=path)
        return result
