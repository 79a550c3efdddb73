"""Tuning the free-form prefilter: L-BFGS, regularisation, early stopping on validation."""

from __future__ import annotations

import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.representations import PointSampling
from spectral_jax.solvers import tune_free

K = 24
MITCHELL = {"radius": 1.97, "b": -0.4, "c": 1.2}


@pytest.fixture(scope="module")
def refl():
    return np.asarray(sj.datasets.reflectances("builtin")[1])


@pytest.fixture(scope="module")
def scene(refl):
    rep = PointSampling(16, filter="free")
    train = sj.Evaluator(rep, ["FL2", "FL11"], refl[:K])
    valid = sj.Evaluator(rep, ["FL7", "A"], refl[K : 2 * K])
    return rep, train, valid


def _second_differences(w):
    return w[:, :-2] - 2 * w[:, 1:-1] + w[:, 2:]


def test_early_stopping_keeps_the_best_validation_iterate(scene):
    rep, train, valid = scene
    w0 = sj.filters.free_weights_from("mitchell", 16, MITCHELL)
    r = tune_free(
        train, {"weights": w0}, valid, max_steps=40, validate_every=4, keep_checkpoints=True
    )
    its = [c["iteration"] for c in r.curve]
    assert its == list(range(0, r.iterations + 1, 4)) and r.iterations == 40
    assert r.stopped == "max_steps"
    # the start is the kernel: its train mean is Mitchell's own
    kernel = sj.evaluate(
        "PS", 16, ["FL2", "FL11"], train.reflectances, {"kind": "mitchell", **MITCHELL}
    )
    assert r.curve[0]["train"] == pytest.approx(float(kernel.mean()), abs=1e-12)
    # L-BFGS lowers the training error a lot from the kernel
    assert r.curve[-1]["train"] < 0.7 * r.curve[0]["train"]
    # the kept iterate is the validation minimum over the checks, recomputed independently
    vals = [c["validation"] for c in r.curve]
    assert r.best_iteration == its[int(np.argmin(vals))]
    np.testing.assert_array_equal(r.params["weights"], r.checkpoints[r.best_iteration]["weights"])
    assert r.validation_mean == pytest.approx(float(valid.delta_e(r.params).mean()), abs=1e-12)
    assert r.train_mean == pytest.approx(float(train.delta_e(r.params).mean()), abs=1e-12)
    # the evaluate form of the result is the same filter
    de = sj.evaluate("PS", 16, ["FL7", "A"], valid.reflectances, filter=r.filter)
    assert float(de.mean()) == pytest.approx(r.validation_mean, abs=1e-12)
    # patience: stops after that many checks without a better validation mean
    p = tune_free(train, {"weights": w0}, valid, max_steps=40, validate_every=4, patience=2)
    since = np.argmin([c["validation"] for c in p.curve])
    assert p.stopped in ("patience", "max_steps", "converged")
    if p.stopped == "patience":
        assert len(p.curve) - 1 - since == 2
    assert p.best_iteration == r.best_iteration  # same path until it stops


def test_rows_sum_band_and_smoothness(scene):
    rep, train, _ = scene
    # edge "zero": the end rows of the start do not sum to 1; the parametrisation fixes it
    w0 = sj.filters.free_weights_from("mitchell", 16, MITCHELL)
    assert abs(w0[0].sum() - 1) > 0.1
    lam = np.linspace(380.0, 780.0, 16)
    band = np.abs(np.arange(380.0, 781.0, 5.0)[None, :] - lam[:, None]) <= 40.0
    r = tune_free(
        train,
        {"weights": w0},
        None,
        smoothness=0.5,
        rows="sum",
        bandwidth=40.0,
        max_steps=8,
        validate_every=4,
    )
    w = r.params["weights"]
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-12)
    assert np.all(w[~band] == 0.0) and np.any(w[band] != 0.0)
    # the objective at the start is the mean ΔE plus the penalty, computed here in NumPy
    count = band.sum(1, keepdims=True)
    start = band * w0
    start = start - band * (start.sum(1, keepdims=True) - 1) / count
    mean0 = float(train.delta_e({"weights": start}).mean())
    reg0 = 0.5 * np.sum(_second_differences(start) ** 2)
    assert r.curve[0]["objective"] == pytest.approx(mean0 + reg0, abs=1e-12)
    assert r.curve[0]["train"] == pytest.approx(mean0, abs=1e-12)
    assert r.objective < r.curve[0]["objective"]
    assert r.best_iteration == r.iterations  # no validation: the last iterate


def test_rows_penalty_and_a_separate_kernel_side(scene, refl):
    rep = PointSampling.with_filters(16, illuminants="lanczos", reflectances="free")
    train = sj.Evaluator(rep, ["FL2", "FL11"], refl[:K])
    w0 = sj.filters.free_weights_from("mitchell", 16, MITCHELL)
    lanczos = {"radius": 1.5, "tau": 2.0}
    start = {"illuminants": lanczos, "reflectances": {"weights": w0}}
    r = tune_free(
        train, start, None, rows="penalty", rows_weight=2.0, max_steps=6, validate_every=3
    )
    mean0 = float(train.delta_e(start).mean())
    pen0 = 2.0 * np.sum((w0.sum(1) - 1) ** 2)
    assert r.curve[0]["objective"] == pytest.approx(mean0 + pen0, abs=1e-12)
    assert r.objective < r.curve[0]["objective"]
    assert r.filter["illuminants"] == {"kind": "lanczos", **lanczos}
    de = sj.evaluate("PS", 16, ["FL2", "FL11"], refl[:K], filter=r.filter)
    assert float(de.mean()) == pytest.approx(r.train_mean, abs=1e-12)


def test_tune_free_errors(scene, refl):
    rep, train, valid = scene
    w0 = sj.filters.free_weights_from(None, 16)
    kernel = sj.Evaluator(PointSampling(16, filter="mitchell"), ["FL2"], refl[:4])
    with pytest.raises(ValueError, match=r"kind 'free'"):
        tune_free(kernel, MITCHELL)
    with pytest.raises(ValueError, match=r"rows must be one of"):
        tune_free(train, {"weights": w0}, rows="exact")
    with pytest.raises(ValueError, match=r"smoothness must be a finite number"):
        tune_free(train, {"weights": w0}, smoothness=-1.0)
    with pytest.raises(ValueError, match=r"filter\.weights: expected shape \(16, 81\)"):
        tune_free(train, {"weights": w0[:4]})
    with pytest.raises(ValueError, match=r"bandwidth 1 nm leaves sample 1 \(406.7 nm\)"):
        tune_free(train, {"weights": w0}, bandwidth=1.0)
    other = sj.Evaluator(PointSampling(8, filter="free"), ["FL2"], refl[:4])
    with pytest.raises(ValueError, match=r"training representation"):
        tune_free(train, {"weights": w0}, other)
