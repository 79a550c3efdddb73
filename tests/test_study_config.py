"""Study config schema: strict validation, parameter grids, cartesian expansion, hashing."""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path

import pytest

from spectral_jax.filters import Mitchell
from spectral_jax.study import ConfigError, config_hash, expand_scenarios, validate_config
from spectral_jax.study._schema import FrozenDict, OptimiseSection, ReflectanceSource
from spectral_jax.study._values import grid_values
from spectral_jax.study.config import load_config
from spectral_jax.study.scenarios import count_scenarios, plan_groups

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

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
    assert c.white == "reference" and c.chunk == 64 and c.batch_size == 256
    assert c.reflectances == (ReflectanceSource("ohta24", "ohta24"),)
    assert c.scenarios[0].methods == ("PS",) and c.scenarios[0].samples == (8,)
    assert c.to_dict()["reflectances"] == [{"name": "ohta24", "source": "ohta24"}]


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
    assert s.params == Mitchell(radius=0.46875, b=-1.0, c=0.5)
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
    assert c.set_names == ["mine", "ohta24"]
    assert c.reflectances[0].source == str((tmp_path / "data" / "mine.csv").resolve())
    assert len(c.reflectances[0].sha256) == 64
    assert "CSV file not found" in error(cfg(reflectances="nope.csv"), tmp_path)
    (tmp_path / "bad.yaml").write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match="invalid YAML"):
        load_config(tmp_path / "bad.yaml")


def test_optimise_section_is_validated_once_into_the_typed_config():
    """The section arrives typed (its errors named under ``optimise``); the runner and
    run_optimise take it as it is, and its to_dict() validates again to an equal section."""
    from spectral_jax.study._optimise_schema import validate_optimise

    c = validate_config(cfg(optimise={"samples": 8, "filters": {"lanczos": None}}))
    assert isinstance(c.optimise, OptimiseSection)
    lanczos = c.optimise.filters["lanczos"]
    assert lanczos.tune == ("radius", "tau") and lanczos.bounds["tau"] == (0.05, 5.0)
    assert validate_optimise(c.optimise.to_dict()) == c.optimise
    assert "optimise: unknown key 'solver'; did you mean 'solvers'" in error(
        cfg(optimise={"filters": {"tent": None}, "solver": "x"})
    )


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


#: config hashes computed by the dict-based validator (commit 2fc6687), before the config
#: became typed: run directories resume by them, so the typed config must reproduce them.
#: (The generalise configs are left out: their hash holds the CSV's absolute path.)
SHIPPED_HASHES = {
    "quickstart.yaml": "daeff93ca00e8382a82dddaad12290cc6dfac8819a32942bdfae72b063070215",
    "thesis_methods.yaml": "26021af8d5ea53c80a6d75e14536f1023a5723d2bd71b66155eb0a5edd0f8130",
    "thesis_filters.yaml": "74a358ffe3db9e01496703f15164d0a0969089ddbbcf2a108f005fa7a5f533cc",
    "optimise_per_illuminant.yaml": (
        "22fd29949bcadf81435be55850e3cb4e8def66f3f6ae183f54e6ca1483a95bc2"
    ),
    # its lanczos_integrated entry gained starts: 24 (issue 23: the better basin)
    "optimise_beyond.yaml": "85e22a93d23f6bbdb12871fd1980d6183c0330ee6211fa3b1a8cda2cc87308fb",
}
RICH = {
    "name": "rich",
    "description": "every branch of the resolved form",
    "reflectances": ["ohta24", "builtin"],
    "illuminants": {"F": ["FL2", "FL11"], "NF": "A"},
    "white": "represented",
    "chunk": 8,
    "limits": {"scenarios": 1000},
    "scenarios": [
        {
            "name": "p",
            "method": ["PS", "RE"],
            "samples": {"grid": [8, 16, 8]},
            "threshold": [0.2, 0.3],
            "white": ["reference", "represented"],
        },
        {"name": "c", "method": "cs", "samples": 7, "basis": ["fourier"], "spikes": False},
        {
            "name": "f",
            "method": "PS",
            "samples": [4, 16],
            "edge": "renormalize",
            "product": "interpolants",
            "max_radius": 6,
            "filter": [
                {"kind": ["mitchell", "tent"], "extent": [3, 5], "b": {"grid": [-1, 1, 0.5]}},
                {"kind": "lanczos", "radius": [1.5, 2], "tau": 3},
            ],
        },
        {"name": "l", "method": "LIN", "samples": 6, "fit": "reflectances"},
    ],
    "optimise": {
        "samples": [8, 16],
        "product": "interpolants",
        "edge": "renormalize",
        "filters": {
            "mitchell": {
                "tune": ["radius", "b"],
                "bounds": {"b": [-2, 2]},
                "start": {"b": 0.5},
                "fixed": {"c": 0.25},
            },
            "gaussian": None,
            "sep": {"illuminants": {"kind": "mitchell"}, "reflectances": "none"},
            "lw": {
                "kind": "tent",
                "wavelengths": "learned",
                "endpoints": "free",
                "bounds": {"wavelengths": [-2, 2]},
            },
        },
        "per": ["label", "illuminant"],
        "solvers": ["scipy-lbfgsb", "grid"],
        "starts": 3,
        "seed": 2,
        "max_steps": 50,
        "rtol": 1e-5,
        "atol": 1e-7,
        "gtol": 1e-5,
        "screen": 2,
        "tail": {"kind": "lse", "weight": 0.5},
        "grid": {"extent": [3, 9, 2], "b": {"values": [-1, 0, 1]}, "alpha": [0.5, 1.0]},
        "heatmap": True,
        "generalise": {"train": "ohta24", "test": "cie2017"},
    },
}

RICH_HASH = "61be0a6007e05b255b4602061ca16882fcdd54872e3518f3879e660e3c0ff1fe"


@pytest.mark.parametrize("name", sorted(SHIPPED_HASHES))
def test_typed_config_hashes_as_the_dict_config_did(name):
    c = load_config(CONFIGS / name)
    assert config_hash(c) == SHIPPED_HASHES[name]
    assert config_hash(c) == config_hash(c.to_dict())  # the hash is of the canonical form


def test_every_branch_of_the_resolved_form_hashes_as_before():
    """Options, white lists, several filters (extent and radius), every optimise knob
    (a beyond entry with separate filters, learned free ends, tail, the three grid forms,
    heatmap: true, generalise), limits: the same hash as the dict-based validator gave."""
    c = validate_config(RICH)
    assert config_hash(c) == RICH_HASH
    assert dict(c.limits)["scenarios"] == 1000  # an execution key: in to_dict, not hashed
    assert json.loads(json.dumps(c.to_dict()))["limits"]["scenarios"] == 1000


def test_typed_config_is_frozen_and_hashable():
    c = validate_config(RICH)
    scen, filt = c.scenarios[2], c.scenarios[2].filters[0]
    tuned = c.optimise.filters["mitchell"]
    for obj, field in [
        (c, "white"),
        (scen, "samples"),
        (filt, "kinds"),
        (c.optimise, "starts"),
        (tuned, "bounds"),
        (c.optimise.filters["sep"], "separate"),
        (c.reflectances[0], "source"),
    ]:
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, field, None)
    with pytest.raises(TypeError):
        c.illuminants["F"] = ("FL2",)  # a FrozenDict: no item assignment
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.illuminants._map = {}
    assert isinstance(c.illuminants, FrozenDict) and c.illuminants["NF"] == ("A",)
    assert all(isinstance(v, tuple) for v in (scen.methods, scen.samples, filt.kinds, tuned.tune))
    assert hash(scen) == hash(validate_config(RICH).scenarios[2])  # equal configs, equal hash
    # the extents stay extents; the radius per N comes from the entry (SPEC §4)
    assert filt.params["extent"] == (3.0, 5.0) and filt.radii(16) == (0.28125, 0.46875)


def test_every_layer_takes_the_typed_config():
    """Expansion, counting, grouping and the optimise tables read the typed objects as they
    are; nothing re-validates or re-merges defaults."""
    from spectral_jax.study._optimise_tables import side_by_side_table

    c = validate_config(RICH)
    scenarios = expand_scenarios(c)
    assert count_scenarios(c) == count_scenarios(c.scenarios) == len(scenarios)
    groups = plan_groups(scenarios, c)
    assert {g.set_name for g in groups} == {"ohta24", "builtin"}
    names = [s.name for s in scenarios]
    assert "f/PS16/lanczos/r=1.5,tau=3" in names and "f/PS4/tent/r=0.05625" in names
    assert "p/RE16/threshold=0.3,white=represented" in names
    text = side_by_side_table(c.optimise, "mitchell", 16, [])
    assert text.startswith("| target |")  # the typed section straight into the tables
    assert c.optimise.grid_spec() == {
        "extent": (3.0, 9.0, 2.0),
        "b": {"values": [-1.0, 0.0, 1.0]},
        "alpha": [0.5, 1.0],
    }
