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
    for path, mark in ((str(ROOT.parent / "shared"), "<SHARED>"), (str(ROOT), "<ROOT>")):
        text = text.replace(path, mark)
    return hashlib.sha256(text.encode()).hexdigest()


def test_fixture_covers_every_shipped_config():
    assert sorted(FIXTURE) == sorted([p.name for p in (ROOT / "configs").glob("*.yaml")] + ["RICH"])


@pytest.mark.parametrize("name", sorted(FIXTURE))
def test_config_validates_to_the_same_normalised_config(name):
    c = validate_config(RICH) if name == "RICH" else load_config(ROOT / "configs" / name)
    resolved = json.dumps(c.to_dict(), sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    assert _digest(resolved) == FIXTURE[name]["dict_sha256"]
    assert _digest(repr(c)) == FIXTURE[name]["repr_sha256"]


# -- docs/config.md is checked against the models ---------------------------------------------
def _models():
    from spectral_jax.study._models import FilterSweep, Scenario
    from spectral_jax.study._optimise_schema import (
        BeyondEntry_,
        GeneraliseModel,
        Grid,
        Heatmap,
        Optimise,
        Side,
        TunedEntry,
        is_beyond,
    )
    from spectral_jax.study._render import RENDER_REPRESENTATIONS, Render
    from spectral_jax.study.config import Study

    entry = lambda name, spec: BeyondEntry_ if is_beyond(name, spec) else TunedEntry  # noqa: E731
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
    }
    every = [Study, Scenario, FilterSweep, Optimise, TunedEntry, BeyondEntry_, Side, Grid]
    every += [Heatmap, GeneraliseModel, Render, *RENDER_REPRESENTATIONS.values()]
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
