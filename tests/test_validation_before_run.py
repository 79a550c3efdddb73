"""Configs that cannot run fail at validation — exit 2, one line with the key path, and
no output directory (no run.json) — not after the run has started."""

from __future__ import annotations

import pytest

from spectral_jax.cli import main

HEAD = "name: v\nreflectances: ohta24\nilluminants:\n  F: [FL2]\n"
OPT = HEAD + "optimise:\n  samples: 8\n  solvers: [grid]\n  heatmap: false\n"
RENDER = (
    "name: r\nilluminants:\n  F: [FL2]\nrender:\n  reflectances: nan.csv\n"
    "  illuminants: [FL2]\n  products: [interpolants]\n  spp: 64\n  seeds: [0]\n"
    "  representations: [{method: PS, samples: 8}]\n"
)

CASES = {
    "tune without radius": (
        OPT + "  filters: {mitchell: {tune: [b]}}\n  grid: {b: [-1, 1, 1]}\n",
        "optimise.filters.mitchell.tune: ['b'] leaves the radius unset",
    ),
    "separate filter side without radius": (
        HEAD
        + "optimise:\n  samples: 8\n  solvers: [optimistix-bfgs]\n  filters:\n"
        + "    sep: {illuminants: {kind: tent, tune: [radius]}, reflectances: {kind: mitchell, "
        + "tune: [b]}}\n",
        "optimise.filters.sep.reflectances.tune: ['b'] leaves the radius unset",
    ),
    "shape bounds outside the grid": (
        OPT
        + "  filters: {mitchell: {tune: [radius, b], bounds: {b: [5, 6]}}}\n"
        + "  grid: {extent: [3, 5, 2], b: [-1, 1, 1]}\n",
        "optimise.filters.mitchell.bounds.b: [5, 6] holds no value of the grid's b axis on "
        "PS8 (optimise.grid.b: -1, 0, 1)",
    ),
    "radius bounds outside the extent grid": (
        OPT
        + "  filters: {tent: {tune: [radius], bounds: {radius: [5, 6]}}}\n"
        + "  grid: {extent: [3, 5, 2]}\n",
        "optimise.filters.tent.bounds.radius: [5, 6] holds no value of the grid's extent axis",
    ),
    "render CSV with NaN": (RENDER, "render.reflectances: "),
    "generalise CSV with NaN": (
        OPT
        + "  filters: {tent: {tune: [radius]}}\n  grid: {extent: [3, 5, 2]}\n"
        + "  generalise: {train: ohta24, test: [nan.csv]}\n",
        "optimise.generalise.test: ",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_refused_before_the_run_starts(tmp_path, capsys, case):
    text, expect = CASES[case]
    rows = ["nm,a,b"] + [f"{w},0.5,{'nan' if w == 500 else 0.4}" for w in range(380, 781, 5)]
    (tmp_path / "nan.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "c.yaml").write_text(text.replace("nan.csv", str(tmp_path / "nan.csv")))
    out = tmp_path / "out"
    code = main(["run", str(tmp_path / "c.yaml"), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert expect in err, err
    if "NaN" in case:
        assert "row 26, column 3 ('b'): non-finite value 'nan'" in err, err
    assert not out.exists(), "validation failed after the output directory was made"


def test_grid_values_inside_bounds_pass_validation():
    """The check keeps what the grid solver keeps: a box holding one grid value passes."""
    from spectral_jax.study.optimise import validate_optimise

    section = {
        "samples": [8],
        "solvers": ["grid"],
        "filters": {"mitchell": {"tune": ["radius", "b"], "bounds": {"b": [0.5, 1.0]}}},
        "grid": {"extent": [3, 5, 2], "b": [-1, 1, 1]},
    }
    assert validate_optimise(section).filters["mitchell"].bounds["b"] == (0.5, 1.0)
    section["filters"]["mitchell"]["bounds"]["b"] = [0.5, 0.9]  # between 0 and 1: none
    with pytest.raises(ValueError, match="holds no value of the grid's b axis"):
        validate_optimise(section)
