"""Multi-start BFGS (``optimistix.BFGS``, and ``optimistix.LBFGS``) on the box through a
smooth reparameterisation.

Bounds: θ = lo + (hi − lo) · sigmoid(u); BFGS runs unconstrained in u, so every iterate is
strictly inside the box (a bound is only approached as u → ±∞). Starts are mapped by the
inverse (logit), clipped to 1e-6 of the range inside the box.

Multi-start: ``jax.vmap`` over ``optimistix.minimise`` (works with optimistix 0.1.0); all
starts run in one compiled program and a finished start is frozen while others continue.
The program is compiled once per (objective static key, stop rule, shapes) and reused.

Stop rule (per start): optimistix's Cauchy test on accepted steps — stop when both
|Δu| ≤ atol + rtol·|u| (max norm) and |Δf| ≤ atol + rtol·|f| — or after ``max_steps`` steps.

Counting: each optimistix BFGS step evaluates the objective once (``jax.linearize`` at the
trial point) and, if the Armijo line search accepts the point, its gradient (the transpose
of that linearisation). So ``evaluations = Σ num_steps`` and
``gradient_evaluations = Σ num_accepted_steps`` over the starts. (Under ``vmap`` the
accept/reject branch becomes a select, so the hardware computes the gradient on every step;
the counts are the algorithm's, not the hardware's.)

Path: the iteration is optimistix's own (``init``, then ``step`` while not ``terminate`` and
below ``max_steps``), written out as a ``lax.while_loop`` so that each start's accepted
iterates are recorded in a (max_steps + 1, d) buffer of the same batched run: the path costs
no extra program (:func:`replay_path` replays one start step by step, for checks).
"""

from __future__ import annotations

import functools
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from ._objective import Objective, objective_value
from ._result import TuneResult, compiled, finish_starts

_EPS = 1e-6
_TAGS: frozenset = frozenset()


def to_theta(u, data):
    """u (unconstrained) → θ inside the box ``data["lower"], data["upper"]``."""
    lo, hi = (jnp.broadcast_to(data[k], jnp.shape(u)) for k in ("lower", "upper"))
    return lo + (hi - lo) * jax.nn.sigmoid(u)


def to_u(objective: Objective, theta) -> np.ndarray:
    """θ → u (logit of the box fraction, clipped 1e-6 inside)."""
    z = (np.asarray(theta, float) - objective.lower) / (objective.upper - objective.lower)
    z = np.clip(z, _EPS, 1 - _EPS)
    return np.log(z) - np.log1p(-z)


#: solver name → optimistix minimiser class (both quasi-Newton: one state layout).
MINIMISERS = {"optimistix-bfgs": optx.BFGS, "optimistix-lbfgs": optx.LBFGS}


@functools.cache
def _programs(static, max_steps: int, rtol: float, atol: float, name="optimistix-bfgs"):
    """(batched run, replay init, replay step, replay terminate) for one static key."""
    solver = MINIMISERS[name](rtol=rtol, atol=atol)

    def fn(u, data):
        return objective_value(static, to_theta(u, data), data)

    def fn_aux(u, data):
        return fn(u, data), None

    def one(u0, data):
        # optimistix's own iteration (init, then step while not terminate and below
        # max_steps), written out so that the accepted iterates are recorded in the same
        # compiled, batched run: no replay program for the path.
        f_struct = jax.ShapeDtypeStruct((), u0.dtype)
        state0 = solver.init(fn_aux, u0, data, {}, f_struct, None, _TAGS)
        dyn0, static_state = eqx.partition(state0, eqx.is_array)
        path0 = jnp.full((max_steps + 1, u0.shape[0]), jnp.nan, u0.dtype)
        path0 = path0.at[0].set(to_theta(u0, data))

        def terminate(y, dyn):
            return solver.terminate(fn_aux, y, data, {}, eqx.combine(dyn, static_state), _TAGS)

        def cond(carry):
            y, dyn, k, _, _ = carry
            done, _ = terminate(y, dyn)
            return jnp.logical_not(done) & (k < max_steps)

        def body(carry):
            y, dyn, k, n_path, path = carry
            y, state, _ = solver.step(fn_aux, y, data, {}, eqx.combine(dyn, static_state), _TAGS)
            theta = to_theta(y, data)
            new = jnp.any(theta != path[n_path - 1])
            path = jnp.where(new, path.at[n_path].set(theta), path)
            dyn = eqx.partition(state, eqx.is_array)[0]
            return y, dyn, k + 1, n_path + new.astype(n_path.dtype), path

        init = (u0, dyn0, jnp.asarray(0), jnp.asarray(1), path0)
        y, dyn, k, n_path, path = jax.lax.while_loop(cond, body, init)
        done, result = terminate(y, dyn)
        state = eqx.combine(dyn, static_state)
        return (
            y,
            state.f_info.f,
            k,
            state.num_accepted_steps,
            done & (result == optx.RESULTS.successful),
            path,
            n_path,
        )

    run = jax.jit(jax.vmap(one, in_axes=(0, None)))
    step = eqx.filter_jit(lambda y, s, data: solver.step(fn_aux, y, data, {}, s, _TAGS))
    term = eqx.filter_jit(lambda y, s, data: solver.terminate(fn_aux, y, data, {}, s, _TAGS))

    def init(u, data):
        f_struct = jax.ShapeDtypeStruct((), u.dtype)
        return solver.init(fn_aux, u, data, {}, f_struct, None, _TAGS)

    return run, init, step, term


def replay_path(
    objective: Objective, u0, max_steps: int, rtol: float, atol: float, name="optimistix-bfgs"
):
    """θ iterates (accepted points, starting at the start) of one start, step by step."""
    _, init, step, term = _programs(objective.static, max_steps, rtol, atol, name)
    data = objective.data
    u = jnp.asarray(u0, float)
    state = init(u, data)
    path = [np.asarray(to_theta(u, data)).tolist()]
    for _ in range(max_steps):
        u, state, _ = step(u, state, data)
        theta = np.asarray(to_theta(u, data)).tolist()
        if theta != path[-1]:
            path.append(theta)
        done, result = term(u, state, data)
        if bool(done) or result != optx.RESULTS.successful:
            break
    return path


def _minimise(
    name: str,
    objective: Objective,
    starts: np.ndarray,
    max_steps: int,
    rtol: float,
    atol: float,
    record_path: bool,
) -> TuneResult:
    key = (objective.static, int(max_steps), float(rtol), float(atol), name)
    run, *_ = _programs(*key)
    u0 = jnp.asarray(np.stack([to_u(objective, s) for s in starts]))
    exe, compile_s = compiled((name, key), run, u0, objective.data)
    t0 = time.perf_counter()
    out = jax.block_until_ready(exe(u0, objective.data))
    wall_s = time.perf_counter() - t0
    u, f, steps, accepted, ok, paths, n_path = (np.asarray(x) for x in out)
    lo, hi = objective.lower, objective.upper
    thetas = lo + (hi - lo) / (1.0 + np.exp(-u))  # to_theta on the host (no eager program)
    result, best = finish_starts(
        objective, name, starts, thetas, f, steps, accepted, ok, wall_s, compile_s
    )
    if record_path:
        result.path = paths[best, : int(n_path[best])].tolist()
    return result


def optimistix_bfgs(
    objective: Objective,
    starts: np.ndarray,
    max_steps: int = 200,
    rtol: float = 1e-6,
    atol: float = 1e-8,
    record_path: bool = True,
) -> TuneResult:
    """Multi-start BFGS (``optimistix.BFGS``) from ``starts`` (S, d); see the module
    docstring."""
    return _minimise("optimistix-bfgs", objective, starts, max_steps, rtol, atol, record_path)


def optimistix_lbfgs(
    objective: Objective,
    starts: np.ndarray,
    max_steps: int = 200,
    rtol: float = 1e-6,
    atol: float = 1e-8,
    record_path: bool = True,
) -> TuneResult:
    """Multi-start limited-memory BFGS (``optimistix.LBFGS``, history 10) from ``starts``:
    the same reparameterisation, stop rule, counting and in-run path as
    :func:`optimistix_bfgs`."""
    return _minimise("optimistix-lbfgs", objective, starts, max_steps, rtol, atol, record_path)
