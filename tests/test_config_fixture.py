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
