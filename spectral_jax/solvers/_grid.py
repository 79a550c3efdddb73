"""Grid search as the thesis did it: every point of the cartesian product of per-parameter
grids, evaluated with ``Evaluator.batch`` (chunked), the best point returned.

``evaluations`` = number of grid points (no gradients). ``compile_s`` is estimated as the
first block's call time minus one warm block's share of the measured run (the batched
function compiles once per block shape); ``wall_s`` is the warm run over all points.
``on_bound`` means the best point lies at an end of a grid axis that has more than one value.
Grid values outside the objective's bounds are dropped (so the best point is one compared).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from ..filters import (
    THESIS_GRID,  # noqa: F401 - the thesis's resolution, re-exported
    extent_to_radius,
)
from ._objective import Objective
from ._result import Solver, TuneResult, compile_clock, finish


def axis(start: float, stop: float, step: float) -> np.ndarray:
    """start, start+step, … up to stop inclusive (rounded to 10 decimals)."""
    if step <= 0 or stop < start:
        raise ValueError(f"grid axis needs step > 0 and stop ≥ start, got {(start, stop, step)}")
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    return np.round(start + step * np.arange(n), 10)


def grid_axes(
    free: Sequence[str],
    spec: Mapping[str, Sequence[float]] | None = None,
    samples: int | None = None,
) -> dict[str, np.ndarray]:
    """Per-parameter grid values for ``free`` from ``spec`` (name → (start, stop, step),
    ``{"values": [...]}``, or a list of values whose length is not 3), defaulting to
    :data:`THESIS_GRID`. ``extent`` gives radius ``2.5 · e / Δ_N`` and so needs the PS-N
    ``samples``; ``radius`` may be given directly (then ``samples`` is not needed)."""
    spec = {**THESIS_GRID, **(spec or {})}
    out = {}
    for name in free:
        if name == "radius" and "radius" in spec:
            out[name] = _values(spec["radius"])
        elif name == "radius":
            if samples is None:
                raise ValueError("grid: 'extent' → radius needs the PS-N samples (N)")
            out[name] = np.asarray(extent_to_radius(_values(spec["extent"]), int(samples)))
        elif name in spec:
            out[name] = _values(spec[name])
        else:
            raise ValueError(f"grid: no grid for parameter {name!r}")
    return out


def _values(v) -> np.ndarray:
    if isinstance(v, Mapping):
        if "values" in v:
            return np.asarray(v["values"], float)
        v = (v["start"], v["stop"], v["step"])
    if isinstance(v, np.ndarray) or (isinstance(v, list | tuple) and len(v) != 3):
        return np.asarray(v, float)
    return axis(*map(float, v))


def grid_points(axes: Mapping[str, np.ndarray], free: Sequence[str]) -> np.ndarray:
    """Cartesian product (P, d), last parameter fastest."""
    mesh = np.meshgrid(*(axes[n] for n in free), indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def timed_batch(
    objective: Objective, points: np.ndarray, chunk: int = 64, block: int = 2048
) -> tuple[np.ndarray, float, float]:
    """Objective at ``points`` in blocks of ``block`` (each padded to that size, so one
    compiled program), with (values, wall time less compilation, compile time): the seconds
    this thread spent tracing, lowering and compiling (:func:`~._result.compile_clock`), so
    a grid of one block needs no warm repeat to tell the two apart."""
    block = int(min(block, len(points)))
    values = []
    t0 = time.perf_counter()
    with compile_clock() as clock:
        for i in range(0, len(points), block):
            part = points[i : i + block]
            values.append(objective.value_batch(part, chunk=chunk, block=block))
    total = time.perf_counter() - t0
    compile_s = min(clock[0], total)
    return np.concatenate(values), total - compile_s, compile_s


#: Grid size from which ``sweep_dtype="auto"`` sweeps in float32: where the time saved per
#: point outweighs compiling the float32 program.
AUTO_FLOAT32_POINTS = 4096


def auto_sweep_dtype(points: int) -> str | None:
    """``"float32"`` where a sweep of ``points`` parameter sets earns the float32 program's
    compilation (from :data:`AUTO_FLOAT32_POINTS`), else None: the one rule behind
    ``sweep_dtype="auto"``, of the grid and of a study's sweeps alike."""
    return "float32" if points >= AUTO_FLOAT32_POINTS else None


def sweep_objective(objective: Objective, sweep_dtype: str | None) -> Objective:
    """``objective`` on a float32 copy of its evaluator when asked and the evaluator is
    float64 (cached on the objective), else ``objective`` itself."""
    ev = objective.evaluator
    if sweep_dtype not in ("auto", "float32", None):
        raise ValueError(
            f"grid: sweep_dtype must be 'auto', 'float32' or None, got {sweep_dtype!r}"
        )
    if sweep_dtype is None or jnp.dtype(jnp.float32) == ev.reflectances.dtype:
        return objective
    cached = objective.memo.get("sweep32")
    if cached is None:
        ev32 = type(ev)(
            ev.rep,
            jnp.asarray(ev.illuminants, jnp.float32),
            jnp.asarray(ev.reflectances, jnp.float32),
            ev.white,
            devices=ev.devices,
        )
        cached = Objective(ev32, objective.free, objective.bounds, objective.fixed, objective.tail)
        objective.memo["sweep32"] = cached
    return cached


def _timed_batch_all_processes(objective: Objective, points: np.ndarray, chunk: int, block: int):
    """:func:`timed_batch` on this process's share of the points (every ``process_count``-th
    point from ``process_index``), the values gathered from all processes (multi-host runs
    after ``jax.distributed.initialize()``); with one process simply :func:`timed_batch`.
    Within a process, ``Evaluator.batch`` shards the points over the local devices."""
    count, index = jax.process_count(), jax.process_index()
    if count == 1:
        return timed_batch(objective, points, chunk, block)
    from jax.experimental import multihost_utils

    share = -(-len(points) // count)
    mine = points[index::count]
    mine = np.concatenate([mine, np.repeat(points[-1:], share - len(mine), 0)])
    local, wall_s, compile_s = timed_batch(objective, mine, chunk, block)
    gathered = np.asarray(multihost_utils.process_allgather(local))  # (count, share)
    values = np.empty(len(points))
    for i in range(count):
        n_i = len(points[i::count])
        values[i::count] = gathered[i, :n_i]
    return values, wall_s, compile_s


def grid_in_bounds(objective: Objective, grid: Mapping | None = None):
    """(axes, points (P, d)) of ``grid`` (``grid_axes`` spec) inside the objective's box."""
    axes = grid_axes(objective.free, grid, int(objective.evaluator.rep.samples))
    for i, name in enumerate(objective.free):
        v = axes[name]
        keep = (v >= objective.lower[i] - 1e-12) & (v <= objective.upper[i] + 1e-12)
        if not keep.any():
            raise ValueError(
                f"grid: no value of {name!r} lies inside its bounds "
                f"[{objective.lower[i]:g}, {objective.upper[i]:g}]"
            )
        axes[name] = v[keep]
    return axes, grid_points(axes, objective.free)


def grid_search(
    objective: Objective,
    grid: Mapping[str, Sequence[float]] | None = None,
    chunk: int = 64,
    block: int = 2048,
    sweep_dtype: str | None = "auto",
    refine: int = 16,
) -> TuneResult:
    """Evaluate the objective on the grid (``grid_axes`` spec) and return the best point.

    float32 sweeps, float64 answers: with ``sweep_dtype="float32"`` and a float64 evaluator
    the grid is swept by a float32 copy of the evaluator (faster, half the memory)
    and the ``refine`` best points are re-evaluated in float64; the best of those is the
    answer, and ``result.sweep_gap`` is the largest |f32 − f64| objective difference
    measured at them (``None`` for a float64 sweep). ``"auto"`` (the default) does so for
    grids of at least :data:`AUTO_FLOAT32_POINTS` points and sweeps smaller ones in float64:
    the float32 program costs a compilation that a small grid does not earn back.
    ``sweep_dtype=None`` sweeps in the evaluator's own dtype. ``evaluations`` counts the grid
    points (the float64 re-evaluations, like :func:`finish`'s, are not counted).
    """
    axes, points = grid_in_bounds(objective, grid)
    if sweep_dtype == "auto":
        sweep_dtype = auto_sweep_dtype(len(points))
    sweep, gap = sweep_objective(objective, sweep_dtype), None
    values, wall_s, compile_s = _timed_batch_all_processes(sweep, points, chunk, block)
    if sweep is not objective:
        t0 = time.perf_counter()
        top = np.argsort(np.where(np.isfinite(values), values, np.inf), kind="stable")
        top = top[: max(1, int(refine))]
        saved = dict(objective.counts)
        exact = objective.value_batch(points[top], chunk=chunk)
        # like finish's re-evaluation, the float64 check is not counted; the sweep is
        objective.counts.update(saved)
        objective.counts["value"] += len(points)
        gap = float(np.max(np.abs(exact - values[top])))
        values = np.full(len(points), np.inf)
        values[top] = exact  # the answer is picked among the float64 re-evaluations
        wall_s += time.perf_counter() - t0
    lo = np.asarray([axes[n].min() for n in objective.free])
    hi = np.asarray([axes[n].max() for n in objective.free])
    result, best = finish(
        objective,
        "grid",
        points,
        values,
        points[:0],
        [],
        len(points),
        0,
        wall_s,
        compile_s,
        gradient=False,
    )
    theta = points[best]
    return dataclasses.replace(
        result,
        sweep_gap=gap,
        on_bound=bool(np.any(((theta <= lo) | (theta >= hi)) & (hi > lo))),
        path=(theta,),
    )


class GridSearch(Solver):
    """The thesis's grid search as a solver: ``grid`` (a :func:`grid_axes` spec; None: the
    thesis's resolution), evaluated in chunks of ``chunk`` sets and blocks of ``block``
    points, swept in ``sweep_dtype`` with the ``refine`` best re-checked in float64
    (:func:`grid_search`). The starts are not used."""

    name: ClassVar[str] = "grid"
    grid: Any = None
    chunk: int = 64
    block: int = 2048
    sweep_dtype: str | None = "auto"
    refine: int = 16

    def run(self, objective: Objective, starts: np.ndarray | None = None) -> TuneResult:
        if not objective.legacy:
            raise ValueError(
                "the grid solver tunes one shared filter's scalar parameters only; separate "
                "filters and learned wavelengths need a gradient solver"
            )
        return grid_search(
            objective, self.grid, self.chunk, self.block, self.sweep_dtype, self.refine
        )
