"""Solvers: determinism, no recompiles, bounds, on_bound, grid = brute force, tails."""

from __future__ import annotations

import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.evaluation import Evaluator, delta_e_traces, resolve_illuminants
from spectral_jax.representations import PointSampling
from spectral_jax.solvers import (
    Objective,
    grid_points,
    lse_tail,
    make_starts,
    objective_traces,
    reduce_delta_e,
    smooth_quantile,
    tune,
)
from spectral_jax.solvers._tune import edge_discontinuous, level_starts, radius_levels

BOUNDS = {"radius": (0.5, 10.5), "b": (-3.0, 3.0), "c": (-3.0, 3.0)}
STEPS = 15  # one stop rule for every optimistix test: the compiled program is shared


@pytest.fixture(scope="module")
def refl():
    _, r = sj.datasets.reflectances("builtin")
    return np.asarray(r)[::11][:30]


@pytest.fixture(scope="module")
def evaluator(refl):
    _, s = resolve_illuminants(["FL2"])
    return Evaluator(PointSampling(8, "mitchell"), s, refl)


@pytest.fixture(scope="module")
def objective(evaluator):
    return Objective(evaluator, ("radius", "b", "c"), BOUNDS)


def test_bfgs_deterministic_and_inside_bounds(objective):
    a = tune(objective, "optimistix-bfgs", starts=3, max_steps=STEPS)
    b = tune(objective, "optimistix-bfgs", starts=3, max_steps=STEPS)
    assert a.params == b.params and a.evaluations == b.evaluations and a.path == b.path
    assert a.evaluations == sum(p["evaluations"] for p in a.per_start) > 0
    assert b.compile_s == 0.0  # the second run reuses the executable
    lo, hi = objective.lower, objective.upper
    for theta in [p["theta"] for p in a.per_start] + list(a.path):
        assert np.all((np.asarray(theta) > lo) & (np.asarray(theta) < hi))
    assert a.path[0] == pytest.approx(
        a.starts[int(np.argmin([p["objective"] for p in a.per_start]))], abs=1e-5
    )
    assert a.mean == pytest.approx(objective.mean(a.theta))
    assert a.mean < objective.mean(a.starts[0])


def test_value_never_recompiles(objective):
    objective.value([2.5, -1.0, 0.5])
    traces, eval_traces = objective_traces(), delta_e_traces()
    for theta in ([2.0, 0.3, 0.3], [3.1, -1.2, 0.1], [7.0, 2.0, -2.0]):
        objective.value(theta)
        objective.value_and_grad(theta)
    assert objective_traces() <= traces + 1  # value_and_grad traced at most once
    assert delta_e_traces() <= eval_traces + 1
    before = objective_traces()
    for theta in ([2.2, 0.0, 0.0], [4.0, 1.0, 1.0]):
        objective.value(theta)
        objective.value_and_grad(theta)
    assert objective_traces() == before
    # another objective of the same kind and shapes (other bounds) shares the program
    other = Objective(objective.evaluator, ("radius", "b", "c"), {**BOUNDS, "b": (-1, 1)})
    other.value([2.5, 0.0, 0.0])
    assert objective_traces() == before


def test_on_bound_when_optimum_outside_box(objective):
    """The FL2 optimum has radius ≈ 3; a box capped at radius 1.2 puts it on the bound."""
    boxed = Objective(objective.evaluator, ("radius", "b", "c"), {**BOUNDS, "radius": (0.5, 1.2)})
    r = tune(boxed, "optimistix-bfgs", starts=3, max_steps=STEPS, record_path=False)
    assert 1.19 < r.params["radius"] < 1.2  # sigmoid: approaches, never reaches, the bound
    assert r.on_bound  # near the bound with the gradient pointing out of the box
    inner = tune(objective, "optimistix-bfgs", starts=3, max_steps=STEPS, record_path=False)
    assert not inner.on_bound
    g = tune(boxed, "grid", grid={"radius": [0.6, 1.2, 0.3], "b": [-1, 1, 1], "c": [0, 1, 1]})
    assert g.params["radius"] == pytest.approx(1.2) and g.on_bound
    # host-driven L-BFGS-B on the objective's shared program: true bounds, exact counts
    before, traces = dict(boxed.counts), objective_traces()
    r = tune(boxed, "scipy-lbfgsb", starts=2, max_steps=10)
    assert r.on_bound and r.params["radius"] == pytest.approx(1.2)
    assert r.evaluations == r.gradient_evaluations == boxed.counts["value"] - before["value"]
    assert r.path[0] == pytest.approx(
        r.starts[int(np.argmin([p["objective"] for p in r.per_start]))]
    )
    assert objective_traces() == traces  # no program of its own: the shared one


@pytest.mark.slow
def test_jaxopt_lbfgsb_on_bound(objective):
    """jaxopt's compiled L-BFGS-B (≈ 40 s to compile on 2 cores: a slow test)."""
    boxed = Objective(objective.evaluator, ("radius", "b", "c"), {**BOUNDS, "radius": (0.5, 1.2)})
    r = tune(boxed, "jaxopt-lbfgsb", starts=2, max_steps=10, record_path=False)
    assert r.on_bound and r.params["radius"] == pytest.approx(1.2)
    assert r.evaluations > 0 and r.gradient_evaluations > 0


def test_every_solver_takes_only_its_own_options(objective):
    """Options are the solver object's fields: a misspelt or foreign one is a TypeError, a
    solver object is immutable, and tune with a name builds the registry's class."""
    import dataclasses

    from spectral_jax.solvers import SOLVERS, MultiStartBFGS, ScipyLBFGSB, solver_options

    assert set(SOLVERS) >= {"optimistix-bfgs", "optimistix-lbfgs", "scipy-lbfgsb", "grid"}
    assert "gtol" in solver_options("scipy-lbfgsb") and "rtol" not in solver_options("scipy-lbfgsb")
    assert "rtol" in solver_options("optimistix-lbfgs") and "gtol" not in solver_options(
        "optimistix-bfgs"
    )
    assert SOLVERS["optimistix-bfgs"].options["rtol"] == MultiStartBFGS().rtol == 1e-6
    with pytest.raises(TypeError):
        SOLVERS["scipy-lbfgsb"].solver(rtol=1e-3)
    with pytest.raises(TypeError):
        tune(objective, "scipy-lbfgsb", starts=1, max_stpes=3)
    solver = ScipyLBFGSB(max_steps=3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        solver.max_steps = 4
    with pytest.raises(ValueError, match="max_steps"):
        MultiStartBFGS(max_steps=0)
    with pytest.raises(ValueError, match="set them on the solver"):
        tune(objective, solver, starts=1, gtol=1e-3)
    # a solver object and its registry name give the same result, which is frozen
    r = tune(objective, solver, starts=1)
    same = tune(objective, "scipy-lbfgsb", starts=1, max_steps=3)
    assert dataclasses.replace(r, wall_s=0.0) == dataclasses.replace(same, wall_s=0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.mean = 0.0


def test_optimistix_lbfgs_reaches_the_scipy_optimum(objective):
    ref = tune(objective, "scipy-lbfgsb", starts=1, max_steps=200, record_path=False)
    r = tune(objective, "optimistix-lbfgs", starts=1, max_steps=80)
    assert r.mean == pytest.approx(ref.mean, rel=1e-4)
    assert r.path and r.path[0] == pytest.approx(r.starts[0], abs=1e-5)


def test_grid_equals_brute_force(objective):
    spec = {"radius": [1.5, 3.5, 1.0], "b": [-1, 1, 1], "c": {"values": [0.0, 0.5]}}
    saved = dict(objective.counts)
    r = tune(objective, "grid", grid=spec)
    assert objective.counts["value"] - saved["value"] == 18
    assert r.evaluations == 18 and r.gradient_evaluations == 0
    axes = {
        "radius": np.array([1.5, 2.5, 3.5]),
        "b": np.array([-1.0, 0.0, 1.0]),
        "c": np.array([0.0, 0.5]),
    }
    points = grid_points(axes, objective.free)
    brute = [float(objective.evaluator.mean(objective.params(p))) for p in points]
    best = int(np.argmin(brute))
    assert r.mean == pytest.approx(brute[best], abs=1e-12)
    assert r.theta.tolist() == pytest.approx(points[best].tolist())


def test_starts_deterministic(objective):
    a = make_starts(objective, 5, seed=3)
    assert np.array_equal(a, make_starts(objective, 5, seed=3))
    assert not np.array_equal(a[1:], make_starts(objective, 5, seed=4)[1:])
    assert a[0].tolist() == pytest.approx([5.5, 0.0, 0.0])
    assert np.all((a >= objective.lower) & (a <= objective.upper))
    s = make_starts(objective, 2, start={"radius": 2.5})
    assert s[0].tolist() == pytest.approx([2.5, 0.0, 0.0])


def test_tail_closed_forms():
    n, v, t = 50, 0.7, 0.05
    d = np.full((2, n // 2), v)
    assert float(lse_tail(d, t)) == pytest.approx(v + t * np.log(n))
    assert float(smooth_quantile(d)) == pytest.approx(v)
    ramp = np.arange(4001.0)
    assert float(smooth_quantile(ramp, 0.975, 0.001)) == pytest.approx(
        np.quantile(ramp, 0.975), abs=0.5
    )
    assert float(reduce_delta_e(d, None)) == pytest.approx(v)
    lse = {"kind": "lse", "weight": 0.5, "temperature": t}
    assert float(reduce_delta_e(d, lse)) == pytest.approx(v + 0.5 * (v + t * np.log(n)))
    q = {"kind": "q97.5", "weight": 2.0, "bandwidth": 0.01}
    assert float(reduce_delta_e(d, q)) == pytest.approx(3 * v)


def test_tail_objective_reports_plain_mean(objective):
    tail = Objective(
        objective.evaluator,
        ("radius", "b", "c"),
        BOUNDS,
        tail={"kind": "lse", "weight": 1.0, "temperature": 0.1},
    )
    theta = [2.5, -1.0, 0.5]
    d = np.asarray(tail.delta_e(theta))
    assert tail.mean(theta) == pytest.approx(d.mean())
    assert tail.value(theta) == pytest.approx(d.mean() + 0.1 * np.log(np.exp(d / 0.1).sum()))


def test_radius_levels_piecewise_constant(refl):
    assert edge_discontinuous("lanczos") and not edge_discontinuous("mitchell")
    _, s = resolve_illuminants(["FL7"])
    obj = Objective(
        Evaluator(PointSampling(16, "lanczos"), s, refl),
        ("radius", "tau"),
        {"radius": (0.5, 10.5), "tau": (0.05, 5.0)},
    )
    levels = radius_levels(obj)
    assert len(levels) == 160 and np.all(np.diff(levels) > 0)
    half = 0.0625 / 2 * 0.9  # breakpoints every 1/16 spacing for PS16
    i = 30
    vals = obj.value_batch([[levels[i] - half, 2.0], [levels[i], 2.0], [levels[i] + half, 2.0]])
    assert np.ptp(vals) == 0.0
    # screened starts: computed once per objective and start (an array value too), and the
    # caller's copy is its own
    first = level_starts(obj, 2, start={"tau": np.array(2.0)})
    kept = first[0].copy()
    first[0][:] = 0.0
    again = level_starts(obj, 2, start={"tau": 2})
    np.testing.assert_array_equal(again[0], kept)
    assert again[1:] == first[1:] and again[1] == 4 * len(levels)


def test_grid_respects_bounds_and_degenerate_axes(objective):
    """Grid values outside the box are dropped; a one-value axis never flags on_bound."""
    narrow = Objective(
        objective.evaluator,
        ("radius", "b", "c"),
        {"radius": (2.0, 3.0), "b": (-0.5, 0.5), "c": (0.0, 1.0)},
    )
    r = tune(narrow, "grid", grid={"radius": [1.0, 5.0, 1.0], "b": [-2, 2, 0.5], "c": [-1, 2, 1]})
    assert r.evaluations == 2 * 3 * 2  # radius 2, 3; b −0.5, 0, 0.5; c 0, 1
    assert 2.0 <= r.params["radius"] <= 3.0 and -0.5 <= r.params["b"] <= 0.5
    assert r.mean == pytest.approx(narrow.mean([r.params[n] for n in narrow.free]))
    one = tune(
        objective, "grid", grid={"radius": {"values": [2.5]}, "b": [-1, 1, 1], "c": [0, 1, 0.5]}
    )
    inner = one.params["b"] not in (-1, 1) and one.params["c"] not in (0, 1)
    assert one.on_bound == (not inner)
    with pytest.raises(ValueError, match="inside its bounds"):
        tune(narrow, "grid", grid={"radius": {"values": [9.0]}, "b": [0, 0, 1], "c": [0, 0, 1]})


def test_halton_is_the_radical_inverse_sequence():
    """Indices 2, 3, 4, … in bases 2 and 3 (closed form: digit reversal)."""
    from spectral_jax.solvers import halton

    np.testing.assert_allclose(
        halton(4, 2), [[1 / 4, 2 / 3], [3 / 4, 1 / 9], [1 / 8, 4 / 9], [5 / 8, 7 / 9]]
    )
    np.testing.assert_allclose(halton(2, 1, skip=1000)[:, 0], [0.3427734375, 0.8427734375])


@pytest.mark.parametrize("dim, skip", [(1, 0), (3, 0), (7, 2000), (12, 5000)])
def test_halton_equals_scipy_unscrambled(dim, skip):
    """The same points as scipy.stats.qmc.Halton(scramble=False) fast-forwarded past the
    first two indices (dimensions up to 12: bases up to 37)."""
    from scipy.stats import qmc

    from spectral_jax.solvers import halton

    ref = qmc.Halton(dim, scramble=False)
    ref.fast_forward(skip + 2)
    np.testing.assert_allclose(halton(50, dim, skip=skip), ref.random(50), rtol=0, atol=1e-15)
    assert halton(0, dim).shape == (0, dim)


def test_undefined_filter_is_a_penalty_for_solvers_and_an_error_elsewhere(refl):
    """Mitchell b = 3, c = 1 at the thesis's e = 3 on PS16 is zero at every dense node of
    an on-node target: a solver's line search may probe it inside the bounds, so the
    objective is a finite penalty with a finite (zero) gradient, the reported mean is NaN,
    and a plain evaluation still refuses it."""
    from spectral_jax.solvers._objective import DEGENERATE_PENALTY

    _, s = resolve_illuminants(["FL2"])
    ev = Evaluator(PointSampling(16, "mitchell"), s, refl[:4])
    obj = Objective(ev, ("radius", "b", "c"), {"radius": (0.2, 3.0), "b": (-3, 3), "c": (-3, 3)})
    bad = np.array([sj.filters.extent_to_radius(3, 16), 3.0, 1.0])
    v, g = obj.value_and_grad(bad)
    assert v == DEGENERATE_PENALTY and np.all(np.isfinite(g))
    assert np.isnan(obj.mean(bad))
    good = np.array([2.5, -1.0, 0.5])
    assert 0 < obj.value(good) < 50 and obj.mean(good) == pytest.approx(obj.value(good))
    # inside the program (values in their domains, the support cancels): NaN and a warning
    with pytest.warns(sj.filters.FilterDomainWarning, match="cancels.*no unfiltered fallback"):
        assert np.all(np.isnan(np.asarray(ev.delta_e({"radius": bad[0], "b": 3.0, "c": 1.0}))))
    # the batched program flags exactly the sets the eager check refuses (NaN there), and
    # batch raises naming one
    r3 = sj.filters.extent_to_radius(3, 16)
    sets = {
        "radius": np.array([r3, r3, 2.5, r3]),
        "b": np.array([3.0, 0.0, 3.0, 3.0]),
        "c": np.array([1.0, 0.5, 1.0, 1.0 + 1e-3]),
    }
    de, flags = ev.batch_flagged(sets)
    assert np.all(np.isnan(np.asarray(de)[flags])) and np.all(np.isfinite(np.asarray(de)[~flags]))
    eager = []
    for i in range(4):
        try:
            ev.rep.sampling_matrix({k: float(v[i]) for k, v in sets.items()}, np.float64)
            eager.append(False)
        except ValueError:
            eager.append(True)
    assert flags.tolist() == eager and eager[0] and not eager[1]
    with pytest.raises(ValueError, match="parameter set 0 .*no unfiltered fallback"):
        ev.batch(sets)
    # a grid over such a point: the penalty there, as the objective's own value
    thetas = np.stack([sets["radius"], sets["b"], sets["c"]], axis=1)
    values = obj.value_batch(thetas)
    assert np.all(values[flags] == DEGENERATE_PENALTY) and np.all(values[~flags] < 50)


def test_bounds_default_to_the_registry(evaluator, refl):
    """A free parameter without bounds takes the registry's box: the radius's per-N default
    and the kind's FILTER_SPECS bounds (for each role of separate filters too); given bounds
    win; a parameter the registry has no box for (learned wavelengths) is named."""
    from spectral_jax.filters import FILTER_SPECS, default_radius_bounds

    ob = Objective(evaluator, ("radius", "b", "c"), {"c": (-1.0, 1.0)})
    assert ob.bounds == {
        "radius": default_radius_bounds(8),
        "b": tuple(FILTER_SPECS["mitchell"].bounds["b"]),
        "c": (-1.0, 1.0),
    }
    assert default_radius_bounds(8)[0] < 0.5  # PS8's e = 3 radius, below the 0.5 floor
    np.testing.assert_array_equal(ob.lower, [default_radius_bounds(8)[0], -3.0, -1.0])
    _, s = resolve_illuminants(["FL2"])
    rep = PointSampling.with_filters(8, ("lanczos", "sampled"), ("gaussian", "sampled"))
    sep = Objective(
        Evaluator(rep, s, refl),
        ("illuminants.tau", "reflectances.alpha"),
        None,
        {
            "illuminants.radius": 2.0,
            "reflectances.radius": 2.0,
        },
    )
    assert sep.bounds == {
        "illuminants.tau": tuple(FILTER_SPECS["lanczos"].bounds["tau"]),
        "reflectances.alpha": tuple(FILTER_SPECS["gaussian"].bounds["alpha"]),
    }
    with pytest.raises(ValueError, match="no bounds for free parameter 'wavelengths'"):
        Objective(evaluator, ("radius", "wavelengths"))
