"""Mean ΔE00 of PS / RS / RE / CS on ``builtin`` under NF (A, B, C) and F (FL2, FL7, FL11).

Run: ``.venv/bin/python experiments/methods_table.py [--out tables.md]``

Table 1: PS, RS, RE at 8/16/32 and CS at 5/7/11/15 coefficients (default cosine basis, and
the periodic Fourier basis beside it), with the stored size per spectrum (CS/RE: the mean of
``stored_size``, i.e. n plus 2 per spike node, over the illuminants S and the reflectances R).
Table 2: PS8/16/32 in both product modes (``samples``, the thesis; ``interpolants``, what
spectral renderers compute). Thesis figures (NCS atlas) are printed beside ours (public
data) when :mod:`spectral_jax.study._thesis` has them.
"""

from __future__ import annotations

import argparse
import importlib
import time

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import spectral_jax as sj  # noqa: E402
from spectral_jax.evaluation import resolve_illuminants  # noqa: E402

CLASSES = {"NF": ["A", "B", "C"], "F": ["FL2", "FL7", "FL11"]}
ROWS = [("PS", n) for n in (8, 16, 32)]
ROWS += [("RS", n) for n in (8, 16, 32)]
ROWS += [("RE", n) for n in (8, 16, 32)]
ROWS += [("CS", m) for m in (5, 7, 11, 15)]


def thesis_tables() -> dict[str, dict]:
    """Tables 6.1 (NF) and 6.2 (F) of the thesis by class, {} when the module is absent."""
    try:
        mod = importlib.import_module("spectral_jax.study._thesis")
    except ImportError:
        return {}
    return {"NF": mod.THESIS_TABLE_6_1, "F": mod.THESIS_TABLE_6_2}


def thesis_mean(tables, key) -> str:
    """The thesis's mean for (method, N, class), printed as the thesis prints it."""
    method, n, cls = key
    entry = tables.get(cls, {}).get((method, n))
    if entry is None or entry.get("mean") is None:
        return "—"
    return f"{float(entry['mean']):.3f}"


def mean_de(refl, method, samples, illum, **options) -> float:
    rep = sj.representation(method, samples, **options)
    return float(np.mean(np.asarray(sj.Evaluator(rep, illum, refl).delta_e())))


def stored(method, samples, spectra, **options) -> float:
    rep = sj.representation(method, samples, **options)
    return float(np.mean(np.asarray(rep.stored_size(spectra))))


def _fmt_n(n_s: float, n_r: float) -> str:
    f = lambda v: f"{v:.0f}" if float(v).is_integer() else f"{v:.2f}"  # noqa: E731
    return f(n_s) if n_s == n_r else f"{f(n_s)} / {f(n_r)}"


def table_methods(refl, illums, tables) -> str:
    head = ["method", "n (NF)", "n (F)", "ΔE00 NF", "ΔE00 F", "CS fourier NF", "CS fourier F"]
    if tables:
        head += ["thesis NF", "thesis F"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for method, n in ROWS:
        cells = [f"{method}{n}"]
        for cls in CLASSES:
            cells.append(_fmt_n(stored(method, n, illums[cls]), stored(method, n, refl)))
        for cls in CLASSES:
            cells.append(f"{mean_de(refl, method, n, illums[cls]):.3f}")
        for cls in CLASSES:
            if method == "CS":
                cells.append(f"{mean_de(refl, method, n, illums[cls], basis='fourier'):.3f}")
            else:
                cells.append("—")
        if tables:
            cells += [thesis_mean(tables, (method, n, cls)) for cls in CLASSES]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def table_products(refl, illums, tables) -> str:
    head = ["method", "NF samples", "NF interpolants", "F samples", "F interpolants"]
    if tables:
        head += ["thesis NF", "thesis F"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for n in (8, 16, 32):
        cells = [f"PS{n}"]
        for cls in CLASSES:
            for product in ("samples", "interpolants"):
                cells.append(f"{mean_de(refl, 'PS', n, illums[cls], product=product):.3f}")
        if tables:
            cells += [thesis_mean(tables, ("PS", n, cls)) for cls in CLASSES]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> str:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="also write the tables (markdown) to this path")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    _, refl = sj.datasets.reflectances("builtin")
    refl = np.asarray(refl)
    illums = {cls: np.asarray(resolve_illuminants(names)[1]) for cls, names in CLASSES.items()}
    tables = thesis_tables()
    segmented = {
        f"{m}{n}": int(np.sum(np.asarray(sj.representation(m, n).stored_size(refl)) > n))
        for m, n in (("RE", 16), ("CS", 7))
    }
    parts = [
        f"# Mean ΔE00 on `builtin` ({refl.shape[0]} reflectances), NF = A, B, C; "
        "F = FL2, FL7, FL11",
        "",
        "## Table 1: methods (white: reference; PS without a filter, product: samples)",
        "",
        "n = stored values per spectrum; CS/RE: mean `stored_size` (n + 2 per spike node), "
        "shown as `illuminants / reflectances` where they differ. CS uses the cosine basis; "
        "the Fourier columns use the periodic series (rings at 380/780 nm, SPEC §3 b). "
        f"Reflectances segmented as spiky: RE16 {segmented['RE16']}, CS7 {segmented['CS7']} "
        f"of {refl.shape[0]}.",
        "",
        table_methods(refl, illums, tables),
        "",
        "## Table 2: PS product modes (no filter)",
        "",
        table_products(refl, illums, tables),
        "",
        (
            "thesis figures: from spectral_jax.study._thesis (NCS atlas; ours: public data)"
            if tables
            else "thesis figures: not available"
        ),
        "",
        f"wall time {time.perf_counter() - t0:.1f} s",
    ]
    text = "\n".join(parts)
    print(text)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
    return text


if __name__ == "__main__":
    main()
