"""A number is a number: the Python API refuses strings, booleans, complex, object and
wrongly shaped filter parameters with one ValueError naming the parameter (a string
``radius`` used to be accepted while a string ``b`` was a TypeError)."""

from __future__ import annotations

import numpy as np
import pytest

import spectral_jax as sj

BAD_VALUES = [
    ("b", "0.3", r"parameter b: expected a real number, got '0\.3'"),
    ("radius", "2.0", r"parameter radius: expected a real number, got '2\.0'"),
    ("radius", True, r"parameter radius: expected a real number, got True"),
    ("radius", 2 + 1j, r"parameter radius: expected real numbers, got complex"),
    ("radius", np.array(2.0, dtype=object), r"parameter radius: .* dtype object"),
    ("radius", np.ones((2, 2)), r"parameter radius: expected a scalar, got shape \(2, 2\)"),
    ("c", [0.5, 0.5], r"parameter c: expected a scalar, got shape \(2,\)"),
    ("extent", "3", r"parameter extent: expected a real number"),
]


@pytest.mark.parametrize(("name", "value", "expect"), BAD_VALUES)
def test_filter_parameters_that_are_not_real_scalars(name, value, expect):
    f = {"kind": "mitchell", "radius": 2.0, "b": 0.3, "c": 0.5}
    if name == "extent":
        del f["radius"]
    f[name] = value
    with pytest.raises(ValueError, match=expect) as info:
        sj.evaluate("PS", 8, ["A"], "ohta24", filter=f)
    assert "\n" not in str(info.value)


def test_evaluator_parameters_that_are_not_numbers():
    ev = sj.Evaluator(sj.representation("PS", 8, filter="tent"), ["FL2"], "ohta24")
    for value in ("2.0", np.array(["2.0"]), np.array([2.0], dtype=object), np.array([True])):
        with pytest.raises(ValueError, match="parameter 'radius': expected real"):
            ev.batch({"radius": value if np.ndim(value) else np.array([value])})
    with pytest.raises(ValueError, match="parameter 'radius': expected real"):
        ev.delta_e({"radius": "2.0"})


@pytest.mark.parametrize(
    ("f", "x", "expect"),
    [
        ({"kind": "tent"}, -1.0, r"tent radius=-1 is outside its domain"),
        ({"kind": "tent"}, 1e-3, r"PS8 needs radius > 0\.0375"),
    ],
)
def test_out_of_domain_under_grad_is_one_value_error(f, x, expect):
    """``jax.grad`` outside ``jit``: the tracer holds its value, checked on the host before
    any program runs (was a logged traceback and 'INTERNAL: CpuCallback error')."""
    import jax
    import jax.numpy as jnp

    def loss(r):
        return jnp.mean(sj.evaluate("PS", 8, ["A"], "ohta24", filter={**f, "radius": r}))

    with pytest.raises(ValueError, match=expect) as info:
        jax.grad(loss)(x)
    assert "\n" not in str(info.value)
