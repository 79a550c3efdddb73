"""The free-form prefilter (SPEC §4, ``kind: free``): the (N, 81) matrix as the parameter."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.representations import PointSampling

#: Small scene: the checks are exact identities and derivatives, not statistics.
K = 24
LIGHTS = ["FL2", "A"]


@pytest.fixture(scope="module")
def refl():
    return np.asarray(sj.datasets.reflectances("builtin")[1])[:K]


@pytest.fixture(scope="module")
def free_ev(refl):
    return sj.Evaluator(PointSampling(16, filter="free"), LIGHTS, refl)


# kind, parameters, edge, weights, product: the first and the last cover every kernel
# family the issue names, both edges, both weight rules and both products; the middle two
# (compile-heavy variants) run with -m slow
SLOW = pytest.mark.slow
CASES = [
    ("mitchell", {"radius": 1.97, "b": -0.4, "c": 1.2}, "zero", "sampled", "samples"),
    pytest.param(
        "lanczos", {"radius": 1.5, "tau": 2.0}, "renormalize", "sampled", "samples", marks=SLOW
    ),
    pytest.param(
        "mitchell",
        {"extent": 19, "b": 1 / 3, "c": 1 / 3},
        "renormalize",
        "integrated",
        "samples",
        marks=SLOW,
    ),
    ("lanczos", {"radius": 2.2, "tau": 1.3}, "renormalize", "integrated", "interpolants"),
]


@pytest.mark.parametrize(("kind", "params", "edge", "weights", "product"), CASES)
def test_free_at_kernel_weights_is_the_kernel(refl, kind, params, edge, weights, product):
    w = sj.filters.free_weights_from(kind, 16, params, edge=edge, weights=weights)
    kernel = sj.evaluate(
        "PS",
        16,
        LIGHTS,
        refl,
        filter={"kind": kind, "weights": weights, **params},
        edge=edge,
        product=product,
    )
    free = sj.evaluate(
        "PS", 16, LIGHTS, refl, filter={"kind": "free", "weights": w.tolist()}, product=product
    )
    assert float(jnp.mean(kernel)) > 0.05  # a real error to reproduce, not ΔE ≡ 0
    np.testing.assert_allclose(np.asarray(free), np.asarray(kernel), rtol=0, atol=1e-12)
    # and the samples are the plain matrix product (independent of the library's path)
    rep = PointSampling(16, filter="free", product=product)
    np.testing.assert_allclose(
        np.asarray(rep.encode_reflectances(refl, {"weights": w})), refl @ w.T, atol=1e-14
    )


def test_separate_free_filters_are_the_separate_kernels(refl):
    lights = {"kind": "mitchell", "radius": 1.97, "b": -0.4, "c": 1.2}
    materials = {"kind": "lanczos", "radius": 1.5, "tau": 2.0}
    kernel = sj.evaluate(
        "PS", 16, LIGHTS, refl, filter={"illuminants": lights, "reflectances": materials}
    )

    def free(f):
        p = {k: v for k, v in f.items() if k != "kind"}
        return sj.filters.free_filter(f["kind"], 16, p)

    both = {"illuminants": free(lights), "reflectances": free(materials)}
    np.testing.assert_allclose(
        np.asarray(sj.evaluate("PS", 16, LIGHTS, refl, filter=both)),
        np.asarray(kernel),
        rtol=0,
        atol=1e-12,
    )
    assert not np.allclose(both["illuminants"]["weights"], both["reflectances"]["weights"])


@SLOW  # compiles the separate representation's gradient program
def test_gradient_reaches_the_lights_matrix_of_separate_free_filters(refl):
    """Not a constant of the evaluator's state: the lights' matrix of separate free filters
    has the finite-difference gradient."""
    ev = sj.Evaluator(PointSampling.with_filters(16, "free", "free"), LIGHTS, refl)
    w_ill = sj.filters.free_weights_from("mitchell", 16, {"radius": 1.97, "b": -0.4, "c": 1.2})
    w_mat = sj.filters.free_weights_from("lanczos", 16, {"radius": 1.5, "tau": 2.0})

    def loss(w):
        return jnp.mean(
            ev.delta_e({"illuminants": {"weights": w}, "reflectances": {"weights": w_mat}})
        )

    grad = np.asarray(jax.grad(loss)(jnp.asarray(w_ill)))
    h, fds = 1e-6, []
    for i, j in [(0, 2), (7, 33), (15, 78)]:
        up, down = w_ill.copy(), w_ill.copy()
        up[i, j] += h
        down[i, j] -= h
        fds.append((float(loss(up)) - float(loss(down))) / (2 * h))
        assert abs(fds[-1] - grad[i, j]) <= 1e-6 + 1e-5 * abs(grad[i, j]), (i, j, fds, grad[i, j])
    assert max(map(abs, fds)) > 1e-3


def test_gradient_matches_finite_differences_and_one_trace(free_ev):
    w0 = sj.filters.free_weights_from("mitchell", 16, {"radius": 1.97, "b": -0.4, "c": 1.2})

    def loss(w):
        return jnp.mean(free_ev.delta_e({"weights": w}))

    value, grad = jax.value_and_grad(loss)(jnp.asarray(w0))
    grad = np.asarray(grad)
    assert np.all(np.isfinite(grad)) and float(value) > 0.05
    assert float(loss(w0)) == pytest.approx(float(value), abs=1e-13)
    traces = sj.evaluation.delta_e_traces()  # the value and the gradient programs
    # entries inside and outside the kernel's support, at both ends and mid-spectrum
    entries = [(0, 0), (3, 17), (8, 40), (8, 55), (15, 80), (11, 5)]
    h = 1e-6
    for i, j in entries:
        up, down = w0.copy(), w0.copy()
        up[i, j] += h
        down[i, j] -= h
        fd = (float(loss(up)) - float(loss(down))) / (2 * h)
        assert abs(fd - grad[i, j]) <= 1e-6 + 1e-5 * abs(grad[i, j]), (i, j, fd, grad[i, j])
    assert np.abs(grad[[e[0] for e in entries], [e[1] for e in entries]]).max() > 1e-3
    # through sj.evaluate (the SPEC §6 form) the same gradient
    refl = free_ev.reflectances

    def via_evaluate(w):
        return jnp.mean(sj.evaluate("PS", 16, LIGHTS, refl, {"kind": "free", "weights": w}))

    np.testing.assert_allclose(
        np.asarray(jax.grad(via_evaluate)(jnp.asarray(w0))), grad, atol=1e-12
    )
    # 12 new values of W, the nested-list form and a gradient elsewhere: no new trace
    loss(w0.tolist())
    jax.grad(loss)(jnp.asarray(w0) * 1.01)
    assert sj.evaluation.delta_e_traces() == traces


def test_bad_weights_are_one_line_errors(refl, free_ev):
    w = sj.filters.free_weights_from(None, 16)
    cases = {
        "shape": (np.zeros((15, 81)), r"filter\.weights: expected shape \(16, 81\).*\(15, 81\)"),
        "columns": (np.zeros((16, 80)), r"expected shape \(16, 81\)"),
        "ragged": ([[0.0] * 81] * 15 + [[0.0] * 80], r"row 15 must be 81 numbers"),
        "nan": (np.where(np.arange(81) == 7, np.nan, w), r"filter\.weights\[0\]\[7\] is not fin"),
    }
    for bad, match in cases.values():
        with pytest.raises(ValueError, match=match) as info:
            sj.evaluate("PS", 16, LIGHTS, refl, filter={"kind": "free", "weights": bad})
        assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match=r"filter\.reflectances\.weights\[2\]\[3\]"):
        bad = w.copy()
        bad[2, 3] = np.inf
        sj.evaluate(
            "PS", 16, LIGHTS, refl, filter={"reflectances": {"kind": "free", "weights": bad}}
        )
    with pytest.raises(ValueError, match=r"only 'weights'.*\['radius'\]"):
        sj.evaluate("PS", 16, LIGHTS, refl, filter={"kind": "free", "weights": w, "radius": 1})
    with pytest.raises(ValueError, match=r"needs 'weights'"):
        sj.evaluate("PS", 16, LIGHTS, refl, filter={"kind": "free"})
    # the Evaluator checks before compiling anything
    traces = sj.evaluation.delta_e_traces()
    with pytest.raises(ValueError, match=r"filter\.weights\[1\]\[2\] is not finite"):
        bad = w.copy()
        bad[1, 2] = np.nan
        free_ev.delta_e({"weights": bad})
    with pytest.raises(ValueError, match=r"expected shape \(16, 81\)"):
        free_ev.delta_e({"weights": w[:8]})
    with pytest.raises(ValueError, match=r"free filter's weights are its matrix"):
        PointSampling(16, filter="free", weights="integrated")
    assert sj.evaluation.delta_e_traces() == traces


def test_batch_of_matrices_is_each_matrix(free_ev):
    base = sj.filters.free_weights_from("lanczos", 16, {"radius": 1.5, "tau": 2.0})
    ws = np.stack([base, 0.9 * base, base + 0.002])
    means = np.asarray(free_ev.batch({"weights": ws}))
    one = [float(free_ev.delta_e({"weights": w}).mean()) for w in ws]
    np.testing.assert_allclose(means, one, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=r"tune_free"):
        sj.solvers.Objective(free_ev, ("radius",), {"radius": (0.5, 2.0)})
