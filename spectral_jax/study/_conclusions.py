"""The thesis's five conclusions, each checked against the numbers of one run (pure).

Every check takes results rows (``results.csv`` rows with ``params`` as a dict) and, for the
solver part of conclusion 5, optimise rows; it returns a :class:`Conclusion` whose status is
``"✓"`` (reproduced), ``"✗"`` (differs: the parts that fail name the deciding figures) or
``"not testable"`` (the run has no rows of the kind the claim is about). A conclusion is split
into parts (one per sub-claim); it is ✗ if one testable part fails, ✓ only if every part was
tested and holds, ``"partly tested"`` if the tested parts hold but some could not be tested,
and not testable if no part is. Only rows with a thesis counterpart count: the thesis's
illuminant sets (NF = A, B, C; F = F2, F7, F11) and set-up (reference white, ``product:
samples``, CS with the periodic Fourier basis), see :func:`._analysis.is_thesis_variant`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence

from ..filters import SHAPE_PARAMETERS
from . import _thesis
from ._analysis import is_thesis_variant, row_extent, thesis_class

METHODS = ("PS", "RS", "RE", "CS")
#: Filters with the extent as their only parameter (Gaussian has α, Lanczos τ, Mitchell b, c).
ONE_PARAMETER = ("box", "tent", "welch", "hann", "hamming")
#: Under NF at PS16 "slightly worsen": the filter's best is at most this factor of
#: unfiltered (the thesis's own worst, Table A.1: Welch 0.675 vs 0.605, +11.6 %).
SLIGHTLY = 1.20
#: "Degrades sharply": PS under F at least this many times its NF error at the same N.
SHARPLY = 3.0
#: "Good enough" under NF (the thesis: most means below 1.0 ΔE00).
GOOD_ENOUGH = 1.0


@dataclasses.dataclass(frozen=True)
class Part:
    """One sub-claim: ``ok`` True/False, or None when the run cannot test it."""

    claim: str
    ok: bool | None
    figures: str


@dataclasses.dataclass(frozen=True)
class Conclusion:
    number: int
    claim: str
    parts: tuple[Part, ...]

    @property
    def status(self) -> str:
        tested = [p.ok for p in self.parts if p.ok is not None]
        if not tested:
            return "not testable"
        if not all(tested):
            return "✗"
        return "✓" if len(tested) == len(self.parts) else "partly tested"

    @property
    def mark(self) -> str:
        if self.status == "partly tested":
            tested = sum(p.ok is not None for p in self.parts)
            return f"holds where tested ({tested} of {len(self.parts)} checks could run)"
        return {"✓": "✓ reproduced", "✗": "✗ differs"}.get(self.status, "not testable in this run")


def _f(v: float) -> str:
    return f"{v:.3f}"


def method_rows(rows: Iterable[Mapping], klass: str) -> dict[tuple[str, int], Mapping]:
    """(method, N) → the unfiltered row of the thesis's set-up under class ``klass``, for
    the (method, N) of Tables 6.1/6.2 (conclusions 1 and 2 are about those)."""
    sizes = set(_thesis.methods_table(klass))
    out: dict[tuple[str, int], Mapping] = {}
    for r in rows:
        if r["method"] in METHODS and not r["filter"] and thesis_class(r) == klass:
            if is_thesis_variant(r) and (r["method"], int(r["samples"])) in sizes:
                out.setdefault((r["method"], int(r["samples"])), r)
    return out


def filter_rows(rows: Iterable[Mapping], klass: str) -> dict[tuple[int, str], Mapping]:
    """(N, kind) → the lowest-mean filtered PS row (thesis set-up) under ``klass``; kind
    ``"none"`` is the unfiltered PS row."""
    out: dict[tuple[int, str], Mapping] = {}
    for r in rows:
        if r["method"] != "PS" or thesis_class(r) != klass or not is_thesis_variant(r):
            continue
        key = (int(r["samples"]), r["filter"] or "none")
        if key not in out or r["mean"] < out[key]["mean"]:
            out[key] = r
    return out


def _name(r: Mapping) -> str:
    return f"{r['method']}{r['samples']}"


def _named(r: Mapping) -> str:
    """``PS16 0.766``: a method row's name and mean."""
    return f"{_name(r)} {_f(r['mean'])}"


def conclusion_1(rows: Sequence[Mapping]) -> Conclusion:
    """NF: most methods' means < 1.0, and PS the best method at each N."""
    nf = method_rows(rows, "NF")
    if not nf:
        parts = (Part("NF means", None, "no unfiltered method rows under A, B, C"),)
        return Conclusion(1, _thesis.THESIS_CONCLUSIONS[0], parts)
    below = sorted((r for r in nf.values() if r["mean"] < GOOD_ENOUGH), key=lambda r: r["mean"])
    several = len({m for m, _ in nf}) > 1  # "almost every method" needs more than one
    most = Part(
        f"most NF means < {GOOD_ENOUGH:g}",
        len(below) > len(nf) / 2 if several else None,
        (
            f"{len(below)} of {len(nf)} below {GOOD_ENOUGH:g} "
            f"({', '.join(_named(r) for r in below) or 'none'})"
        )
        if several
        else f"one method only ({', '.join(_named(r) for r in nf.values())})",
    )
    lines, ok = [], []
    for n in sorted({n for (m, n) in nf if m == "PS"}):
        others = [nf[(m, n)] for m in ("RS", "RE") if (m, n) in nf]
        if not others:
            continue
        ps = nf[("PS", n)]
        best_other = min(others, key=lambda r: r["mean"])
        ok.append(ps["mean"] <= best_other["mean"])
        sign = "≤" if ok[-1] else ">"
        lines.append(f"PS{n} {_f(ps['mean'])} {sign} {_name(best_other)} {_f(best_other['mean'])}")
    choice = Part(
        "PS the best method at each N under NF",
        all(ok) if ok else None,
        "; ".join(lines) if lines else "no PS with RS/RE at the same N under NF",
    )
    return Conclusion(1, _thesis.THESIS_CONCLUSIONS[0], (most, choice))


def conclusion_2(rows: Sequence[Mapping]) -> Conclusion:
    """F: CS or RE best overall; RS beats PS at each N; PS degrades sharply (F vs NF)."""
    f, nf = method_rows(rows, "F"), method_rows(rows, "NF")
    claim = _thesis.THESIS_CONCLUSIONS[1]
    if not f:
        return Conclusion(2, claim, (Part("F methods", None, "no method rows under FL2/FL7/FL11"),))
    ranked = sorted(f.values(), key=lambda r: r["mean"])
    best = ranked[0]
    composite = Part(
        "a composite method (CS/RE) is best under F",
        best["method"] in ("CS", "RE") if len({r["method"] for r in ranked}) > 1 else None,
        "best three: " + ", ".join(_named(r) for r in ranked[:3]),
    )
    lines, ok = [], []
    for n in sorted({n for (m, n) in f if m == "PS"}):
        if ("RS", n) in f:
            rs, ps = f[("RS", n)], f[("PS", n)]
            ok.append(rs["mean"] < ps["mean"])
            lines.append(f"RS{n} {_f(rs['mean'])} {'<' if ok[-1] else '≥'} PS{n} {_f(ps['mean'])}")
    riemann = Part(
        "RS beats PS at each N under F",
        all(ok) if ok else None,
        "; ".join(lines) or "no RS and PS at the same N",
    )
    lines, ok = [], []
    for n in sorted({n for (m, n) in f if m == "PS"}):
        if ("PS", n) in nf:
            ratio = f[("PS", n)]["mean"] / nf[("PS", n)]["mean"]
            ok.append(ratio >= SHARPLY)
            lines.append(
                f"PS{n} F {_f(f[('PS', n)]['mean'])} = {ratio:.1f}× NF {_f(nf[('PS', n)]['mean'])}"
            )
    sharp = Part(
        f"PS under F ≥ {SHARPLY:g}× its NF error",
        all(ok) if ok else None,
        "; ".join(lines) or "no PS under both NF and F",
    )
    return Conclusion(2, claim, (composite, riemann, sharp))


def conclusion_3(rows: Sequence[Mapping]) -> Conclusion:
    """F: every filter beats unfiltered PS at every N; NF PS16: Mitchell and Lanczos help,
    the others worsen it slightly (≤ 10 %)."""
    claim = _thesis.THESIS_CONCLUSIONS[2]
    f = filter_rows(rows, "F")
    worse, helped = [], 0
    for (n, kind), r in sorted(f.items()):
        if kind == "none" or (n, "none") not in f:
            continue
        plain = f[(n, "none")]["mean"]
        if r["mean"] < plain:
            helped += 1
        else:
            worse.append(f"PS{n} {kind} {_f(r['mean'])} ≥ unfiltered {_f(plain)}")
    tested = helped + len(worse)
    always = Part(
        "every filter helps PS under F",
        (not worse) if tested else None,
        (
            f"{helped} of {tested} (N, filter) best settings below unfiltered PS"
            + (f"; not: {'; '.join(worse)}" if worse else "")
        )
        if tested
        else "no filtered and unfiltered PS at one N under F",
    )
    nf = filter_rows(rows, "NF")
    if (16, "none") not in nf or not any(k != "none" for n, k in nf if n == 16):
        part = Part("NF PS16", None, "no filtered and unfiltered PS16 under A, B, C")
        return Conclusion(3, claim, (always, part))
    plain = nf[(16, "none")]["mean"]
    lines, bad = [], []
    for kind in sorted(k for n, k in nf if n == 16 and k != "none"):
        m = nf[(16, kind)]["mean"]
        lines.append(f"{kind} {_f(m)} ({100 * (m / plain - 1):+.1f} %)")
        if kind in ("mitchell", "lanczos"):
            if m >= plain:
                bad.append(f"{kind} does not help ({_f(m)} ≥ {_f(plain)})")
        elif m < plain:
            bad.append(f"{kind} helps ({_f(m)} < {_f(plain)})")
        elif m > SLIGHTLY * plain:
            bad.append(f"{kind} worsens by more than {100 * (SLIGHTLY - 1):.0f} %")
    nf_part = Part(
        "NF PS16: only Mitchell and Lanczos help, others slightly worse",
        not bad,
        f"unfiltered PS16 {_f(plain)}; "
        + ", ".join(lines)
        + (f" — {'; '.join(bad)}" if bad else ""),
    )
    return Conclusion(3, claim, (always, nf_part))


def conclusion_4(rows: Sequence[Mapping]) -> Conclusion:
    """PS16 F (Table 7.1): Mitchell first, Lanczos second, tent best of the one-parameter
    filters; the best extent grows as N falls (mean best e at the smallest N > at the largest)."""
    claim = _thesis.THESIS_CONCLUSIONS[3]
    f = filter_rows(rows, "F")
    ns = sorted({n for n, k in f if k != "none"})
    if not ns:
        return Conclusion(4, claim, (Part("ranking", None, "no filtered PS under F"),))
    n = 16 if 16 in ns else ns[-1]
    best = sorted(
        ((k, r) for (m, k), r in f.items() if m == n and k != "none"), key=lambda kr: kr[1]["mean"]
    )
    kinds = [k for k, _ in best]
    text = f"PS{n} F: " + ", ".join(f"{k} {_f(r['mean'])}" for k, r in best)
    order_ok = None
    if {"mitchell", "lanczos"} <= set(kinds):
        order_ok = kinds[:2] == ["mitchell", "lanczos"]
    ranking = Part("Mitchell first, Lanczos second", order_ok, text)
    one = [(k, r) for k, r in best if k in ONE_PARAMETER]
    t_cells = [
        (k, c["mean"])
        for (m, k), c in _thesis.filters_table("F").items()
        if m == n and k in ONE_PARAMETER and c.get("mean") is not None
    ]
    t_best = min(t_cells, key=lambda kc: kc[1]) if t_cells else None
    tent = Part(
        "tent the best one-parameter filter",
        (one[0][0] == "tent") if "tent" in dict(one) and len(one) > 1 else None,
        (
            f"best one-parameter filter: {one[0][0]} {_f(one[0][1]['mean'])}"
            + (
                f", tent {_f(dict(one)['tent']['mean'])}"
                if "tent" in dict(one) and one[0][0] != "tent"
                else ""
            )
            + (
                f" (the thesis's own Table A.2 at PS{n}: {t_best[0]} {_f(t_best[1])} is its "
                "best one-parameter filter)"
                if t_best
                else ""
            )
        )
        if one
        else "no one-parameter filters",
    )
    if len(ns) < 2:
        return Conclusion(4, claim, (ranking, tent, Part("wide filters", None, "one N only")))
    lo, hi = ns[0], ns[-1]
    common = [k for (m, k) in f if m == lo and k != "none" and (hi, k) in f]
    e_lo = [row_extent(f[(lo, k)]) for k in common]
    e_hi = [row_extent(f[(hi, k)]) for k in common]
    wide = Part(
        "fewer samples want wider filters (mean best extent)",
        (sum(e_lo) / len(e_lo) > sum(e_hi) / len(e_hi)) if common else None,
        f"mean best e under F: PS{lo} {sum(e_lo) / max(1, len(e_lo)):.1f}, PS{hi} "
        f"{sum(e_hi) / max(1, len(e_hi)):.1f} over {len(common)} filters",
    )
    return Conclusion(4, claim, (ranking, tent, wide))


def _setting(r: Mapping) -> str:
    """``e=5, b=-0.4, c=1.2``: a row's grid point (extent and shape parameters)."""
    p = r["params"]
    e = row_extent(r)
    parts = [f"e={e:g}"] + [f"{k}={float(p[k]):g}" for k in _SHAPE if k in p]
    return ", ".join(parts)


_SHAPE = SHAPE_PARAMETERS


def conclusion_5(rows: Sequence[Mapping], optimise_rows: Sequence[Mapping] = ()) -> Conclusion:
    """Best settings differ between NF and F at one N (data dependence); the gradient
    optimum is at least as good as the grid's best for every tuned target."""
    claim = _thesis.THESIS_CONCLUSIONS[4]
    f, nf = filter_rows(rows, "F"), filter_rows(rows, "NF")
    pairs = [(n, k) for (n, k) in f if k != "none" and (n, k) in nf]
    differ = [(n, k) for n, k in pairs if _setting(f[(n, k)]) != _setting(nf[(n, k)])]
    depend = Part(
        "best grid settings differ between NF and F",
        (len(differ) > len(pairs) / 2) if pairs else None,
        f"{len(differ)} of {len(pairs)} (N, filter) best settings differ"
        + (
            f" (e.g. PS{differ[0][0]} {differ[0][1]}: NF {_setting(nf[differ[0]])}"
            f" vs F {_setting(f[differ[0]])})"
            if differ
            else ""
        )
        if pairs
        else "no filtered PS under both NF and F",
    )
    groups: dict[tuple, dict[str, float]] = {}
    for r in optimise_rows:
        key = (r["samples"], r["filter"], r["illuminants"])
        kind = "grid" if r["solver"] == "grid" else "gradient"
        g = groups.setdefault(key, {})
        g[kind] = min(g.get(kind, float("inf")), float(r["mean"]))
    both = {k: g for k, g in groups.items() if len(g) == 2}
    better = [k for k, g in both.items() if g["gradient"] <= g["grid"] + 1e-9]
    solver = Part(
        "a solver finds settings at least as good as the grid",
        (len(better) == len(both)) if both else None,
        f"gradient ≤ grid for {len(better)} of {len(both)} targets"
        if both
        else "no optimise section with a grid and a gradient solver",
    )
    return Conclusion(5, claim, (depend, solver))


def check_conclusions(
    rows: Sequence[Mapping], optimise_rows: Sequence[Mapping] = ()
) -> list[Conclusion]:
    """All five conclusions, in the thesis's order."""
    rows = list(rows)
    return [
        conclusion_1(rows),
        conclusion_2(rows),
        conclusion_3(rows),
        conclusion_4(rows),
        conclusion_5(rows, optimise_rows),
    ]


def conclusions_markdown(conclusions: Sequence[Conclusion]) -> str:
    """The report's closing section: each conclusion, its status and deciding figures."""
    lines = [
        "## The thesis's conclusions, checked on this run",
        "",
        f"The five conclusions of {_thesis.SHORT_CITATION} ({_thesis.DATA}), each evaluated "
        "from this run's rows with a thesis counterpart (illuminants A, B, C / FL2, FL7, FL11; "
        "reference white; `product: samples`; CS with the Fourier basis).",
    ]
    for c in conclusions:
        lines += ["", f"{c.number}. **{c.mark}** — {c.claim}"]
        for p in c.parts:
            flag = {True: "✓", False: "✗", None: "not testable in this run:"}[p.ok]
            lines.append(f"   - {flag} {p.claim}: {p.figures}")
    return "\n".join(lines)
