"""The ``optimise:`` config section: validation messages and a tiny end-to-end run."""

from __future__ import annotations

import json

import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.study._errors import ConfigError
from spectral_jax.study.optimise import COLUMNS, run_optimise, validate_optimise

BASE = {"samples": [8], "filters": {"mitchell": {"tune": ["radius", "b", "c"]}}}


@pytest.mark.parametrize(
    ("section", "words"),
    [
        ({**BASE, "sampels": [8]}, ["sampels", "samples"]),
        ({**BASE, "filters": {"mitchel": {}}}, ["mitchel", "mitchell"]),
        ({**BASE, "filters": {"lanczos": {"tune": ["tua"]}}}, ["tua", "tau"]),
        (
            {**BASE, "filters": {"lanczos": {"tune": ["tau"], "bounds": {"tau": [3, 1]}}}},
            ["bounds.tau"],
        ),
        ({**BASE, "filters": {"mitchell": {"bounds": {"radius": [0.5, 30]}}}}, ["bounds.radius"]),
        ({**BASE, "filters": {"mitchell": {"tune": ["b"], "bonds": {}}}}, ["bonds", "bounds"]),
        ({**BASE, "filters": {"mitchell": {"tune": ["b"], "start": {"b": 9}}}}, ["start.b"]),
        ({**BASE, "starts": "8"}, ["starts", "integer"]),
        ({**BASE, "solvers": ["bfgs"]}, ["solvers", "bfgs"]),
        ({**BASE, "per": ["illuminants"]}, ["per", "illuminant"]),
        ({**BASE, "tail": {"kind": "max"}}, ["tail"]),
        ({**BASE, "grid": {"bb": [0, 1, 0.5]}}, ["grid", "bb"]),
        ({**BASE, "generalise": {"train": "aces", "test": ["cie2017"]}}, ["train", "aces190"]),
        ({"samples": [8]}, ["filters"]),
    ],
)
def test_validate_names_the_key(section, words):
    with pytest.raises(ConfigError) as e:
        validate_optimise(section)
    for w in words:
        assert w in str(e.value)


def test_validate_defaults():
    cfg = validate_optimise({"filters": {"lanczos": None}})
    assert cfg.filters["lanczos"].tune == ("radius", "tau")
    assert cfg.filters["lanczos"].bounds["tau"] == (0.05, 5.0)
    assert cfg.samples == (16,) and cfg.per == ("label",)


def test_run_optimise_tiny(tmp_path):
    labels, r = sj.datasets.reflectances("builtin")
    refl = ([labels[i] for i in range(0, 330, 11)], np.asarray(r)[::11][:30])
    section = {
        "samples": 8,
        "filters": {"mitchell": {"tune": ["radius", "b", "c"]}},
        "per": ["label"],
        "solvers": ["optimistix-bfgs", "grid"],
        "starts": 3,
        "max_steps": 15,
        "grid": {"extent": [3, 5, 2], "b": [-1, 1, 1], "c": [0, 1, 1]},
        "heatmap": {"resolution": 5},
    }
    out = run_optimise(section, refl, {"F": ["FL2"]}, "reference", tmp_path, progress=False)
    rows = out["rows"]
    assert len(rows) == 2 and all(tuple(row) == COLUMNS for row in rows)
    grid = rows[1]
    assert grid["solver"] == "grid" and grid["evaluations"] == 12
    assert grid["illuminants"] == "FL2" and grid["label"] == "F"
    assert set(json.loads(rows[0]["params"])) == {"radius", "b", "c"}
    assert rows[0]["mean"] <= grid["mean"] + 0.05
    assert "### PS8, mitchell" in out["markdown"] and "| grid |" in out["markdown"]
    assert out["figures"] and all(f.exists() and f.suffix == ".png" for f in out["figures"])
    (heat,) = out["figures"]  # the heat map lands under figures/, as the docs say
    assert heat.parent == tmp_path / "figures" and heat.name.startswith("optimise_PS8_mitchell_")
    assert f"](figures/{heat.name})" in out["markdown"]
    assert "projection onto the slice" in out["markdown"]


def test_generalise_to_a_user_csv(tmp_path):
    """Tune on one set, score on a CSV: the test error is that set's ΔE at the tuned filter."""
    labels, r = sj.datasets.reflectances("ohta24")
    csv = tmp_path / "mine.csv"
    rows = ["nm," + ",".join(f"s{i}" for i in range(8))]
    for j, wl in enumerate(sj.datasets.wavelengths()):
        rows.append(f"{wl:g}," + ",".join(f"{v:.6f}" for v in np.asarray(r)[8:16, j]))
    csv.write_text("\n".join(rows) + "\n")
    section = {
        "samples": 8,
        "filters": {"mitchell": {"tune": ["radius", "b", "c"]}},
        "per": ["label"],
        "solvers": ["grid"],
        "grid": {"extent": [3, 5, 2], "b": [-1, 1, 1], "c": [0, 1, 1]},
        "heatmap": False,
        "generalise": {"train": "ohta24", "test": [str(csv)]},
    }
    refl = (labels[:8], np.asarray(r)[:8])
    with pytest.raises(ConfigError, match="no such file"):
        validate_optimise({**section, "generalise": {"train": "ohta24", "test": ["x.csv"]}})
    out = run_optimise(section, refl, {"F": ["FL2"]}, "reference", tmp_path, progress=False)
    params = json.loads(out["rows"][0]["params"])
    _, s = sj.evaluation.resolve_illuminants(["FL2"])
    _, user = sj.datasets.read_spectra_csv(csv)
    rep = sj.representation("PS", 8, filter="mitchell")
    expected = float(sj.Evaluator(rep, s, user).mean(params))
    assert "Generalisation" in out["markdown"] and "mine.csv" in out["markdown"]
    assert f"{expected:.4f}" in out["markdown"]


@pytest.mark.slow  # a second optimise run; test_run_optimise_tiny keeps the section in make test
def test_tuning_for_the_renderer_product(tmp_path):
    """product: interpolants tunes what Mitsuba/pbrt compute; its mean is sj.evaluate's."""
    labels, r = sj.datasets.reflectances("ohta24")
    section = {
        "samples": 16,
        "product": "interpolants",
        "filters": {"mitchell": {"tune": ["b"], "fixed": {"radius": 2.5, "c": 0.5}}},
        "per": ["label"],
        "solvers": ["grid"],
        "grid": {"b": [-1.5, -0.5, 0.5]},
        "heatmap": False,
    }
    out = run_optimise(section, (labels, np.asarray(r)), {"F": ["FL2"]}, "reference", tmp_path)
    row = out["rows"][0]
    f = {"kind": "mitchell", **json.loads(row["params"])}
    de = sj.evaluate("PS", 16, ["FL2"], "ohta24", filter=f, product="interpolants")
    assert row["mean"] == pytest.approx(float(np.mean(de)), rel=1e-10)
    assert row["evaluations"] == 3


def test_schema_names_agree_with_the_solvers():
    """The jax-free schema's solver names and thesis grid are the solvers' own."""
    from spectral_jax.filters import THESIS_GRID
    from spectral_jax.solvers import SOLVERS
    from spectral_jax.solvers import THESIS_GRID as SOLVER_GRID
    from spectral_jax.study._optimise_schema import SOLVER_NAMES

    assert SOLVER_NAMES == tuple(SOLVERS)
    assert THESIS_GRID == SOLVER_GRID


def test_an_entry_sets_its_own_starts(tmp_path, monkeypatch):
    """``filters.<name>.starts`` overrides the section's count for that entry alone (thesis and
    beyond entries alike), survives the typed config's round trip, and leaves the dict of an
    entry without it as it was (configs without the key hash as before)."""
    from spectral_jax.study import optimise as optimise_module

    section = {
        "samples": 8,
        "filters": {
            "mitchell": {"tune": ["radius", "b"], "starts": 2},
            "lanczos_integrated": {"kind": "lanczos", "weights": "integrated", "starts": 3},
            "tent": None,
        },
        "starts": 1,
        "max_steps": 3,
        "solvers": ["optimistix-bfgs"],
        "heatmap": False,
    }
    cfg = validate_optimise(section)
    assert cfg.filters["mitchell"].starts == 2 and cfg.filters["tent"].starts is None
    assert cfg.filters["lanczos_integrated"].starts == 3
    assert "starts" not in cfg.filters["tent"].to_dict()
    assert validate_optimise(cfg.to_dict()) == cfg
    with pytest.raises(ConfigError, match=r"filters\.mitchell\.starts"):
        validate_optimise({**section, "filters": {"mitchell": {"starts": 0}}})
    seen = {}
    real = optimise_module.tune

    def spy(objective, solver, **kw):
        seen[objective.kind] = kw["starts"]
        return real(objective, solver, **kw)

    monkeypatch.setattr(optimise_module, "tune", spy)
    labels, r = sj.datasets.reflectances("builtin")
    refl = ([labels[i] for i in range(0, 330, 33)], np.asarray(r)[::33][:10])
    section["filters"] = {"mitchell": section["filters"]["mitchell"], "tent": None}
    run_optimise(section, refl, {"F": ["FL2"]}, "reference", tmp_path, progress=False)
    assert seen == {"mitchell": 2, "tent": 1}
