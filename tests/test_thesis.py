"""The thesis side by side (issue 8): the extent mapping r = 2.5·e/Δ_N (SPEC §4), the
transcribed tables and the report's thesis columns against ``docs/thesis_tables.md`` (the
project's copy of ``shared/thesis_tables.md``), and the checks of the thesis's conclusions."""

from __future__ import annotations

import math

import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.filters import extent_to_radius, radius_to_extent


@pytest.mark.parametrize(
    ("n", "spacing"), [(4, 400 / 3), (8, 400 / 7), (16, 400 / 15), (32, 400 / 31)]
)
def test_extent_to_radius_closed_form(n, spacing):
    """e dense 5 nm samples = half-width 2.5·e nm = 2.5·e/Δ_N target spacings."""
    for e in range(3, 22, 2):
        assert extent_to_radius(e, n) == pytest.approx(2.5 * e / spacing, rel=1e-14)
        assert radius_to_extent(extent_to_radius(e, n), n) == pytest.approx(e, rel=1e-14)


def test_extent_to_radius_printed_values():
    """SPEC §4's figures: PS16 e = 3 → 0.28, e = 21 → 1.97; PS4 e = 21 → 0.39 (so the
    12-spacing cap MAX_RADIUS holds every thesis extent at every N of the study)."""
    assert round(extent_to_radius(3, 16), 2) == 0.28 and round(extent_to_radius(21, 16), 2) == 1.97
    assert round(extent_to_radius(21, 4), 2) == 0.39 and round(extent_to_radius(21, 8), 2) == 0.92
    assert all(extent_to_radius(21, n) < sj.filters.MAX_RADIUS for n in (4, 8, 16, 32, 64))
    with pytest.raises(ValueError, match="N ≥ 2"):
        extent_to_radius(3, 1)


def test_evaluate_accepts_extent():
    """filter={'extent': e} is the filter at radius 2.5·e/Δ_N; both or neither is an error."""
    kw = {"illuminants": ["FL2"], "reflectances": "ohta24"}
    by_extent = sj.evaluate("PS", 8, filter={"kind": "hann", "extent": 13}, **kw)
    by_radius = sj.evaluate("PS", 8, filter={"kind": "hann", "radius": 2.5 * 13 * 7 / 400}, **kw)
    np.testing.assert_allclose(by_extent, by_radius, rtol=0, atol=0)
    with pytest.raises(ValueError, match="exactly one of 'extent' and 'radius'"):
        sj.evaluate("PS", 8, filter={"kind": "hann", "extent": 13, "radius": 1.0}, **kw)
    with pytest.raises(ValueError, match="give 'radius'"):
        sj.evaluate("PS", 8, filter={"kind": "hann"}, **kw)
    with pytest.raises(ValueError, match="extent must be > 0"):
        sj.evaluate("PS", 8, filter={"kind": "hann", "extent": 0}, **kw)
    assert math.isfinite(float(by_extent.mean()))


# -- the transcribed tables and the report's thesis columns against shared/thesis_tables.md --

import re  # noqa: E402
from pathlib import Path  # noqa: E402

from _markdown import markdown_tables  # noqa: E402

from spectral_jax.study import _thesis  # noqa: E402
from spectral_jax.study._conclusions import check_conclusions, conclusions_markdown  # noqa: E402
from spectral_jax.study.report import (  # noqa: E402
    best_filter_tables,
    improvement_table,
    scenario_tables,
    thesis_methods_tables,
)

#: The project's copy of the thesis's tables (docs/, like docs/SPEC.md), checked below
#: against the shared original when the workspace has it.
TABLES_MD = Path(__file__).resolve().parents[1] / "docs" / "thesis_tables.md"
SHARED_TABLES_MD = Path(__file__).resolve().parents[2] / "shared" / "thesis_tables.md"
STATS = ("mean", "std", "median", "q2_5", "q25", "q75", "q97_5")
ILLUMINANTS = {"NF": "A+B+C", "F": "FL2+FL7+FL11"}


@pytest.fixture(scope="module")
def md():
    """The thesis's tables parsed from the shared markdown: {section title: (header, rows)}."""
    out = {}
    for block in TABLES_MD.read_text(encoding="utf-8").split("\n## ")[1:]:
        title = block.splitlines()[0].split(" — ")[0].strip()
        lines = [ln for ln in block.splitlines() if ln.startswith("|")]
        cells = [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in lines]
        if cells:  # sections without a table (Figure A.1, the conclusions) are prose
            out[title] = (cells[0], [c for c in cells[1:] if not c[0].startswith("---")])
    return out


def test_docs_copy_of_the_tables_is_the_shared_one():
    """Every table and section verbatim; only the introduction differs, where the shared copy
    still gives the radius of an old extent mapping (r = e / 2; ours is r = 2.5·e/Δ_N)."""
    if not SHARED_TABLES_MD.is_file():
        pytest.skip(f"{SHARED_TABLES_MD} not present (a clean clone outside the workspace)")
    ours = TABLES_MD.read_text(encoding="utf-8")
    shared = SHARED_TABLES_MD.read_text(encoding="utf-8")
    assert ours.split("\n## ")[1:] == shared.split("\n## ")[1:]
    assert "r = 2.5·e/Δ_N" in ours.split("\n## ")[0] and "r = e / 2" not in ours


def _num(text: str):
    return None if text == "—" else float(text.replace("−", "-"))


def md_methods(md, klass):
    """(method, N) → the row's printed cells (mean … Q97.5) of Table 6.1 / 6.2."""
    _, body = md["Table 6.1" if klass == "NF" else "Table 6.2"]
    return {(m[1], int(m[2])): r[1:] for r in body for m in [re.fullmatch(r"([A-Z]+)(\d+)", r[0])]}


def md_filters(md, klass):
    """(N, kind) → the printed cell text of Table A.1 / A.2."""
    head, body = md["Table A.1" if klass == "NF" else "Table A.2"]
    ns = [int(h[2:]) for h in head[1:]]
    return {(n, r[0].lower()): c for r in body for n, c in zip(ns, r[1:], strict=True)}


def test_transcribed_tables_equal_the_markdown(md):
    for klass in ("NF", "F"):
        printed = md_methods(md, klass)
        assert set(printed) == set(_thesis.methods_table(klass))
        for key, cells in printed.items():
            assert [_thesis.methods_table(klass)[key][s] for s in STATS] == [_num(c) for c in cells]
        cells = md_filters(md, klass)
        assert set(cells) == set(_thesis.filters_table(klass))
        for key, text in cells.items():  # every cell, legible parts and "—" alike
            assert _thesis.cell_text(_thesis.filters_table(klass)[key]) == text, key
    head, (row,) = md["Table 7.1"]
    t71 = _thesis.THESIS_TABLE_7_1
    assert _num(row[0]) == t71["none"] and head[1:] == ["Mitchell", "Lanczos", "tent"]
    for kind, text in zip(("mitchell", "lanczos", "tent"), row[1:], strict=True):
        mean, pct = re.fullmatch(r"(\S+) \((\S+) %\)", text).groups()
        assert (_num(mean), _num(pct)) == tuple(t71["filters"][kind].values())
    text = TABLES_MD.read_text(encoding="utf-8")
    fig = _thesis.THESIS_FIGURE_A_1
    assert f"{fig['without']} without and {fig['with']} with" in text
    assert "1,927" in _thesis.DATA and "NCS" in _thesis.DATA


def _row(method, n, klass, mean, kind=None, cell=None, **params):
    """A synthetic results row (the runner's row shape)."""
    if kind:
        params["radius"] = extent_to_radius(params.pop("extent", 5), n)
    return {
        "name": f"x/{method}{n}" + (f"/{kind}" if kind else ""),
        "method": method,
        "samples": n,
        "label": klass,
        "illuminants": ILLUMINANTS[klass],
        "filter": kind or "",
        "params": params,
        "white": "reference",
        "n": 10,
        **dict.fromkeys(STATS[1:], 0.5),
        "mean": mean,
        "max": 9.0,
    }


def thesis_rows(klass, scale=1.0):
    """The thesis's own tables as results rows (means × ``scale``; illegible cells left out)."""
    rows = []
    for (m, n), stats in _thesis.methods_table(klass).items():
        extra = {"basis": "fourier"} if m == "CS" else {}
        rows.append(_row(m, n, klass, scale * stats["mean"], **extra))
    for (n, kind), c in _thesis.filters_table(klass).items():
        if c.get("mean") is None or (kind == "none" and n != 4):
            continue
        if kind != "none" and "extent" not in c:  # no grid point printed: no row to build
            continue
        shape = {k: c[k] for k in ("alpha", "tau", "b", "c") if k in c}
        if kind == "none":
            rows.append(_row("PS", n, klass, scale * c["mean"]))
        else:
            rows.append(_row("PS", n, klass, scale * c["mean"], kind, extent=c["extent"], **shape))
    return rows


_tables = markdown_tables


@pytest.mark.parametrize("klass", ["NF", "F"])
def test_report_thesis_columns_equal_the_markdown(md, klass):
    """Each printed `thesis (NCS)` value is the shared table's, cell for cell."""
    rows = thesis_rows(klass, scale=1.5)
    methods, filters = md_methods(md, klass), md_filters(md, klass)
    checked = 0
    # Tables 6.1/6.2 side by side: seven thesis statistics per method
    ((head, body),) = _tables(thesis_methods_tables(rows))
    cols = [i for i, h in enumerate(head) if h.startswith("thesis (NCS)")]
    for r in body:
        key = re.fullmatch(r"([A-Z]+)(\d+)", r[0]).groups()
        assert [r[i] for i in cols] == methods[(key[0], int(key[1]))]
        assert r[head.index("ours/thesis")] == "1.50"
        checked += len(cols)
    # per-scenario tables: the thesis mean of each unfiltered method (PS4 from Table A.x)
    for head, body in _tables(scenario_tables(rows)):
        for r in body:
            m = re.fullmatch(r"`x/([A-Z]+)(\d+)`", r[0])
            if m and (m[1], int(m[2])) in methods:
                assert r[head.index("thesis (NCS)")] == methods[(m[1], int(m[2]))][0]
                checked += 1
            elif m:
                assert r[head.index("thesis (NCS)")] == filters[(int(m[2]), "none")].split()[0]
                checked += 1
    # Tables A.1/A.2: the long table and the layout table
    long_table, layout = _tables(best_filter_tables(rows))
    head, body = long_table
    for r in body:
        cell = r[head.index("thesis (NCS)")]
        assert cell == filters[(int(r[0]), r[1])], r
        checked += 1
    head, body = layout
    for r in body:
        for i, h in enumerate(head):
            if h.endswith("thesis (NCS)"):
                assert r[i] == filters[(int(h.split()[0][2:]), r[0])]
                checked += 1
    # Table 7.1: best filter per N from Tables A.x, and the 7.1 layout (F only)
    tables = _tables(improvement_table(rows))
    head, body = tables[0]
    for r in body:
        none = filters[(int(r[1]), "none")].split()[0]
        assert r[head.index("thesis (NCS) unfiltered")] == none
        kind, mean = r[head.index("thesis (NCS) best filter")].split()
        assert filters[(int(r[1]), kind)].split()[0] == mean
        checked += 2
    if klass == "F":
        head, body = tables[1]
        _, t71 = md["Table 7.1"]
        assert body[1][0] == "thesis (NCS)" and body[1][1:] == t71[0]
        checked += 4
    assert checked > 60


def test_conclusions_reproduced_on_the_thesis_own_numbers():
    """Fed the thesis's own tables, every claim its tables can decide holds — except
    conclusion 4's "tent the best one-parameter filter", which its Table A.2 contradicts
    (box 2.424 < tent 2.598 at PS16 under F)."""
    c = check_conclusions(thesis_rows("NF") + thesis_rows("F"))
    # conclusion 5's solver part needs optimise rows: it holds where tested, not ✓
    assert [x.status for x in c] == ["✓", "✓", "✓", "✗", "partly tested"]
    failing = [p for p in c[3].parts if p.ok is False]
    assert [p.claim for p in failing] == ["tent the best one-parameter filter"]
    assert "box 2.424" in failing[0].figures
    assert c[4].parts[1].ok is None  # no optimise rows: the solver part is not testable
    text = conclusions_markdown(c)
    assert text.count("✓ reproduced") == 3 and "✗ differs" in text
    assert "5. **holds where tested (1 of 2 checks could run)**" in text
    assert "not testable in this run" in text


def test_conclusions_differ_with_the_deciding_figures():
    nf = [_row("PS", 16, "NF", 0.8), _row("RS", 16, "NF", 0.7), _row("RE", 16, "NF", 0.75)]
    f = [
        _row("PS", 16, "F", 1.5),
        _row("RS", 16, "F", 2.0),
        _row("CS", 15, "F", 0.9, basis="fourier"),
        _row("PS", 16, "F", 1.6, "tent", extent=7),
        _row("PS", 16, "F", 1.2, "lanczos", extent=9, tau=2.0),
    ]
    c = check_conclusions(nf + f)
    assert c[0].status == "✗" and "PS16 0.800 > RS16 0.700" in c[0].parts[1].figures
    assert c[1].status == "✗" and "RS16 2.000 ≥ PS16 1.500" in c[1].parts[1].figures
    assert c[1].parts[2].ok is False and "1.9×" in c[1].parts[2].figures
    assert c[2].status == "✗" and "tent 1.600 ≥ unfiltered 1.500" in c[2].parts[0].figures
    assert c[2].parts[1].ok is None  # no filtered PS16 under NF
    assert c[3].parts[0].ok is None  # no Mitchell: the ranking cannot be tested


def test_conclusions_not_testable_without_matching_rows():
    other = {**_row("PS", 16, "F", 1.0), "illuminants": "D65", "label": "day"}
    c = check_conclusions([other])
    assert [x.status for x in c] == ["not testable"] * 5
    assert "not testable in this run" in conclusions_markdown(c)


def test_optimise_side_by_side_three_rows(md):
    """Per target: the thesis's printed best (Table A.2 cell), the thesis grid on our data and
    the gradient optimum, each with the thesis's mean and ours/thesis; an optimum beyond
    e = 21 is flagged."""
    from types import SimpleNamespace

    from spectral_jax.study.optimise import (
        _side_by_side_table,
        default_radius_bounds,
        validate_optimise,
    )

    cfg = validate_optimise({"filters": {"mitchell": None}})  # thesis grid, default bounds
    grid = SimpleNamespace(
        solver="grid", mean=0.787, params={"radius": extent_to_radius(21, 16), "b": -0.4, "c": 1.2}
    )
    bfgs = SimpleNamespace(
        solver="optimistix-bfgs", mean=0.70, params={"radius": 3.3, "b": -1.9, "c": -0.7}
    )
    items = [("F: FL2+FL7+FL11", [bfgs, grid], ["radius", "b", "c"])]
    ((head, body),) = _tables(_side_by_side_table(cfg, "mitchell", 16, items))
    assert [r[1] for r in body] == [
        "thesis's printed best (NCS, 1,927 colours)",
        "thesis grid, our data",
        "gradient optimum (optimistix-bfgs)",
    ]
    printed = md_filters(md, "F")[(16, "mitchell")]  # 1.644 (0.793) e=19 b=−0.4 c=1.0
    assert all(r[head.index("thesis (NCS)")] == printed.split()[0] for r in body)
    assert body[0][head.index("extent e")] == "19" and body[1][head.index("extent e")] == "21"
    assert body[1][head.index("ours/thesis")] == f"{0.787 / 1.644:.2f}"
    assert body[2][head.index("extent e")] == f"{radius_to_extent(3.3, 16):.1f}"  # 35.2
    assert "outside the thesis's grid" in body[2][-1] and body[1][-1] == ""
    lo, hi = default_radius_bounds(16)
    assert lo == extent_to_radius(3, 16) and hi > 3.3  # the defaults hold grid and optimum
    for n in (4, 8, 16, 32):
        lo, hi = default_radius_bounds(n)
        assert lo <= extent_to_radius(3, n) and hi > extent_to_radius(21, n)
