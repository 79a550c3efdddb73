"""Issue 9 tuning: learned-wavelength parameterisation, objectives over separate filters and
wavelengths, no screening with integrated weights, SPEC §6 params, honest baselines, the
optimise config's beyond entries and Meyer's Gauss-quadrature wavelengths."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.colorimetry._quadrature import gauss_wavelengths
from spectral_jax.datasets import cmfs
from spectral_jax.representations import PointSampling
from spectral_jax.solvers import Objective, TuneResult, objective_traces, tune
from spectral_jax.solvers._objective import logits_from_wavelengths, wavelengths_from_logits
from spectral_jax.study._errors import ConfigError
from spectral_jax.study.optimise import _baseline, validate_optimise

F = ["FL2", "FL11"]


@pytest.fixture(scope="module")
def scene():
    refl = np.asarray(sj.datasets.reflectances("ohta24")[1])
    illum = np.stack([np.asarray(sj.datasets.illuminant(n)) for n in F])
    return illum, refl


def test_wavelength_logits_keep_every_iterate_ordered():
    np.testing.assert_allclose(
        np.asarray(wavelengths_from_logits(jnp.zeros(6), 8)), np.linspace(380, 780, 8)
    )
    rng = np.random.default_rng(0)
    for free_ends in (False, True):
        m = 8 if free_ends else 6
        for _ in range(20):
            z = rng.normal(scale=2, size=m)
            w = np.asarray(wavelengths_from_logits(jnp.asarray(z), 8, free_ends))
            assert w.shape == (8,) and np.all(np.diff(w) > 0)
            assert 380 <= w[0] and w[-1] <= 780
            if not free_ends:
                assert w[0] == 380 and w[-1] == 780
            np.testing.assert_allclose(logits_from_wavelengths(w, free_ends), z, atol=1e-8)


def test_objective_over_separate_filters_and_wavelengths(scene):
    illum, refl = scene
    rep = PointSampling.with_filters(6, ("mitchell", "integrated"), None)
    ev = sj.Evaluator(rep, illum, refl)
    free = ["illuminants.radius", "illuminants.b", "wavelengths"]
    bounds = {"illuminants.radius": (0.3, 4.0), "illuminants.b": (-2, 2), "wavelengths": (-3, 3)}
    ob = Objective(ev, free, bounds, {"illuminants.c": 0.4})
    assert ob.dim == 2 + 4 and not ob.legacy
    theta = np.array([1.5, -0.5, 0.3, -0.2, 0.1, 0.0])
    w = np.asarray(wavelengths_from_logits(jnp.asarray(theta[2:]), 6))
    direct = sj.evaluate(
        "PS",
        6,
        illum,
        refl,
        filter={
            "illuminants": {
                "kind": "mitchell",
                "radius": 1.5,
                "b": -0.5,
                "c": 0.4,
                "weights": "integrated",
            },
            "reflectances": None,
        },
        wavelengths=w,
    )
    assert ob.mean(theta) == pytest.approx(float(np.mean(direct)), abs=1e-12)
    spec = ob.spec_params(theta)
    assert spec["illuminants"] == {
        "kind": "mitchell",
        "weights": "integrated",
        "radius": 1.5,
        "b": -0.5,
        "c": 0.4,
    }
    assert spec["reflectances"] is None
    np.testing.assert_allclose(spec["wavelengths"], w)
    # new values of every knob reuse the compiled program
    ob.value_and_grad(theta)
    before = objective_traces()
    for k in range(3):
        ob.value_and_grad(theta + 0.1 * (k + 1))
    assert objective_traces() == before
    with pytest.raises(ValueError, match="must be > 0"):
        Objective(ev, ["illuminants.radius"], {"illuminants.radius": (0.0, 2.0)})
    with pytest.raises(ValueError, match="grid solver"):
        tune(ob, "grid")


# slow: a full BFGS tune; the other Objective/tune tests here keep the integrated path in make test
@pytest.mark.slow
def test_integrated_lanczos_is_tuned_by_gradient_without_screening(scene):
    illum, refl = scene
    ev = sj.Evaluator(PointSampling(8, "lanczos", weights="integrated"), illum, refl)
    ob = Objective(ev, ["radius", "tau"], {"radius": (0.3, 4.0), "tau": (0.5, 8.0)})
    r = tune(ob, "optimistix-bfgs", starts=2, max_steps=40, record_path=False)
    assert r.screened == 0
    start_radius = r.starts[0][0]
    assert abs(r.params["radius"] - start_radius) > 1e-3  # the gradient moves the radius
    assert r.mean < ob.mean(np.asarray(r.starts[0]))
    assert r.evaluated == {
        "radius": r.params["radius"],
        "tau": r.params["tau"],
        "weights": "integrated",
    }
    b = _baseline(ob, r, unfiltered=float(sj.Evaluator(PointSampling(8), illum, refl).mean()))
    assert not b["worse"] and b["best_start"] >= r.mean - 1e-12
    # a result above its best start is flagged and says why
    fake = TuneResult(
        "x", r.free, r.params, b["best_start"] + 1.0, 0, 0, 0, 0, 0, False, starts=r.starts
    )
    flagged = _baseline(ob, fake, unfiltered=1e9)
    assert flagged["worse"] and "best start" in flagged["why"]


def test_optimise_config_beyond_entries_and_errors():
    base = {"samples": [8], "solvers": ["optimistix-bfgs"], "heatmap": False}
    cfg = validate_optimise(
        {
            **base,
            "filters": {
                "li": {"kind": "lanczos", "weights": "integrated", "tune": ["radius", "tau"]},
                "sep": {"illuminants": {"kind": "mitchell"}, "reflectances": "none"},
                "lw": {"kind": "mitchell", "wavelengths": "learned", "endpoints": "free"},
                "mey": {"kind": "tent", "wavelengths": "meyer-ybar"},
            },
        }
    )
    b = cfg.beyond
    assert b["li"].weights == "integrated" and b["li"].tune == ("radius", "tau")
    assert b["sep"].separate == (("mitchell", "sampled"), (None, "sampled"))
    assert b["sep"].tune == ("illuminants.radius", "illuminants.b", "illuminants.c")
    assert b["lw"].tune[-1] == "wavelengths+ends"
    assert validate_optimise(cfg.to_dict()) == cfg  # the output validates again
    bad = [
        ({"x": {"kind": "mitchel", "weights": "integrated"}}, "unknown filter 'mitchel'"),
        ({"x": {"kind": "box", "weights": "exact"}}, "weights: unknown value"),
        ({"x": {"kind": "box", "wavelengths": "random"}}, "wavelengths: unknown value"),
        ({"x": {"kind": "box", "endpoints": "free"}}, "learned only"),
        ({"x": {"kind": "none", "weights": "sampled"}}, "kind none needs"),
        ({"x": {"illuminants": {"kind": "lanczos", "bounds": {"tau": [0.0, 5]}}}}, "tau"),
        (
            {"x": {"kind": "gaussian", "weights": "integrated", "bounds": {"alpha": [-1, 2]}}},
            "alpha",
        ),
        ({"x": {"kind": "box", "weights": "integrated", "bounds": {"radius": [0, 2]}}}, "radius"),
    ]
    for filters, match in bad:
        with pytest.raises(ConfigError, match=match):
            validate_optimise({**base, "filters": filters})


@pytest.mark.parametrize("weight", ["ybar", "cmf_sum"])
def test_meyer_wavelengths_are_gauss_nodes_of_the_cmf_weight(weight):
    """N Gauss nodes with their weights integrate w(λ)·p(λ) exactly for deg p ≤ 2N − 1."""
    n = 6
    nodes = np.asarray(gauss_wavelengths(n, weight))
    assert np.all(np.diff(nodes) > 0) and 380 < nodes[0] and nodes[-1] < 780
    grid = np.linspace(380, 780, 81)
    dense = cmfs()[:, 1] if weight == "ybar" else cmfs().sum(1)
    x = np.linspace(380, 780, 200001)
    wx = np.interp(x, grid, dense)
    t, tn = (x - 580) / 200, (nodes - 580) / 200

    def integral(k):
        return np.trapezoid(wx * t**k, x)

    vander = np.vander(tn, n, increasing=True).T
    qw = np.linalg.solve(vander, [integral(k) for k in range(n)])
    for k in range(2 * n):
        assert np.sum(qw * tn**k) == pytest.approx(integral(k), rel=1e-6, abs=1e-9)
