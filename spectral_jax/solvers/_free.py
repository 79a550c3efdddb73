"""Tuning a free-form prefilter (SPEC §4, ``kind: free``): L-BFGS over every entry of the
(N, 81) weight matrix, regularised, with early stopping on a validation set.

The parameter vector θ holds the free matrices of the representation (one shared, or one
per side of separate filters whose kind is ``free``; a kernel side stays fixed at its given
parameters), flattened. The objective is

    reduce(ΔE00 on the training evaluator)                    (mean, or mean + tail)
    + smoothness · Σ_i Σ_j (W[i, j−1] − 2 W[i, j] + W[i, j+1])²   (each row's 2nd differences)
    + rows_weight · Σ_i (Σ_j W[i, j] − 1)²                      (rows="penalty" only)

with W = M ⊙ V from the optimised V, M the band mask (``bandwidth``: entries farther than
that many nm from their sample's wavelength are 0; None: every entry free). ``rows="sum"``
parametrises rows that sum to 1 exactly: W = M ⊙ (V − (Σ_j M⊙V − 1) / Σ_j M) row by row
(an affine projection: a start whose rows sum to 1 is unchanged; one whose rows do not,
e.g. the end rows of ``edge: zero``, is moved onto the constraint). ``rows=None`` leaves
the sums free, as the filter itself does.

Solver: scipy's L-BFGS-B without bounds, driven from the host on one compiled
value-and-gradient program (as :func:`~._scipy.scipy_lbfgsb`; a whole compiled L-BFGS loop
would compile per number of iterations and could not stop on the validation data). Every
``validate_every`` iterations (and at the start) the plain mean ΔE00 on the validation
evaluators is computed (each evaluator's mean, averaged: every validation set weighs the
same); the iterate with the lowest validation mean is kept. ``patience`` checks without
improvement stop the run (None: run to ``max_steps`` or scipy's convergence). Without a
validation set the last iterate is returned.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Mapping, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from .._grid import N_DENSE, WAVELENGTHS
from ..evaluation import Evaluator, delta_e_from
from ..filters import FREE
from ._objective import _tail_key, reduce_delta_e, validate_tail

#: How row sums are treated (module docstring).
ROW_MODES = (None, "penalty", "sum")
ROLES = ("illuminants", "reflectances")


@dataclasses.dataclass(frozen=True)
class FreeTuneResult:
    """The outcome of :func:`tune_free` (frozen, as :class:`~._result.TuneResult`).

    ``params`` (Evaluator form) and ``filter`` (:func:`~spectral_jax.evaluation.evaluate`
    form) are the kept iterate: the best on validation, else the last. ``curve`` has one
    row per check: ``iteration``, ``objective`` (regularised training objective),
    ``train`` and ``validation`` (plain mean ΔE00). ``checkpoints`` (with
    ``keep_checkpoints``): iteration → params at every check. ``stopped``: ``"patience"``,
    ``"max_steps"`` or ``"converged"`` (scipy's own stop rule). ``wall_s`` excludes the
    first compilations, which are ``compile_s``.
    """

    params: dict[str, Any]
    filter: dict[str, Any]
    best_iteration: int
    train_mean: float
    validation_mean: float | None
    objective: float
    iterations: int
    evaluations: int
    stopped: str
    curve: list[dict[str, float]]
    final_params: dict[str, Any]
    checkpoints: dict[int, dict[str, Any]] = dataclasses.field(default_factory=dict)
    wall_s: float = 0.0
    compile_s: float = 0.0


def free_roles(rep) -> tuple[str | None, ...]:
    """The parameter keys of ``rep``'s free matrices: ``(None,)`` for one shared free
    filter (params ``{"weights": W}``), else the sides (``"illuminants"``,
    ``"reflectances"``) whose kind is free. ValueError if there is none."""
    if getattr(rep, "separate", None) is None:
        if getattr(rep, "filter", None) == FREE:
            return (None,)
    else:
        roles = tuple(r for r, (k, _) in zip(ROLES, rep.separate, strict=True) if k == FREE)
        if roles:
            return roles
    raise ValueError(
        "tune_free needs a PS-N evaluator whose filter (or a side of separate filters) has "
        "kind 'free'"
    )


def band_mask(samples: int, bandwidth: float | None) -> np.ndarray:
    """(N, 81) 0/1 mask of the entries within ``bandwidth`` nm of each sample's wavelength
    (all ones for None)."""
    if bandwidth is None:
        return np.ones((int(samples), N_DENSE))
    if not np.isfinite(bandwidth) or bandwidth < 0:
        raise ValueError(f"tune_free: bandwidth must be a finite number ≥ 0 nm, got {bandwidth!r}")
    lam = np.linspace(WAVELENGTHS[0], WAVELENGTHS[-1], int(samples))
    mask = np.abs(WAVELENGTHS[None, :] - lam[:, None]) <= bandwidth + 1e-9
    empty = np.flatnonzero(~mask.any(axis=1))
    if empty.size:
        i = int(empty[0])
        raise ValueError(
            f"tune_free: bandwidth {bandwidth:g} nm leaves sample {i} ({lam[i]:.4g} nm) no "
            "dense 5 nm node; widen it"
        )
    return mask.astype(float)


def constrained(v, mask, rows: str | None):
    """The weight matrix W from the optimised V (module docstring; traceable)."""
    w = mask * v
    if rows == "sum":
        count = jnp.sum(mask, axis=-1, keepdims=True)
        w = w - mask * (jnp.sum(w, axis=-1, keepdims=True) - 1.0) / count
    return w


def regulariser(w, smoothness, rows_weight, rows: str | None):
    """smoothness · Σ (second differences)² (+ rows_weight · Σ (row sum − 1)² for the
    penalty), traceable."""
    d2 = w[..., :-2] - 2.0 * w[..., 1:-1] + w[..., 2:]
    out = smoothness * jnp.sum(d2 * d2)
    if rows == "penalty":
        out = out + rows_weight * jnp.sum((jnp.sum(w, axis=-1) - 1.0) ** 2)
    return out


def _nest(base: Mapping, roles, matrices) -> dict:
    out = dict(base)
    for role, w in zip(roles, matrices, strict=True):
        if role is None:
            out["weights"] = w
        else:
            out[role] = {**dict(out.get(role) or {}), "weights": w}
    return out


@functools.cache
def _program(rep, white, roles, tail_key, rows, shape):
    """jit(value_and_grad) of the regularised objective for one static configuration;
    θ, the fixed parameters, masks, weights and the evaluator's arrays are traced."""
    tail = None if tail_key is None else dict(tail_key)
    size = int(np.prod(shape))

    def objective(theta, data):
        vs = [theta[i * size : (i + 1) * size].reshape(shape) for i in range(len(roles))]
        ws = [constrained(v, data["mask"], rows) for v in vs]
        params = _nest(data["fixed"], roles, ws)
        d = delta_e_from(rep, white, params, data["arrays"])
        reg = sum(regulariser(w, data["smoothness"], data["rows_weight"], rows) for w in ws)
        return reduce_delta_e(d, tail) + reg, jnp.mean(d)

    return jax.jit(jax.value_and_grad(objective, has_aux=True))


def _host(tree):
    return jax.tree.map(lambda x: np.asarray(x, dtype=float), tree)


def tune_free(
    train: Evaluator,
    start: Mapping[str, Any],
    validation: Evaluator | Sequence[Evaluator] | None = None,
    smoothness: float = 0.0,
    rows: str | None = None,
    rows_weight: float = 1.0,
    bandwidth: float | None = None,
    tail: Mapping | None = None,
    max_steps: int = 300,
    validate_every: int = 10,
    patience: int | None = None,
    keep_checkpoints: bool = False,
    gtol: float = 1e-10,
    ftol: float = 0.0,
) -> FreeTuneResult:
    """Tune the free filter(s) of ``train`` (an :class:`~spectral_jax.evaluation.Evaluator`
    of PS-N with ``kind: free``) from ``start`` (its parameters: ``{"weights": W}``, or
    ``{"illuminants": {...}, "reflectances": {...}}``; e.g. from
    :func:`~spectral_jax.filters.free_weights_from`), with L-BFGS and early stopping on
    ``validation`` (evaluators of the same representation on other lights/materials).
    See the module docstring for the objective, ``rows``, ``bandwidth`` and the stop rules.
    """
    from scipy.optimize import minimize  # on first use

    rep = train.rep
    roles = free_roles(rep)
    if rows not in ROW_MODES:
        raise ValueError(f"tune_free: rows must be one of {ROW_MODES}, got {rows!r}")
    for name, v in (("smoothness", smoothness), ("rows_weight", rows_weight)):
        if isinstance(v, bool) or not np.isfinite(v) or v < 0:
            raise ValueError(f"tune_free: {name} must be a finite number ≥ 0, got {v!r}")
    if int(max_steps) < 1 or int(validate_every) < 1:
        raise ValueError("tune_free: max_steps and validate_every must be ≥ 1")
    if patience is not None and int(patience) < 1:
        raise ValueError(f"tune_free: patience must be None or ≥ 1, got {patience!r}")
    validation = (
        []
        if validation is None
        else [validation]
        if isinstance(validation, Evaluator)
        else list(validation)
    )
    for v in validation:
        if v.rep != rep:
            raise ValueError(
                "tune_free: validation evaluators must have the training representation"
            )
    tail = validate_tail(tail)
    start = rep.checked_params(start)
    shape = (int(rep.samples), N_DENSE)
    mats = [
        np.asarray(start["weights"] if r is None else start[r]["weights"], float) for r in roles
    ]
    fixed = {k: v for k, v in start.items() if k != "weights" and k not in roles}
    for r in roles:
        if r is not None:
            other = {k: v for k, v in start[r].items() if k != "weights"}
            if other:
                fixed[r] = other
    dtype = jnp.result_type(train.reflectances.dtype, jnp.float32)
    mask = band_mask(rep.samples, bandwidth)
    data = {
        "arrays": train.arrays,
        "fixed": jax.tree.map(lambda x: jnp.asarray(x, dtype), fixed),
        "mask": jnp.asarray(mask, dtype),
        "smoothness": jnp.asarray(smoothness, dtype),
        "rows_weight": jnp.asarray(rows_weight, dtype),
    }
    vg = _program(train.core_rep, train.white, roles, _tail_key(tail), rows, shape)
    theta0 = np.concatenate([m.ravel() for m in mats])

    def weights_of(theta):
        vs = [theta[i * mask.size : (i + 1) * mask.size].reshape(shape) for i in range(len(roles))]
        return [np.asarray(constrained(v, mask, rows)) for v in vs]

    def params_of(theta):
        return _host(_nest(fixed, roles, weights_of(np.asarray(theta, float))))

    counts = {"evaluations": 0}
    t0 = time.perf_counter()
    (f0, m0), _ = vg(jnp.asarray(theta0, dtype), data)
    f0, m0 = float(f0), float(m0)
    compile_s = time.perf_counter() - t0

    def validate(theta) -> float | None:
        if not validation:
            return None
        p = params_of(theta)
        return float(np.mean([float(jnp.mean(v.delta_e(p))) for v in validation]))

    t1 = time.perf_counter()
    v0 = validate(theta0)
    compile_s += time.perf_counter() - t1  # the validation programs' first compilations
    curve = [{"iteration": 0, "objective": f0, "train": m0, "validation": v0}]
    checkpoints = {0: params_of(theta0)} if keep_checkpoints else {}
    state = {"it": 0, "best": (v0, 0, theta0.copy(), f0, m0), "since": 0, "last": None}

    def fun(theta):
        counts["evaluations"] += 1
        (f, m), g = vg(jnp.asarray(theta, dtype), data)
        state["last"] = (float(f), float(m))
        return float(f), np.asarray(g, dtype=float)

    def callback(intermediate_result):
        state["it"] += 1
        it = state["it"]
        if it % int(validate_every):
            return
        theta = np.asarray(intermediate_result.x, float)
        f = float(intermediate_result.fun)
        (_, m), _ = vg(jnp.asarray(theta, dtype), data)
        v = validate(theta)
        curve.append({"iteration": it, "objective": f, "train": float(m), "validation": v})
        if keep_checkpoints:
            checkpoints[it] = params_of(theta)
        best = state["best"][0]
        if v is not None and v < best:
            state["best"] = (v, it, theta.copy(), f, float(m))
            state["since"] = 0
        elif v is not None:
            state["since"] += 1
            if patience is not None and state["since"] >= int(patience):
                state["stopped"] = "patience"
                raise StopIteration

    t2 = time.perf_counter()
    res = minimize(
        fun,
        theta0,
        jac=True,
        method="L-BFGS-B",
        callback=callback,
        options={"maxiter": int(max_steps), "gtol": float(gtol), "ftol": float(ftol)},
    )
    wall_s = time.perf_counter() - t2
    final = np.asarray(res.x, float)
    stopped = state.get("stopped") or (
        "max_steps" if state["it"] >= int(max_steps) else "converged"
    )
    if validation:
        v_best, it_best, theta_best, f_best, m_best = state["best"]
    else:
        (f_best, m_best), _ = vg(jnp.asarray(final, dtype), data)
        v_best, it_best, theta_best = None, state["it"], final
        f_best, m_best = float(f_best), float(m_best)
    best = params_of(theta_best)
    return FreeTuneResult(
        params=best,
        filter=free_filter_mapping(rep, best),
        best_iteration=int(it_best),
        train_mean=float(m_best),
        validation_mean=v_best,
        objective=float(f_best),
        iterations=int(state["it"]),
        evaluations=int(counts["evaluations"]) + 1,
        stopped=stopped,
        curve=curve,
        final_params=params_of(final),
        checkpoints=checkpoints,
        wall_s=wall_s,
        compile_s=compile_s,
    )


def free_filter_mapping(rep, params: Mapping[str, Any]) -> dict[str, Any]:
    """Evaluator ``params`` of ``rep`` (PS-N with a free filter) → the ``filter`` mapping
    of :func:`~spectral_jax.evaluation.evaluate` (a kernel side of separate filters keeps
    its kind and parameters)."""
    if rep.separate is None:
        return {"kind": FREE, "weights": np.asarray(params["weights"])}
    out: dict[str, Any] = {}
    for role, (kind, weights) in zip(("illuminants", "reflectances"), rep.separate, strict=True):
        side = dict(params.get(role) or {})
        if kind is None:
            out[role] = None
        elif kind == FREE:
            out[role] = {"kind": FREE, "weights": np.asarray(side["weights"])}
        else:
            out[role] = {"kind": kind, **{k: float(v) for k, v in side.items()}}
            if weights != "sampled":
                out[role]["weights"] = weights
    return out
