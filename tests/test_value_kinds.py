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


def test_out_of_domain_inside_jit_and_vmap_is_nan_and_one_warning():
    """Inside a compiled program the value is abstract: that set's result and gradient are
    NaN and one FilterDomainWarning line names the parameter (was equinox.error_if: a logged
    traceback and 'INTERNAL: CpuCallback error'); a defined set of the same batch keeps a
    finite value and gradient. One program: jit of vmap of grad."""
    import jax
    import jax.numpy as jnp

    def loss(r):
        return jnp.mean(sj.evaluate("PS", 8, ["A"], "ohta24", filter={"kind": "tent", "radius": r}))

    with pytest.warns(sj.filters.FilterDomainWarning) as seen:
        v, g = jax.jit(jax.vmap(jax.value_and_grad(loss)))(jnp.array([2.0, -1.0, 40.0]))
        v, g = np.asarray(v), np.asarray(g)
    messages = {str(w.message) for w in seen}
    assert len(messages) == 1, messages  # one line, however many matrices met it
    (msg,) = messages
    assert "\n" not in msg and "tent radius=-1 is outside its domain" in msg and "NaN" in msg
    assert np.all(np.isnan(v[1:])) and np.all(np.isnan(g[1:]))
    assert 0 < v[0] < 50 and np.isfinite(g[0]) and g[0] != 0


# -- YAML: numbers per YAML 1.2, booleans never numbers, huge values shown compactly ------

BASE = """\
name: h
reflectances: ohta24
illuminants:
  F: [FL2]
scenarios:
  - {name: s, method: PS, samples: 16, filter: {kind: tent, radius: [1.0, 2.0]}}
"""
RENDER = """\
name: r
illuminants:
  F: [FL2]
render:
  reflectances: ohta24
  illuminants: [FL2]
  products: [interpolants]
  spp: 64
  seeds: [0]
  representations: [{method: PS, samples: 16, filter: {kind: tent, radius: RADIUS}}]
"""
OPT = BASE + "optimise:\n  filters: {mitchell: {tune: [radius, b], bounds: {b: [0, HI]}}}\n"
BIG = "1" + "0" * 300


def _load(tmp_path, text: str):
    from spectral_jax.study import load_config

    p = tmp_path / "c.yaml"
    p.write_text(text)
    return load_config(p)


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        (RENDER.replace("RADIUS", "true"), r"render\.representations\[0\]: .*radius: .* got True"),
        (BASE.replace("[1.0, 2.0]", "1_0"), r"scenarios\[0\]\.filter\.radius: .*'1_0'.*write 10"),
        (BASE.replace("[1.0, 2.0]", "1:30"), r"scenarios\[0\]\.filter\.radius: .*'1:30'"),
        (BASE.replace("samples: 16", "samples: 1_6"), r"scenarios\[0\]\.samples: .*'1_6'"),
        (BASE + "chunk: 6_4\n", r"chunk: expected an integer ≥ 1, got '6_4'"),
        (OPT.replace("HI", "true"), r"optimise\.filters\.mitchell\.bounds\.b: .* got True"),
        (BASE.replace("samples: 16", f"samples: -{BIG}"), r"samples: .* got int -1e\+300$"),
        (BASE + f"optimise:\n  filters: {{mitchell: {{}}}}\n  seed: {BIG}\n", r"got 1e\+300$"),
        (OPT.replace("HI", BIG), r"bounds\.b: mitchell b=1e\+300 is outside its domain"),
        (BASE + f"chunk: {'9' * 5000}\n", r"YAML \(line 7\): a 5,000-digit integer"),
    ],
)
def test_config_numbers_are_numbers(tmp_path, text, expect):
    from spectral_jax.study import ConfigError

    with pytest.raises(ConfigError, match=expect) as info:
        _load(tmp_path, text)
    message = str(info.value)
    assert "\n" not in message and len(message) < 300, message


def test_yaml_12_numbers(tmp_path):
    """``010`` is ten (YAML 1.1: octal eight), ``0x10`` sixteen, ``1e-4`` a number (YAML
    1.1: text)."""
    config = _load(tmp_path, BASE.replace("samples: 16", "samples: 010"))
    assert {s.samples for s in config.scenarios} == {(10,)}
    config = _load(tmp_path, BASE.replace("samples: 16", "samples: 0x10"))
    assert {s.samples for s in config.scenarios} == {(16,)}
    text = (
        BASE
        + "optimise:\n  filters: {gaussian: {tune: [radius, alpha], bounds: {alpha: [1e-4, 1]}}}\n"
    )
    config = _load(tmp_path, text)
    assert config.optimise.filters["gaussian"].bounds["alpha"][0] == pytest.approx(1e-4)
