"""Every size and count is capped once, before work, in the config schema and the Python
API alike; YAML that would expand or nest without bound is refused while it is composed;
spectra whose finite values overflow the computation are refused by name."""

from __future__ import annotations

import time

import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.cli import main

BASE = """\
name: caps
reflectances: ohta24
illuminants:
  F: [FL2]
scenarios:
  - {name: p, method: PS, samples: 8}
"""
BOMB = "".join(
    f"{b}: &{b} [{', '.join([f'*{a}'] * 9)}]\n" for a, b in zip("abcdefgh", "bcdefghi", strict=True)
)
BOMB = 'a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n' + BOMB


def _run(tmp_path, capsys, text: str, name: str = "c"):
    p = tmp_path / f"{name}.yaml"
    p.write_text(text)
    out = tmp_path / f"out_{name}"
    t0 = time.perf_counter()
    code = main(["run", str(p), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert not out.exists(), "nothing may be written before the config passes"
    return code, err, time.perf_counter() - t0


def _one_line(err: str) -> bool:
    return err.count("\n") == 0 and "Traceback" not in err and err.startswith("spectral-jax:")


CONFIG_CASES = {
    "render_samples": (
        BASE + "render:\n  reflectances: ohta24\n  illuminants: [FL2]\n"
        "  representations: [{method: PS, samples: 5000}]\n",
        "render.representations[0].samples: asks for 5,000",
    ),
    "chunk": (BASE + "chunk: 1000000000\n", "chunk: asks for 1,000,000,000"),
    "starts": (
        BASE + "optimise:\n  filters: {mitchell: {}}\n  starts: 1000000000\n",
        "optimise.starts: asks for 1,000,000,000",
    ),
    "screen": (
        BASE + "optimise:\n  filters: {mitchell: {}}\n  screen: 1000000000\n",
        "optimise.screen: asks for 1,000,000,000",
    ),
    "seed": (
        BASE + "optimise:\n  filters: {mitchell: {}}\n  seed: 1.0e+30\n",
        "optimise.seed: expected an integer seed in [0, 4,294,967,295]",
    ),
    "samples_1e300": (
        BASE.replace("samples: 8", "samples: 1.0e+300"),
        "samples: asks for 1e+300",
    ),
    "alias_bomb": (
        "x: {"
        + BOMB.replace("\n", ", ").rstrip(", ")
        + "}\n"
        + BASE.replace("name: caps", "name: caps\ndescription: *i"),
        "nodes with aliases expanded, over the cap",
    ),
    "alias_bomb_chunk": (
        BASE + "x: {" + BOMB.replace("\n", ", ").rstrip(", ") + "}\nchunk: *i\n",
        "nodes with aliases expanded, over the cap",
    ),
    "deep_flow": (BASE + "description: " + "[" * 20000 + "]" * 20000 + "\n", "nested deeper"),
    "deep_block": (
        BASE + "description:\n  " + "- " * 5000 + "x\n",  # block sequences, 5,000 deep
        "nested deeper",
    ),
    "list_key": (BASE + "? [a, b]\n: 1\n", "a list as a mapping key"),
    "mapping_key": (BASE + "? {a: 1}\n: 1\n", "a mapping as a mapping key"),
    "recursive_alias": (BASE + "description: &r [*r]\n", "refers to a node that contains it"),
}


@pytest.mark.parametrize("case", sorted(CONFIG_CASES))
def test_config_caps_refused_before_work(tmp_path, capsys, case):
    text, expect = CONFIG_CASES[case]
    code, err, seconds = _run(tmp_path, capsys, text, case)
    assert code == 2 and _one_line(err) and expect in err, (case, err)
    assert seconds < 5, (case, seconds)
    assert len(err) < 600, "no 300-digit numbers, no dumped structure"


def test_yaml_merge_keys_are_yaml_not_errors(tmp_path):
    from spectral_jax.study import load_config

    p = tmp_path / "merge.yaml"
    p.write_text(
        BASE.replace(
            "  - {name: p, method: PS, samples: 8}",
            "  - &base {name: p, method: PS, samples: 8}\n  - {<<: *base, name: q, samples: 16}",
        )
    )
    cfg = load_config(p)
    assert [s.name for s in cfg.scenarios] == ["p", "q"]
    assert "16" in str(cfg.scenarios[1].samples) and "8" in str(cfg.scenarios[0].samples)


def test_python_api_sizes_are_capped_before_allocation():
    t0 = time.perf_counter()
    for method, n in (("PS", 10**7), ("RS", 100_000), ("CS", 5000), ("PS", 1e300)):
        with pytest.raises(ValueError, match="samples: asks for"):
            sj.evaluate(method, n, ["A"], "ohta24")
    with pytest.raises(ValueError, match="samples must be an integer"):
        sj.representation("PS", float("inf"))
    ev = sj.Evaluator(sj.representation("PS", 8, filter="tent"), ["FL2"], "ohta24")
    with pytest.raises(ValueError, match="chunk: asks for 1,000,000,000"):
        ev.batch({"radius": np.array([1.0, 2.0])}, chunk=10**9)
    assert time.perf_counter() - t0 < 30
    from spectral_jax._limits import override_limits

    with override_limits(samples=8192):  # a user who means it raises the cap
        assert sj.representation("PS", 5000).samples == 5000


def test_choose_candidates_capped(capsys):
    for cands in ("PS99999999", "RS100000"):
        code = main(["choose", "--illuminants", "FL2", "--budget", "1", "--candidates", cands])
        err = capsys.readouterr().err.strip()
        assert code == 2 and _one_line(err) and "samples: asks for" in err, err


@pytest.mark.parametrize(
    "dtype, value", [(np.float32, 1e38), (np.float64, 1e300), (np.float64, 1e31)]
)
def test_spectra_that_overflow_the_computation_are_refused(dtype, value):
    big = np.full((2, 81), value, dtype)
    with pytest.raises(ValueError, match=r"reflectances: row 0 holds .* beyond ±1e\+30"):
        sj.evaluate("PS", 8, ["A"], big)
    with pytest.raises(ValueError, match=r"illuminants: row 0 holds .* beyond ±1e\+30"):
        sj.evaluate("PS", 8, big[:1], "ohta24")


def test_api_inputs_of_the_wrong_kind_are_value_errors():
    for bad in (np.ones((2, 81), complex), np.array([[1, 2], [3]], dtype=object)):
        with pytest.raises(ValueError, match="reflectances"):
            sj.evaluate("PS", 8, ["A"], bad)
    with pytest.raises(ValueError, match="illuminants: not an array of numbers"):
        sj.evaluate("PS", 8, ["A", np.ones(81)], "ohta24")


def test_limit_values_that_are_not_counts(tmp_path, capsys):
    p = tmp_path / "c.yaml"
    p.write_text(BASE)
    for item, expect in (
        ("scenarios=0.5", "expected a count ≥ 1, got 0.5"),
        ("x=1", "unknown key"),
    ):
        code = main(["run", str(p), "--out", str(tmp_path / "o"), "--limit", item])
        err = capsys.readouterr().err.strip()
        assert code == 2 and _one_line(err) and expect in err, err
    code = main(["run", str(p), "--out", str(tmp_path / "o"), "--limit", "config_bytes=1e300"])
    assert code == 0, capsys.readouterr().err  # a huge cap is a cap, not an OverflowError


def test_batch_shapes_are_value_errors():
    ev = sj.Evaluator(sj.representation("PS", 8, filter="tent"), ["FL2"], "ohta24")
    for params, expect in (
        ({"radius": np.array([])}, "empty parameter arrays"),
        ({"radius": np.ones((2, 2))}, "'radius' must have 1 dimension"),
        ({"radius": np.float64(1.0)}, "'radius' must have 1 dimension"),
    ):
        with pytest.raises(ValueError, match=expect):
            ev.batch(params)
