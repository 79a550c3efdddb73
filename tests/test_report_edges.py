"""Rough edges of the report and CLI (issue 12): winners on the edge of their grid are
flagged, Table 7.1 says "worse" when a filter makes things worse, the heat-map panels are
slices at each solver's own radius, progress bars stay off a non-terminal, and
``--no-x64`` computes in float32 and records it. All cheap: synthetic rows, no tuning."""

from __future__ import annotations

import csv
import io
import json
from types import SimpleNamespace

import jax
import numpy as np
import pytest
from _markdown import markdown_tables

from spectral_jax.filters import extent_to_radius
from spectral_jax.study import validate_config
from spectral_jax.study.report import (
    EDGE_MARK,
    best_filter_tables,
    change_text,
    improvement_table,
    render_report,
    thesis_filter_layouts,
)

F = "FL2+FL7+FL11"  # the thesis's F set: the thesis columns and layouts appear


def _row(n, mean, kind=None, label="F", **params):
    """A results row of the runner's shape; ``extent`` becomes the radius at PS-n."""
    if "extent" in params:
        params["radius"] = extent_to_radius(params.pop("extent"), n)
    return {
        "name": f"s/PS{n}" + (f"/{kind}/{sorted(params.items())}" if kind else ""),
        "method": "PS",
        "samples": n,
        "label": label,
        "illuminants": F,
        "filter": kind or "",
        "params": params,
        "white": "reference",
        "n": 10,
        **dict.fromkeys(("std", "median", "q2_5", "q25", "q75", "q97_5"), 0.5),
        "mean": mean,
        "max": 9.0,
    }


def _sweep():
    """PS16: Gaussian best at the last extent (e = 7 of 3, 5, 7) and an inner α; tent best at
    the inner extent e = 5; plus the unfiltered row."""
    rows = [_row(16, 2.0)]
    for e in (3, 5, 7):
        for alpha in (0.5, 1.0, 2.0):
            rows.append(
                _row(16, 1.0 + abs(alpha - 1) + (7 - e) * 0.1, "gaussian", extent=e, alpha=alpha)
            )
        rows.append(_row(16, 1.5 + abs(e - 5) * 0.1, "tent", extent=e))
    return rows


_tables = markdown_tables


def test_edge_of_grid_winner_is_flagged_in_tables_a1_a2():
    text = best_filter_tables(_sweep())
    (head, body), (lhead, lbody) = _tables(text)
    cells = {r[1]: r[head.index("best parameters")] for r in body}
    assert cells["gaussian"].endswith(f" {EDGE_MARK}") and "e=7" in cells["gaussian"]
    assert EDGE_MARK not in cells["tent"] and EDGE_MARK not in cells["none"]
    assert f"{EDGE_MARK} PS16 gaussian: e=7 is the last of its 3 swept values (e=3 … e=7)." in text
    assert "alpha=1 is" not in text  # the inner α is not flagged
    layout = {r[0]: r[lhead.index("PS16 ours")] for r in lbody}
    assert layout["gaussian"].endswith(EDGE_MARK) and EDGE_MARK not in layout["tent"]
    assert EDGE_MARK in thesis_filter_layouts(_sweep())
    # a first-value winner is flagged too, and a parameter with one value never is
    first = [_row(16, 1.0 + e, "tent", extent=e) for e in (3, 5)]
    assert "e=3 is the first of its 2 swept values" in best_filter_tables(first)
    assert EDGE_MARK not in best_filter_tables([_row(16, 1.0, "tent", extent=5)])


def test_table_7_1_prints_an_increase_as_worse():
    assert change_text(1.0, 1.29) == "+29.0 % (worse)"
    assert change_text(2.0, 0.5) == "−75.0 %"
    rows = [_row(16, 1.0), _row(16, 1.29, "mitchell", extent=5, b=0.3, c=0.3)]
    rows += [_row(8, 2.0), _row(8, 1.0, "tent", extent=5)]
    text = improvement_table(rows)
    (head, body), (lhead, lbody) = _tables(text)
    assert "reduction" not in " ".join(head) and "change vs unfiltered" in head
    change = {int(r[1]): r[head.index("change vs unfiltered")] for r in body}
    assert change == {8: "−50.0 %", 16: "+29.0 % (worse)"}
    assert "−29" not in text
    assert lbody[0][lhead.index("mitchell")] == "1.290 (+29.00 % (worse))"


def test_report_header_states_dtype_and_no_project_brief(tmp_path):
    config = validate_config(
        {
            "name": "t",
            "illuminants": {"F": ["FL2", "FL7", "FL11"]},
            "scenarios": [{"name": "p", "method": "PS", "samples": 8}],
        }
    )
    text = render_report(config, {"x64": False}, _sweep(), [], None, tmp_path)
    assert "float32 (x64 False)" in text
    assert "brief" not in text.lower()
    assert "float64 (x64 True)" in render_report(config, {"x64": True}, _sweep(), [], None)


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_bars_only_on_a_terminal(monkeypatch):
    from spectral_jax.study import runner
    from spectral_jax.study.optimise import progress_jobs

    jobs = [1, 2, 3]
    assert progress_jobs(jobs, True, io.StringIO()) is jobs  # a log file or CI: no bar
    assert progress_jobs(jobs, False, _Terminal()) is jobs  # --no-progress
    term = _Terminal()
    bar = progress_jobs(jobs, True, term)
    assert list(bar) == jobs and "optimise" in term.getvalue()
    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert progress_jobs(jobs, True) is jobs
    with runner._progress_bar(3, 0, True) as b:
        assert b.disable


def test_heatmap_panels_are_slices_at_each_solvers_own_radius():
    """Each panel's radius is its own solver's, so its optimum lies on it; a gradient path
    (radius, b, c) becomes its (b, c) projection with the radius at both ends; only the grid
    solver's slice carries the grid points."""
    from spectral_jax.study.figures import heatmap_panels

    free = ("radius", "b", "c")
    bfgs = SimpleNamespace(
        solver="optimistix-bfgs",
        mean=0.7,
        params={"radius": 3.3, "b": -1.9, "c": -0.7},
        path=[[2.5, 0.33, 0.33], [3.0, -1.0, 0.0], [3.3, -1.9, -0.7]],
    )
    grid = SimpleNamespace(
        solver="grid",
        mean=0.8,
        params={"radius": 1.97, "b": -0.4, "c": 1.2},
        path=[[1.97, -0.4, 1.2]],
    )
    p_bfgs, p_grid = heatmap_panels([bfgs, grid], free)
    assert (p_bfgs["radius"], p_grid["radius"]) == (3.3, 1.97)
    assert p_bfgs["point"] == (-1.9, -0.7) and p_grid["point"] == (-0.4, 1.2)
    assert p_bfgs["others"] == {"radius": 3.3} and p_grid["others"] == {"radius": 1.97}
    np.testing.assert_array_equal(p_bfgs["path_bc"], [[0.33, 0.33], [-1.0, 0.0], [-1.9, -0.7]])
    assert p_bfgs["radius_span"] == (2.5, 3.3) and p_grid["path_bc"] is None
    assert p_grid["grid"] and not p_bfgs["grid"]


@pytest.fixture
def restore_x64():
    yield
    jax.config.update("jax_enable_x64", True)  # the CLI sets it for the process


def test_no_x64_runs_in_float32_and_records_it(tmp_path, restore_x64):
    from spectral_jax import cli

    (tmp_path / "c.yaml").write_text(
        "name: f32\nreflectances: ohta24\nilluminants: {F: [FL2]}\n"
        "scenarios:\n  - {name: plain, method: PS, samples: 8}\n"
    )
    out = tmp_path / "o"
    argv = ["run", str(tmp_path / "c.yaml"), "--out", str(out), "--no-progress", "--no-x64"]
    assert cli.main(argv) == 0
    meta = json.loads((out / "run.json").read_text())
    assert meta["x64"] is False and meta["sweep_dtype"] == "float32"
    report = (out / "report.md").read_text()
    assert "float32 (x64 False)" in report
    assert "float64 answers" not in report  # nothing was evaluated again in float64
    with open(out / "results.csv", newline="") as fh:
        assert [r["dtype"] for r in csv.DictReader(fh)] == ["float32"]
    delta_e = np.load(out / "delta_e.npz")["F|plain/PS8"]  # the 24 pairs' ΔE00, kept as float64
    # computed in float32: every value is a float32 number (a float64 result would be one
    # with probability ~2⁻²⁹ each)
    assert delta_e.shape == (24,)
    np.testing.assert_array_equal(delta_e.astype(np.float32).astype(np.float64), delta_e)


def test_variant_memo_keeps_option_types_and_unhashable_values():
    """variant() is memoised per option set: equal values of different types (1, True)
    still print as themselves, filter parameters never enter it, lists still work."""
    from spectral_jax.study._analysis import variant

    def row(**params):
        return {"method": "PS", "params": {"radius": 2.0, "b": 0.1, **params}}

    assert variant(row(edge=1)) == "edge=1"
    assert variant(row(edge=True)) == "edge=True"
    assert variant(row(edge="zero")) == ""  # PS's default edge
    assert variant(row(wavelengths=[400.0, 500.0])) == "wavelengths=[400.0, 500.0]"
    assert variant({**row(edge="clamp"), "white": "represented"}, ["edge"]) == "white=represented"


# -- reports contain only the sections the run produced (issue 22) ------------------------

_TUNE_ROW = {
    "method": "PS",
    "samples": 8,
    "label": "F",
    "illuminants": "FL2",
    "filter": "mitchell",
    "solver": "scipy-lbfgsb",
    "params": {"radius": 2.0},
    "mean": 1.5,
    "evaluations": 3,
    "wall_s": 0.1,
    "compile_s": 0.05,
    "on_bound": False,
}
_EMPTY = (
    "## Results per scenario",
    "No thesis counterpart",
    "No filtered PS scenarios",
    "## Figures",
    "None (no data",
    "scenarios: 0",
    "rows: 0",
    "not testable",
    "## The thesis's conclusions",
    "ΔE00 statistics over all",
)


def test_optimise_only_run_reports_no_empty_section(tmp_path, monkeypatch):
    """An optimise_beyond-like config (no scenarios, an optimise section) on two reflectance
    sets: the report has no empty scenario, figure or conclusion section, and each set's
    tuning section is headed by its set (the runner hands run_optimise the set's name)."""
    from spectral_jax.study import optimise, run_study, run_summary
    from spectral_jax.study._optimise_tables import optimise_markdown

    seen = []

    def run_optimise(section, reflectances, groups, white, out_dir, progress, tag=""):
        seen.append((tag, len(reflectances[0])))
        text = optimise_markdown(section, {}, [], [], out_dir, (), tag)
        return {"rows": [dict(_TUNE_ROW)], "markdown": text, "figures": []}

    monkeypatch.setattr(optimise, "run_optimise", run_optimise)
    cfg = {
        "name": "tune only",
        "reflectances": ["ohta24", "tcs1995"],
        "illuminants": {"F": ["FL2"]},
        "scenarios": [],
        "optimise": {
            "samples": 8,
            "filters": {"mitchell": {"tune": ["radius"]}},
            "solvers": ["scipy-lbfgsb"],
        },
    }
    result = run_study(cfg, tmp_path, progress=False)
    assert [tag for tag, _ in seen] == ["ohta24", "tcs1995"]
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    for empty in _EMPTY:
        assert empty not in text, empty
    headings = [line for line in text.splitlines() if line.startswith("## Filter tuning")]
    assert len(headings) == 2
    assert "`ohta24`" in headings[0] and "`tcs1995`" in headings[1]
    assert "- reflectances: `ohta24`, `tcs1995`" in text  # what the tuning ran on
    line = run_summary(result)
    assert "0 rows" not in line and "results.csv" not in line
    assert "2 tuned → optimise.csv" in line and line.endswith(f"{tmp_path}/report.md")


def test_one_set_keeps_the_plain_heading(tmp_path):
    from spectral_jax.study._optimise_schema import validate_optimise
    from spectral_jax.study._optimise_tables import beyond_markdown, optimise_markdown

    section = validate_optimise({"samples": 8, "filters": {"mitchell": None}})
    plain = optimise_markdown(section, {}, [], [], tmp_path)
    assert plain.startswith("## Filter tuning: gradient solvers vs the thesis's grid search\n")
    named = optimise_markdown(section, {}, [], [], tmp_path, (), "data/mine.csv")
    assert named.startswith("## Filter tuning: gradient solvers vs the thesis's grid search — ")
    assert "reflectances `mine.csv`" in named.splitlines()[0]
    assert "reflectances `ohta24`" in beyond_markdown(section, {}, {}, [], {}, "ohta24")


def test_render_only_report_names_what_it_rendered(tmp_path):
    """A render-only config (no scenarios): the header does not claim the default `builtin`
    set or 0 scenarios, and the CLI line does not say "0 rows"."""
    from spectral_jax.study import run_summary

    config = validate_config(
        {
            "name": "render only",
            "illuminants": {"F": ["FL2"]},
            "scenarios": [],
            "render": {
                "reflectances": "ohta24",
                "representations": [{"name": "PS16", "method": "PS", "samples": 16}],
            },
        }
    )
    meta = {"scenarios": 0, "rows": 0, "evaluated_rows": 0, "resumed_rows": 0, "x64": True}
    text = render_report(config, meta, [], [], None, tmp_path)
    assert "builtin" not in text and "illuminant groups" not in text
    for empty in _EMPTY:
        assert empty not in text, empty
    result = SimpleNamespace(
        out_dir=tmp_path, config=config, rows=[], evaluated=0, resumed=0, optimise=None
    )
    line = run_summary(result)
    assert "rows" not in line and "render → render.csv" in line
    # a run with rows keeps its count
    rows = SimpleNamespace(**{**vars(result), "rows": [{}] * 3, "evaluated": 3})
    assert run_summary(rows).startswith("3 rows (3 evaluated, 0 resumed) → results.csv")


def test_a_conclusion_is_ticked_only_when_every_check_ran():
    from spectral_jax.study._conclusions import Conclusion, Part, conclusions_markdown

    def conclusion(*oks):
        return Conclusion(2, "claim", tuple(Part(f"check {i}", ok, "") for i, ok in enumerate(oks)))

    assert conclusion(True, True, True).status == "✓"
    partly = conclusion(True, None, None)
    assert partly.status == "partly tested" and "✓" not in partly.mark
    assert "1 of 3 checks" in partly.mark
    assert conclusion(True, False, None).status == "✗"
    assert conclusion(None, None).status == "not testable"
    text = conclusions_markdown([partly])
    assert "✓ reproduced" not in text and "holds where tested (1 of 3" in text


def test_no_conclusions_section_without_thesis_shaped_rows(tmp_path):
    """Rows with no thesis counterpart (a D65 label): no list of five "not testable"."""
    config = validate_config(
        {
            "name": "mine",
            "illuminants": {"day": ["D65"]},
            "scenarios": [{"name": "p", "method": "PS", "samples": 16}],
        }
    )
    row = {**_row(16, 1.0), "illuminants": "D65", "label": "day"}
    text = render_report(config, {"scenarios": 1, "rows": 1}, [row], [], None, tmp_path)
    assert "conclusions" not in text and "not testable" not in text
    # thesis-shaped rows keep the section
    assert "## The thesis's conclusions" in render_report(
        config, {"scenarios": 1, "rows": 1}, _sweep(), [], None, tmp_path
    )
