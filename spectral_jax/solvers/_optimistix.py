"""Multi-start BFGS (``optimistix.BFGS``, and ``optimistix.LBFGS``) on the box through a
smooth reparameterisation.

Bounds: θ = lo + (hi − lo) · sigmoid(u); BFGS runs unconstrained in u, so every iterate is
strictly inside the box (a bound is only approached as u → ±∞). Starts are mapped by the
inverse (logit), clipped to 1e-6 of the range inside the box.

Objective on the host (default): the compiled loop holds optimistix's own algebra (a
few (d, d) matrices) and calls the objective through a host callback to the objective's
compiled value-and-gradient program — the program ``scipy-lbfgsb`` and the final
re-evaluation run anyway — so a first tune compiles that one program plus a small loop,
the two at once (a loop with the objective compiled in takes longer to trace and compile
than the value-and-gradient program and the small loop together). Starts run
one after another through the same compiled loop, each to its own stop. ``inline=True``
compiles the objective into the loop instead and runs all starts in one program
(``jax.vmap`` over starts; a finished start is frozen while others continue): no host
round trip per step, for accelerators. The iterates are the same to rounding
(tests/test_bfgs_path.py).

Stop rule (per start): optimistix's Cauchy test on accepted steps — stop when both
|Δu| ≤ atol + rtol·|u| (max norm) and |Δf| ≤ atol + rtol·|f| — or after ``max_steps`` steps.

Counting: each optimistix BFGS step evaluates the objective once (``jax.linearize`` at the
trial point) and, if the Armijo line search accepts the point, its gradient (the transpose
of that linearisation). So ``evaluations = Σ num_steps`` and
``gradient_evaluations = Σ num_accepted_steps`` over the starts. (The host objective
returns the gradient with every value, and under ``vmap`` the accept/reject branch becomes a
select: the hardware computes the gradient on every step; the counts are the algorithm's.)

Path: the iteration is optimistix's own (``init``, then ``step`` while not ``terminate`` and
below ``max_steps``), written out as a ``lax.while_loop`` so that each start's accepted
iterates are recorded in a (max_steps + 1, d) buffer of the same run: the path costs no
extra program.
"""

from __future__ import annotations

import contextvars
import functools
import itertools
import time
from concurrent.futures import ThreadPoolExecutor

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


#: Objectives whose value-and-gradient a compiled solver loop is running now (the host
#: callback looks its objective up by the id passed into the loop), and their ids.
_ACTIVE: dict[int, Objective] = {}
_IDS = itertools.count()


def _host_value_and_grad(theta: np.ndarray, oid: np.ndarray):
    """Host callback: the objective and its θ-gradient from the objective's own compiled
    value-and-gradient program (the one scipy-lbfgsb and the final re-evaluation run)."""
    (v, _), g = _ACTIVE[int(oid)]._vg(theta)
    return np.asarray(v, theta.dtype), np.asarray(g, theta.dtype)


def _host_vg(theta, oid):
    shapes = (
        jax.ShapeDtypeStruct((), theta.dtype),
        jax.ShapeDtypeStruct(theta.shape, theta.dtype),
    )
    return jax.pure_callback(_host_value_and_grad, shapes, theta, oid, vmap_method="sequential")


@jax.custom_jvp
def _host_objective(theta, oid):
    """The objective at θ, evaluated on the host by the shared program; differentiable
    (its JVP is the gradient that program returns), so optimistix's linearise works."""
    return _host_vg(theta, oid)[0]


@_host_objective.defjvp
def _host_objective_jvp(primals, tangents):
    theta, oid = primals
    v, g = _host_vg(theta, oid)
    return v, jnp.dot(g, tangents[0])


@functools.cache
def _programs(static, max_steps: int, rtol: float, atol: float, name: str, inline: bool):
    """The compiled run of one start (``inline``: of all starts, vmapped, with the
    objective compiled in, for the objective's ``static`` key; else ``static`` is None) and
    stop rule."""
    solver = MINIMISERS[name](rtol=rtol, atol=atol)

    def fn(u, data):
        theta = to_theta(u, data)
        if inline:
            return objective_value(static, theta, data)
        return _host_objective(theta, data["oid"])

    def fn_aux(u, data):
        return fn(u, data), None

    def one(u0, data):
        # optimistix's own iteration (init, then step while not terminate and below
        # max_steps), written out so that the accepted iterates are recorded in the same
        # compiled run: no replay program for the path.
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
            before = eqx.combine(dyn, static_state)
            y, state, _ = solver.step(fn_aux, y, data, {}, before, _TAGS)
            # a new path point per accepted step that moved (optimistix accepts its start
            # first; under vmap a rejected step can move y by rounding)
            theta = to_theta(y, data)
            moved = jnp.any(theta != path[n_path - 1])
            new = moved & (state.num_accepted_steps > before.num_accepted_steps)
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

    return jax.jit(jax.vmap(one, in_axes=(0, None)) if inline else one)


def _minimise(
    name: str,
    objective: Objective,
    starts: np.ndarray,
    max_steps: int,
    rtol: float,
    atol: float,
    record_path: bool,
    inline: bool,
) -> TuneResult:
    # a host-objective loop does not depend on the objective: one program per stop rule and
    # dimension serves every objective (its shapes key the executable)
    static = objective.static if inline else None
    key = (static, int(max_steps), float(rtol), float(atol), name, bool(inline))
    run = _programs(*key)
    u0 = np.stack([to_u(objective, s) for s in starts])
    if inline:
        data = objective.data
        exe, compile_s = compiled((name, key), run, jnp.asarray(u0), data)
    else:
        # the loop holds optimistix's algebra only; each step calls the objective's shared
        # value-and-gradient program. The two are independent, so they compile at once (the
        # loop in a helper thread: XLA compiles without the GIL); this run's compile time
        # is the wall time of both
        data = {k: objective.data[k] for k in ("lower", "upper")}
        data["oid"] = np.asarray(next(_IDS) % 2**31, np.int32)
        t0, u_first = time.perf_counter(), jnp.asarray(u0[0])
        with ThreadPoolExecutor(1, "spectral-jax-loop") as pool:
            loop = pool.submit(
                contextvars.copy_context().run, compiled, (name, key), run, u_first, data
            )
            vg_s = objective.compile_value_and_grad()
            exe, loop_s = loop.result()
        compile_s = time.perf_counter() - t0 if vg_s or loop_s else 0.0
    t0 = time.perf_counter()
    if inline:
        out = [np.asarray(x) for x in jax.block_until_ready(exe(jnp.asarray(u0), data))]
    else:
        _ACTIVE[int(data["oid"])] = objective
        try:
            runs = [[np.asarray(x) for x in exe(jnp.asarray(u), data)] for u in u0]
        finally:
            _ACTIVE.pop(int(data["oid"]), None)
        out = [np.stack(xs) for xs in zip(*runs, strict=True)]
    wall_s = time.perf_counter() - t0
    u, f, steps, accepted, ok, paths, n_path = out
    lo, hi = objective.lower, objective.upper
    # to_theta on the host (no eager program); a start that ran far towards a bound has
    # u ≪ 0, where exp(−u) overflows to inf and the fraction is exactly 0 (θ = lo): the
    # right limit, so numpy's overflow warning is silenced, not the value changed
    with np.errstate(over="ignore"):
        thetas = lo + (hi - lo) / (1.0 + np.exp(-u))
    result, best = finish_starts(
        objective, name, starts, thetas, f, steps, accepted, ok, wall_s, compile_s
    )
    if record_path:
        result.path = paths[best, : int(n_path[best])].tolist()
    return result


def _solver(name: str, doc: str):
    """The public solver function of ``name`` (a :data:`MINIMISERS` key): explicit options,
    so a misspelt one is a TypeError."""

    def solve(
        objective: Objective,
        starts: np.ndarray,
        max_steps: int = 200,
        rtol: float = 1e-6,
        atol: float = 1e-8,
        record_path: bool = True,
        inline: bool = False,
    ) -> TuneResult:
        return _minimise(name, objective, starts, max_steps, rtol, atol, record_path, inline)

    solve.__name__ = solve.__qualname__ = name.replace("-", "_")
    solve.__doc__ = doc
    return solve


optimistix_bfgs = _solver(
    "optimistix-bfgs",
    """Multi-start BFGS (``optimistix.BFGS``) from ``starts`` (S, d); see the module
    docstring.""",
)
optimistix_lbfgs = _solver(
    "optimistix-lbfgs",
    """Multi-start limited-memory BFGS (``optimistix.LBFGS``, history 10) from ``starts``:
    the same reparameterisation, stop rule, counting and in-run path as
    :func:`optimistix_bfgs`.""",
)
