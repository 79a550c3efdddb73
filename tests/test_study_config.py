"""Study config schema: strict validation, parameter grids, cartesian expansion, hashing."""

from __future__ import annotations

import copy
import sys
import types

import pytest

from spectral_jax.study import ConfigError, config_hash, expand_scenarios, validate_config
from spectral_jax.study._values import grid_values
from spectral_jax.study.config import load_config
from spectral_jax.study.scenarios import count_scenarios, plan_groups

BASE = {
    "name": "t",
    "reflectances": "ohta24",
    "illuminants": {"NF": ["A"], "F": ["FL2", "FL11"]},
    "scenarios": [{"name": "plain", "method": "PS", "samples": 8}],
}


def cfg(**changes):
    c = copy.deepcopy(BASE)
    c.update(changes)
    return c


def scen(**fields):
    return cfg(scenarios=[{"name": "s", "method": "PS", "samples": 8, **fields}])


def error(raw, tmp_path=None) -> str:
    with pytest.raises(ConfigError) as e:
        validate_config(raw, tmp_path or ".")
    msg = str(e.value)
    assert "\n" not in msg
    return msg


def test_minimal_config_resolves_defaults():
    c = validate_config(BASE)
    assert c["white"] == "reference" and c["chunk"] == 64 and c["batch_size"] == 256
    assert c["reflectances"] == [{"name": "ohta24", "source": "ohta24"}]
    assert c["scenarios"][0]["method"] == ["PS"] and c["scenarios"][0]["samples"] == [8]


def test_unknown_keys_name_the_closest_valid_key():
    msg = error({**cfg(), "scenarois": []})
    assert "'scenarois'" in msg and "did you mean 'scenarios'" in msg
    msg = error(scen(sample=8))
    assert "scenarios[0]" in msg and "'sample'" in msg and "did you mean 'samples'" in msg
    msg = error(scen(filter={"kind": "box", "extent": 3, "extnt": 5}))
    assert "scenarios[0].filter" in msg and "did you mean 'extent'" in msg


def test_wrong_types():
    assert "scenarios[0].samples: expected a positive integer" in error(scen(samples="eight"))
    assert "scenarios[0].samples[1]" in error(scen(samples=[8, 2.5]))
    assert "name: expected a string" in error(cfg(name=3))
    assert "scenarios: expected a list" in error(cfg(scenarios={"a": 1}))
    assert "scenarios[0].filter.b" in error(
        scen(filter={"kind": "mitchell", "extent": 5, "b": "x"})
    )
    assert "scenarios[0].basis" in error(
        cfg(scenarios=[{"name": "c", "method": "CS", "samples": 5, "basis": 3}])
    )


def test_unknown_names_list_the_valid_ones():
    msg = error(cfg(illuminants={"F": ["FL2", "FL99"]}))
    assert "illuminants.F[1]" in msg and "'FL99'" in msg and "FL11" in msg and "D65" in msg
    msg = error(cfg(reflectances="ohta25"))
    assert "did you mean 'ohta24'" in msg and "builtin" in msg and "cie2017" in msg
    msg = error(scen(filter={"kind": "mitchel", "extent": 5}))
    assert msg.startswith("scenarios[0].filter.kind: unknown filter 'mitchel'")
    assert "did you mean 'mitchell'" in msg and "box, tent, welch" in msg
    assert "did you mean 'PS'" in error(scen(method="PZ"))
    assert "valid: reference, represented" in error(cfg(white="refrence"))
    assert "did you mean 'interpolants'" in error(scen(product="interpolant"))


def test_bad_grid_specs():
    assert "[start, stop, step]" in error(scen(samples={"grid": [4, 8]}))
    assert "does not lead" in error(scen(samples={"grid": [8, 4, 2]}))
    assert "does not lead" in error(scen(samples={"grid": [4, 8, 0]}))
    assert "unknown key 'grd'" in error(scen(samples={"grd": [4, 8, 2]}))
    assert "over the cap 100,000" in error(
        scen(filter={"kind": "box", "radius": {"grid": [1, 1e6, 1e-3]}})
    )


def test_grid_values_inclusive_and_round_off_free():
    b = grid_values([-3, 3, 0.2], "b")
    assert len(b) == 31 and b[0] == -3.0 and b[-1] == 3.0 and -1.0 in b and 0.0 in b
    assert all(str(v) == f"{v:.1f}" for v in b)
    a = grid_values([0.05, 5, 0.05], "alpha")
    assert len(a) == 100 and a[-1] == 5.0 and a[1] == 0.1
    assert grid_values([3, 21, 2], "e") == [float(e) for e in range(3, 22, 2)]


def test_other_scalar_checks():
    assert "exactly one of 'extent'" in error(
        scen(filter={"kind": "box", "extent": 3, "radius": 1.5})
    )
    assert "exactly one of 'extent'" in error(scen(filter={"kind": "box"}))
    assert "must be > 0" in error(scen(filter={"kind": "box", "radius": 0}))
    assert "missing 'kind'" in error(scen(filter={"radius": 1}))
    assert "point sampling only" in error(
        cfg(
            scenarios=[
                {
                    "name": "x",
                    "method": ["PS", "RS"],
                    "samples": 8,
                    "filter": {"kind": "box", "radius": 1},
                }
            ]
        )
    )
    assert "none of the kinds ['box'] takes 'tau'" in error(
        scen(filter={"kind": "box", "radius": 1, "tau": 2})
    )
    assert "none of the methods ['PS'] takes 'basis'" in error(scen(basis="cosine"))
    assert "used by an earlier scenario" in error(
        cfg(
            scenarios=[
                {"name": "a", "method": "PS", "samples": 8},
                {"name": "a", "method": "RS", "samples": 8},
            ]
        )
    )
    assert "missing required key 'samples'" in error(cfg(scenarios=[{"name": "a", "method": "PS"}]))
    assert "scenarios[0] (PS1)" in error(scen(samples=1))


def test_expansion_counts_and_names():
    c = validate_config(
        cfg(
            scenarios=[
                {
                    "name": "point sampling",
                    "method": ["PS", "RS", "RE"],
                    "samples": [8, 16, 32],
                    "threshold": [0.2, 0.3],
                },
                {
                    "name": "composite",
                    "method": "CS",
                    "samples": [5, 7],
                    "basis": ["cosine", "fourier"],
                },
                {
                    "name": "filtered",
                    "method": "PS",
                    "samples": [4, 16],
                    "product": "samples",
                    "edge": "zero",
                    "filter": {
                        "kind": ["mitchell", "lanczos", "box", "gaussian"],
                        "extent": {"grid": [3, 7, 2]},
                        "b": [-1, 0, 1],
                        "c": [0.5, 0.25],
                        "tau": [1, 2],
                    },
                },
            ]
        )
    )
    scenarios = expand_scenarios(c)
    by_entry = {
        e: [s for s in scenarios if s.entry == e]
        for e in ("point sampling", "composite", "filtered")
    }
    # threshold applies to RE only: PS and RS are not multiplied by it
    assert len(by_entry["point sampling"]) == 3 + 3 + 3 * 2
    assert len(by_entry["composite"]) == 4
    # per N: mitchell 3 extents × 3 b × 2 c, lanczos 3 × 2 tau, box 3, gaussian 3 (alpha default)
    assert len(by_entry["filtered"]) == 2 * (18 + 6 + 3 + 3)
    assert count_scenarios(c) == len(scenarios)
    names = [s.name for s in scenarios]
    assert len(set(names)) == len(names)
    assert "point sampling/PS8" in names and "point sampling/RE16/threshold=0.3" in names
    assert "composite/CS5/basis=fourier" in names
    # extent e → r = 2.5 · e / Δ_N (SPEC §4): PS16 e=5 → 0.46875, PS4 e=3 → 0.05625, e=7 → 0.13125
    assert "filtered/PS16/mitchell/r=0.46875,b=-1,c=0.5" in names
    assert "filtered/PS4/lanczos/r=0.13125,tau=2" in names and "filtered/PS4/box/r=0.05625" in names
    assert "filtered/PS4/gaussian/r=0.05625,alpha=1" in names
    s = next(s for s in scenarios if s.name == "filtered/PS16/mitchell/r=0.46875,b=-1,c=0.5")
    assert s.params == (("radius", 0.46875), ("b", -1.0), ("c", 0.5))
    assert s.params_dict() == {
        "product": "samples",
        "edge": "zero",
        "radius": 0.46875,
        "b": -1.0,
        "c": 0.5,
    }


def test_groups_share_representation_and_label():
    c = validate_config(
        cfg(
            scenarios=[
                {
                    "name": "f",
                    "method": "PS",
                    "samples": [8, 16],
                    "filter": {"kind": ["mitchell", "tent"], "extent": [3, 5], "b": [0, 1]},
                },
                {"name": "p", "method": "PS", "samples": 8},
                {"name": "q", "method": "PS", "samples": 8},
            ]
        )
    )
    groups = plan_groups(expand_scenarios(c), c)
    # (mitchell, tent) × (8, 16) filtered + one unfiltered PS8 (shared by p and q), × 2 labels
    assert len(groups) == 2 * 5
    sizes = sorted(len(g.scenarios) for g in groups if g.label == "NF")
    assert sizes == [2, 2, 2, 4, 4]
    shared = next(g for g in groups if g.label == "NF" and g.scenarios[0].filter is None)
    assert len(shared.unique_params) == 1  # evaluated once for both names


def test_config_hash_stable_and_sensitive():
    a = validate_config(cfg())
    assert config_hash(a) == config_hash(validate_config(cfg()))
    assert config_hash(a) == config_hash(validate_config(cfg(chunk=8, batch_size=2)))
    assert config_hash(a) != config_hash(validate_config(cfg(white="represented")))


def test_yaml_file_and_csv_path_relative_to_it(tmp_path):
    from spectral_jax.datasets import reflectances

    labels, arr = reflectances("ohta24")
    (tmp_path / "data").mkdir()
    lines = ["wavelength," + ",".join(f"s{i}" for i in range(3))]
    lines += [f"{380 + 5 * j}," + ",".join(str(arr[i, j]) for i in range(3)) for j in range(81)]
    (tmp_path / "data" / "mine.csv").write_text("\n".join(lines) + "\n")
    (tmp_path / "c.yaml").write_text(
        "name: y\nreflectances: [data/mine.csv, ohta24]\nilluminants: {F: [FL2]}\n"
        "scenarios:\n  - {name: a, method: PS, samples: 8}\n"
    )
    c = load_config(tmp_path / "c.yaml")
    assert [r["name"] for r in c["reflectances"]] == ["mine", "ohta24"]
    assert c["reflectances"][0]["source"] == str((tmp_path / "data" / "mine.csv").resolve())
    assert len(c["reflectances"][0]["sha256"]) == 64
    assert "CSV file not found" in error(cfg(reflectances="nope.csv"), tmp_path)
    (tmp_path / "bad.yaml").write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match="invalid YAML"):
        load_config(tmp_path / "bad.yaml")


def test_optimise_section_delegates(monkeypatch):
    def validate_optimise(section, where="optimise"):
        if "solver" not in section:
            raise ConfigError(f"{where}: missing 'solver'")
        return {**section, "validated": True}

    fake = types.ModuleType("spectral_jax.study.optimise")
    fake.validate_optimise = validate_optimise
    monkeypatch.setitem(sys.modules, "spectral_jax.study.optimise", fake)
    assert validate_config(cfg(optimise={"solver": "x"}))["optimise"]["validated"]
    assert "optimise: missing 'solver'" in error(cfg(optimise={"s": 1}))


def test_review_holes_are_closed(tmp_path):
    """NaN/inf values, radii beyond the grid's reach, duplicate expansions and duplicate
    YAML keys are config errors naming the key; errors from a file name the file."""
    from spectral_jax.study.config import load_config

    def scen(**filt):
        return {"name": "s", "method": "PS", "samples": 16, "filter": {"kind": "tent", **filt}}

    base = {"name": "x", "reflectances": "ohta24", "illuminants": {"F": ["FL2"]}}
    with pytest.raises(ConfigError, match=r"scenarios\[0\].filter.radius: values must be finite"):
        validate_config({**base, "scenarios": [scen(radius=float("nan"))]})
    with pytest.raises(ConfigError, match="exceeds max_radius 12"):  # PS16: 2.5·131/26.67 = 12.3
        validate_config({**base, "scenarios": [scen(extent=131)]})
    validate_config({**base, "scenarios": [scen(extent=127)]})  # r = 11.9: inside the reach
    twice = {
        "name": "s",
        "method": "PS",
        "samples": 16,
        "filter": [{"kind": "tent", "radius": 2}] * 2,
    }
    with pytest.raises(ConfigError, match="expanded twice"):
        validate_config({**base, "scenarios": [twice]})
    path = tmp_path / "dup.yaml"
    path.write_text("name: x\nname: y\nilluminants: {F: [FL2]}\nscenarios: []\n")
    with pytest.raises(
        ConfigError, match=r"dup.yaml: invalid YAML \(line 2\): duplicate key 'name'"
    ):
        load_config(path)
    path.write_text(
        "name: x\nilluminants: {F: [FL22]}\nscenarios: [{name: a, method: PS, samples: 8}]\n"
    )
    with pytest.raises(ConfigError, match=r"dup.yaml: illuminants.F\[0\]: unknown illuminant"):
        load_config(path)
