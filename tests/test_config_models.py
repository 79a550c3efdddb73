"""Every shipped config (and the test suite's RICH config) validates to the same typed config
the validator before the pydantic models gave: the same objects (repr) and the same resolved
dict, so the runner consumes the same thing and every number and config hash stay.

``tests/data/normalised_configs.json`` holds sha256 digests of both forms, captured from the
hand-written validator (commit fccb4f4) with the checkout's root and ``shared/`` folder
replaced by ``<ROOT>`` and ``<SHARED>`` (CSV paths are absolute in the resolved config)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest
from test_study_config import RICH

from spectral_jax.study import validate_config
from spectral_jax.study.config import load_config

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = json.loads((ROOT / "tests" / "data" / "normalised_configs.json").read_text())


def _digest(text: str) -> str:
    shared = ROOT.parent / "shared"  # resolved too: a shared/ that is a symbolic link
    marks = ((str(shared.resolve()), "<SHARED>"), (str(shared), "<SHARED>"), (str(ROOT), "<ROOT>"))
    for path, mark in marks:
        text = text.replace(path, mark)
    return hashlib.sha256(text.encode()).hexdigest()


def test_fixture_covers_every_shipped_config():
    assert sorted(FIXTURE) == sorted([p.name for p in (ROOT / "configs").glob("*.yaml")] + ["RICH"])


@pytest.mark.parametrize("name", sorted(FIXTURE))
def test_config_validates_to_the_same_normalised_config(name):
    munsell = ROOT.parent / "shared" / "datasets" / "munsell_matte_uef_1nm.csv.gz"
    if name != "RICH" and munsell.name in (ROOT / "configs" / name).read_text(encoding="utf-8"):
        if not munsell.is_file():
            pytest.skip(f"{name} reads {munsell}: absent (a clean clone outside the workspace)")
    c = validate_config(RICH) if name == "RICH" else load_config(ROOT / "configs" / name)
    resolved = json.dumps(c.to_dict(), sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    assert _digest(resolved) == FIXTURE[name]["dict_sha256"]
    assert _digest(repr(c)) == FIXTURE[name]["repr_sha256"]


# -- docs/config.md is checked against the models ---------------------------------------------
def _models():
    from spectral_jax.study._learned import Learned, LearnedFree, LearnedSplit
    from spectral_jax.study._models import FilterSweep, Scenario
    from spectral_jax.study._optimise_schema import (
        BeyondEntry_,
        FreeEntry_,
        GeneraliseModel,
        Grid,
        Heatmap,
        Optimise,
        Side,
        TunedEntry,
        entry_model,
    )
    from spectral_jax.study._render import RENDER_REPRESENTATIONS, Render
    from spectral_jax.study.config import Study

    entry = lambda name, spec: entry_model(spec)  # noqa: E731
    children = {  # (model, key) → the model of its value (None: its keys are data)
        (Study, "scenarios"): Scenario,
        (Study, "optimise"): Optimise,
        (Study, "render"): Render,
        (Scenario, "filter"): FilterSweep,
        (Optimise, "filters"): entry,
        (Optimise, "grid"): Grid,
        (Optimise, "heatmap"): Heatmap,
        (Optimise, "generalise"): GeneraliseModel,
        (BeyondEntry_, "illuminants"): Side,
        (BeyondEntry_, "reflectances"): Side,
        (Render, "representations"): lambda _, spec: RENDER_REPRESENTATIONS[spec["method"]],
        (Study, "learned"): Learned,
        (Learned, "train"): LearnedSplit,
        (Learned, "validation"): LearnedSplit,
        (Learned, "test"): LearnedSplit,
        (Learned, "free"): LearnedFree,
    }
    every = [Study, Scenario, FilterSweep, Optimise, TunedEntry, BeyondEntry_, FreeEntry_, Side]
    every += [Grid]
    every += [Heatmap, GeneraliseModel, Render, *RENDER_REPRESENTATIONS.values()]
    every += [Learned, LearnedSplit, LearnedFree]
    return children, every


DOCS = (ROOT / "docs" / "config.md").read_text()


def _documented_keys(model, node, children, where, out):
    """Every key of a YAML example under ``model`` (recursively), as (path, key, model)."""
    items = node if isinstance(node, list) else [node]
    for item in items:
        if not isinstance(item, dict):
            continue
        for key, value in item.items():
            if key == "...":
                continue
            out.append((where, key, model))
            child = children.get((model, key))
            if child is None or value is None:
                continue
            if not isinstance(child, type):  # keyed entries: name → the entry's model
                for name, spec in value.items() if key == "filters" else []:
                    _documented_keys(child(name, spec or {}), spec, children, f"{key}.{name}", out)
                if key == "representations":
                    for spec in value:
                        _documented_keys(child(None, spec), spec, children, key, out)
                continue
            _documented_keys(child, value, children, f"{where}.{key}", out)


def test_every_documented_key_is_a_model_field():
    """The YAML examples and the key tables of docs/config.md name only keys the models
    have, each where the models have it."""
    import re

    import yaml

    from spectral_jax.study._models import FilterSweep, Scenario
    from spectral_jax.study._optimise_schema import Optimise
    from spectral_jax.study.config import Study

    children, _ = _models()
    found = []
    for block in re.findall(r"```yaml\n(.*?)```", DOCS, re.S):
        node = yaml.safe_load(block)
        _documented_keys(Optimise if "filters" in node else Study, node, children, "", found)
    tables = {"Top level": Study, "Scenario": Scenario, "Filter": FilterSweep}
    for title, model in tables.items():
        section = DOCS.split(f"### {title}\n", 1)[1].split("\n#", 1)[0]
        for row in re.findall(r"^\| (.+?) \|", section, re.M)[2:]:
            found += [(title, key, model) for key in re.findall(r"`(\w+)`", row)]
    assert len(found) > 100
    bad = [(w, k, m.__name__) for w, k, m in found if k not in m.model_fields]
    assert not bad


def test_every_model_field_is_documented():
    """Each key of each model appears in docs/config.md (a table row or a YAML example)."""
    _, every = _models()
    missing = [
        (m.__name__, k)
        for m in every
        for k in m.model_fields
        if f"`{k}`" not in DOCS and f" {k}:" not in DOCS and f"{{{k}:" not in DOCS
    ]
    assert not missing


# -- one line naming the key path, as the hand-written validator wrote it -----------------------
def _with(**changes):
    from test_study_config import BASE

    return {**BASE, **changes}


def _opt(**section):
    return _with(optimise={"samples": 8, "filters": {"mitchell": None}, **section})


def _ren(**section):
    render = {"representations": [{"method": "PS", "samples": 4}], **section}
    return {"name": "r", "illuminants": {"F": ["FL11"]}, "render": render}


def _scen(**fields):
    return _with(scenarios=[{"name": "s", "method": "PS", "samples": 8, **fields}])


KEYS = "name, description, reflectances, illuminants, white, scenarios, optimise, render, learned"
#: (config, message): the messages of the validator before the models (commit fccb4f4)
MESSAGES = [
    (
        _with(scenarois=[]),
        f"config: unknown key 'scenarois'; did you mean 'scenarios'? "
        f"(valid keys: {KEYS}, chunk, batch_size, sweep_dtype, limits)",
    ),
    (
        _with(white="refrence"),
        "white: unknown white 'refrence'; did you mean 'reference'? "
        "(valid: reference, represented)",
    ),
    (_with(chunk=0), "chunk: expected an integer ≥ 1, got 0"),
    (_with(limits=[1]), "limits: expected a mapping key → cap, got list"),
    (_scen(samples=0), "scenarios[0].samples: expected a positive integer, got int 0"),
    (
        _scen(samples={"grid": [8, 4, 2]}),
        "scenarios[0].samples.grid: step 2 does not lead from 8 to 4",
    ),
    (_scen(max_radius=0), "scenarios[0].max_radius: must be > 0, got [0.0]"),
    (
        _scen(filter={"kind": "box", "extent": 3, "extnt": 5}),
        "scenarios[0].filter: unknown "
        "key 'extnt'; did you mean 'extent'? (valid keys: kind, extent, radius, alpha, b, c, tau)",
    ),
    (
        _scen(filter=[{"kind": "box", "radius": 1}, {"kind": "box", "radius": "x"}]),
        "scenarios[0].filter[1].radius: expected a number, got str 'x'",
    ),
    (
        _scen(filter={"kind": "mitchell", "radius": 1, "b": 1e9}),
        "scenarios[0].filter.b: "
        "mitchell b=1e+09 is outside its domain [-1000, 1000] (filters.FILTER_DOMAINS['mitchell'])",
    ),
    (
        _opt(filters={"mitchel": {}}),
        "optimise.filters: unknown value 'mitchel'; did you mean "
        "'mitchell'? (valid: box, tent, welch, gaussian, mitchell, lanczos, hann, hamming)",
    ),
    (
        _opt(filters={"lanczos": {"tune": ["tua"]}}),
        "optimise.filters.lanczos.tune: unknown "
        "parameter 'tua' of lanczos; did you mean 'tau'? (valid: radius, tau)",
    ),
    (
        _opt(filters={"mitchell": {"tune": ["b"]}}),
        "optimise.filters.mitchell.tune: ['b'] "
        "leaves the radius unset; tune it too or give fixed: {radius: …}",
    ),
    (_opt(seed=-1), "optimise.seed: expected an integer seed in [0, 4,294,967,295], got -1"),
    (
        _opt(per=["illuminants"]),
        "optimise.per: unknown value 'illuminants'; did you mean "
        "'illuminant'? (valid: label, illuminant)",
    ),
    (
        _opt(grid={"b": {"vals": [1]}}),
        "optimise.grid.b: unknown key 'vals'; did you mean 'values'? (valid keys: values)",
    ),
    (
        _opt(heatmap={"resolution": 1}),
        "optimise.heatmap.resolution: expected an integer ≥ 2, got 1",
    ),
    (
        _opt(filters={"x": {"kind": "none", "weights": "sampled"}}),
        "optimise.filters.x: kind none needs wavelengths: learned",
    ),
    (
        _opt(filters={"x": {"illuminants": {"kind": "mitchel"}}}),
        "optimise.filters.x."
        "illuminants.kind: unknown filter 'mitchel' (valid: box, tent, welch, gaussian, "
        "mitchell, lanczos, hann, hamming, none)",
    ),
    (
        _opt(filters={"mitchell": None, "lp": {"kind": "free", "from": "mitchel"}}),
        "optimise.filters.lp.from: unknown entry 'mitchel'; did you mean 'mitchell'? "
        "(valid: mitchell)",
    ),
    (
        _opt(filters={"mitchell": None, "lp": {"kind": "free", "from": "mitchell", "steps": 9}}),
        "optimise.filters.lp: unknown key 'steps'; did you mean 'max_steps'? (valid keys: kind, "
        "from, smoothness, rows, rows_weight, bandwidth, max_steps)",
    ),
    (
        _opt(
            filters={
                "lm": {"kind": "mitchell", "wavelengths": "learned"},
                "lp": {"kind": "free", "from": "lm"},
            }
        ),
        "optimise.filters.lp.from: 'lm' has learned wavelengths; name an entry with one "
        "kernel filter at uniform wavelengths",
    ),
    (
        _ren(sp=64),
        "render: unknown key 'sp'; did you mean 'spp'? (valid keys: reflectances, "
        "illuminants, products, spp, seeds, representations, figure)",
    ),
    (_ren(products=["dense"]), "render.products[0]: unknown product 'dense'"),
    (
        _ren(representations=[{"method": "RS", "samples": 4, "filter": {"kind": "box"}}]),
        "render.representations[0].filter: applies to point sampling (PS) only",
    ),
    (
        _ren(representations=[{"method": "PS", "samples": 4, "edg": "zero"}]),
        "render.representations[0]: unknown key 'edg'; did you mean 'edge'? (valid keys: name, "
        "method, samples, filter, wavelengths, edge, product, max_radius, lights)",
    ),
]


@pytest.mark.parametrize("raw, message", MESSAGES, ids=[m.split(":")[0] for _, m in MESSAGES])
def test_errors_name_the_key_path_in_one_line(raw, message):
    from spectral_jax.study import ConfigError

    with pytest.raises(ConfigError) as e:
        validate_config(raw)
    assert str(e.value) == message
