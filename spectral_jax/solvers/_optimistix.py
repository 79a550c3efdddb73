"""Multi-start BFGS (``optimistix.BFGS``, and ``optimistix.LBFGS``) on the box through a
smooth reparameterisation: :class:`MultiStartBFGS` and :class:`MultiStartLBFGS`.

Bounds: θ = lo + (hi − lo) · sigmoid(u); BFGS runs unconstrained in u, so every iterate is
strictly inside the box (a bound is only approached as u → ±∞). Starts are mapped by the
inverse (logit), clipped to 1e-6 of the range inside the box.

Iteration: optimistix's documented solver interface — ``solver.init``, then
``solver.step`` while not ``solver.terminate`` and below ``max_steps`` — in a
``lax.while_loop``, the loop ``optimistix.minimise`` runs, written out so that each start's
accepted iterates are recorded in a (max_steps + 1, d) buffer of the same run (the path
costs no extra program). Nothing of the solver's state is read: a step was accepted when
it moved ``y`` (``step`` returns the last accepted point), when it is the first (optimistix
accepts its start) or when it ended the run (``terminate`` is only set on an accepted
step). The objective's value is also its auxiliary output, which ``step`` returns for its
input point: the final value is what one more step returns (the value optimistix computed
there, exactly); that step's move is discarded and its evaluation not counted.

Objective on the host (default): the compiled loop holds optimistix's own algebra (a few
(d, d) matrices) and calls the objective through ``jax.pure_callback`` to the objective's
compiled value-and-gradient program — the program ``scipy-lbfgsb`` and the final
re-evaluation run anyway — so a first tune compiles that one program plus a small loop,
the two at once (a loop with the objective compiled in takes longer to trace and compile
than the value-and-gradient program and the small loop together). The callback is a
closure over the objective's static key, and the objective's arrays are its operands: no
registry of objectives, and one loop serves every objective of that key and shapes. Starts
run one after another through the same compiled loop, each to its own stop. ``inline=True``
compiles the objective into the loop instead and runs all starts in one program
(``jax.vmap`` over starts; a finished start is frozen while others continue): no host
round trip per step, for accelerators. The iterates are the same to rounding
(tests/test_bfgs_path.py).

Stop rule (per start): optimistix's Cauchy test on accepted steps — stop when both
|Δu| ≤ atol + rtol·|u| (max norm) and |Δf| ≤ atol + rtol·|f| — or after ``max_steps`` steps.

Counting: each optimistix BFGS step evaluates the objective once (``jax.linearize`` at the
trial point) and, if the Armijo line search accepts the point, its gradient (the transpose
of that linearisation). So ``evaluations = Σ steps`` and ``gradient_evaluations = Σ
accepted steps`` over the starts. (The host objective returns the gradient with every
value, and under ``vmap`` the accept/reject branch becomes a select: the hardware computes
the gradient on every step; the counts are the algorithm's.)
"""

from __future__ import annotations

import contextvars
import functools
import time
from concurrent.futures import ThreadPoolExecutor
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from ._objective import Objective, objective_value, value_and_grad_executable
from ._result import Solver, TuneResult, compiled, finish_starts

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


def host_objective(static):
    """The objective of static key ``static`` as a differentiable function ``f(θ, data)``
    evaluated on the host by its shared compiled value-and-gradient program
    (``jax.pure_callback``; its JVP is the gradient that program returns with the value).
    ``data`` — the objective's arrays — travels as the callback's operands, so the function
    serves every objective of the key."""

    def value_and_grad(theta, data):
        exe = value_and_grad_executable(static, theta, data)
        (v, _), g = exe(theta, data)
        return np.asarray(v, theta.dtype), np.asarray(g, theta.dtype)

    def host_vg(theta, data):
        shapes = (
            jax.ShapeDtypeStruct((), theta.dtype),
            jax.ShapeDtypeStruct(theta.shape, theta.dtype),
        )
        return jax.pure_callback(value_and_grad, shapes, theta, data, vmap_method="sequential")

    @jax.custom_jvp
    def f(theta, data):
        return host_vg(theta, data)[0]

    @f.defjvp
    def f_jvp(primals, tangents):
        theta, data = primals
        v, g = host_vg(theta, data)
        return v, jnp.dot(g, tangents[0])

    return f


@functools.cache
def _programs(static, minimiser, max_steps: int, rtol: float, atol: float, inline: bool):
    """The compiled run of one start (``inline``: of all starts, vmapped, with the
    objective compiled in) for the objective's ``static`` key and stop rule."""
    solver = minimiser(rtol=rtol, atol=atol)
    value = functools.partial(objective_value, static) if inline else host_objective(static)

    def fn(u, data):
        v = value(to_theta(u, data), data)
        return v, v  # aux: the value, which step returns for its input point

    def one(u0, data):
        f_struct = jax.ShapeDtypeStruct((), u0.dtype)
        state0 = solver.init(fn, u0, data, {}, f_struct, f_struct, _TAGS)
        dyn0, static_state = eqx.partition(state0, eqx.is_array)
        path0 = jnp.full((max_steps + 1, u0.shape[0]), jnp.nan, u0.dtype)
        path0 = path0.at[0].set(to_theta(u0, data))

        def terminate(y, dyn):
            return solver.terminate(fn, y, data, {}, eqx.combine(dyn, static_state), _TAGS)

        def body(carry):
            y, dyn, k, accepted, n_path, path, _, last, _ = carry
            y_new, state, f = solver.step(fn, y, data, {}, eqx.combine(dyn, static_state), _TAGS)
            dyn_new = eqx.partition(state, eqx.is_array)[0]
            done, _ = terminate(y_new, dyn_new)
            # step returns the last accepted point: a step that moved y was accepted, as
            # are the first (optimistix accepts its start) and a stopping one
            moved = jnp.any(y_new != y)
            theta = to_theta(y_new, data)
            new_point = moved & jnp.any(theta != path[n_path - 1])
            step = (
                y_new,
                dyn_new,
                k + 1,
                accepted + (moved | (k == 0) | done).astype(accepted.dtype),
                n_path + new_point.astype(n_path.dtype),
                jnp.where(new_point, path.at[n_path].set(theta), path),
            )
            # after the last step one more is taken only for the value it returns, that of
            # its input point (the final y); its own move is discarded
            kept = jax.tree.map(lambda a, b: jnp.where(last, a, b), carry[:6], step)
            return (*kept, f, last | done | (k + 1 >= max_steps), last)

        zero, no = jnp.asarray(0), jnp.asarray(False)
        f0 = jnp.zeros((), u0.dtype)
        init = (u0, dyn0, zero, zero, jnp.asarray(1), path0, f0, no, no)
        carry = jax.lax.while_loop(lambda c: jnp.logical_not(c[-1]), body, init)
        y, dyn, k, accepted, n_path, path, f, _, _ = carry
        done, result = terminate(y, dyn)
        return y, f, k, accepted, done & (result == optx.RESULTS.successful), path, n_path

    return jax.jit(jax.vmap(one, in_axes=(0, None)) if inline else one)


def _executable(solver: _MultiStart, objective: Objective, u0: np.ndarray):
    """(the compiled run for ``objective`` and start(s) of ``u0``'s shape, seconds spent
    compiling now)."""
    # the loop's executable is keyed by the objective's static key, not the objective: its
    # arrays are arguments, so objectives of one key and shapes share it
    key = (
        objective.static,
        solver.minimiser,
        int(solver.max_steps),
        float(solver.rtol),
        float(solver.atol),
        bool(solver.inline),
    )
    run, data = _programs(*key), objective.data
    if solver.inline:
        return compiled((solver.name, key), run, jnp.asarray(u0), data)
    # the loop holds optimistix's algebra only; each step calls the objective's shared
    # value-and-gradient program. The two are independent, so they compile at once (the
    # loop in a helper thread: XLA compiles without the GIL); the compile time is the wall
    # time of both
    t0, u_first = time.perf_counter(), jnp.asarray(u0.reshape(-1, u0.shape[-1])[0])
    with ThreadPoolExecutor(1, "spectral-jax-loop") as pool:
        loop = pool.submit(
            contextvars.copy_context().run, compiled, (solver.name, key), run, u_first, data
        )
        vg_s = objective.compile_value_and_grad()
        exe, loop_s = loop.result()
    return exe, (time.perf_counter() - t0 if vg_s or loop_s else 0.0)


def _minimise(solver: _MultiStart, objective: Objective, starts: np.ndarray) -> TuneResult:
    u0 = np.stack([to_u(objective, s) for s in starts])
    data = objective.data
    exe, compile_s = _executable(solver, objective, u0)
    t0 = time.perf_counter()
    if solver.inline:
        out = [np.asarray(x) for x in jax.block_until_ready(exe(jnp.asarray(u0), data))]
    else:
        runs = [[np.asarray(x) for x in exe(jnp.asarray(u), data)] for u in u0]
        out = [np.stack(xs) for xs in zip(*runs, strict=True)]
    wall_s = time.perf_counter() - t0
    u, f, steps, accepted, ok, paths, n_path = out
    lo, hi = objective.lower, objective.upper
    # to_theta on the host (no eager program); a start that ran far towards a bound has
    # u ≪ 0, where exp(−u) overflows to inf and the fraction is exactly 0 (θ = lo): the
    # right limit, so numpy's overflow warning is silenced, not the value changed
    with np.errstate(over="ignore"):
        thetas = lo + (hi - lo) / (1.0 + np.exp(-u))
    recorded = [p[: int(n)] for p, n in zip(paths, n_path, strict=True)]
    result, _ = finish_starts(
        objective,
        solver.name,
        starts,
        thetas,
        f,
        steps,
        accepted,
        ok,
        wall_s,
        compile_s,
        paths=recorded if solver.record_path else None,
    )
    return result


class _MultiStart(Solver):
    """Shared fields and run of the optimistix quasi-Newton solvers (one state layout)."""

    minimiser: ClassVar[type]
    rtol: float = 1e-6
    atol: float = 1e-8
    max_steps: int = 200
    record_path: bool = True
    inline: bool = False

    def run(self, objective: Objective, starts: np.ndarray) -> TuneResult:
        return _minimise(self, objective, np.atleast_2d(np.asarray(starts, float)))

    def compile(self, objective: Objective) -> float:
        """Compile the loop and the objective's value-and-gradient program now (not for
        ``inline``, whose program depends on the number of starts); the seconds it took."""
        if self.inline:
            return 0.0
        return _executable(self, objective, np.zeros((1, objective.dim)))[1]


class MultiStartBFGS(_MultiStart):
    """Multi-start BFGS (``optimistix.BFGS(rtol, atol)``) from each start, on the box by
    the sigmoid reparameterisation; see the module docstring. ``record_path``: keep the
    best start's accepted iterates; ``inline``: compile the objective into the loop (all
    starts vmapped in one program) instead of calling its shared program from the host."""

    name: ClassVar[str] = "optimistix-bfgs"
    minimiser: ClassVar[type] = optx.BFGS


class MultiStartLBFGS(_MultiStart):
    """Multi-start limited-memory BFGS (``optimistix.LBFGS(rtol, atol)``, history 10): the
    same reparameterisation, stop rule, counting and in-run path as :class:`MultiStartBFGS`."""

    name: ClassVar[str] = "optimistix-lbfgs"
    minimiser: ClassVar[type] = optx.LBFGS
