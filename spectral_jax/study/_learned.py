"""The ``learned:`` section of a study config: a held-out protocol for every knob of PS-N.

The config names train, validation and test sets of lights and materials, the knobs
(tuned Mitchell and Lanczos, separate filters, learned wavelengths, the free-form
prefilter …, :data:`spectral_jax.solvers.HELD_OUT_KNOBS`), the PS sizes and the free-form
prefilter's regularisation and early-stopping options. :func:`run_learned` calls
:func:`spectral_jax.solvers.held_out` once per size and writes ``learned.csv``
(:data:`LEARNED_COLUMNS`: one row per size × knob × split × material set × light, the
mean ΔE00 over the set's materials), ``learned_curve.csv`` (:data:`CURVE_COLUMNS`: the
free-form prefilter's train and validation ΔE00 against L-BFGS iterations, per
smoothness candidate and for the long run to ``late_factor`` × the stop), ``learned.json``
(every tuned filter, with the free matrices, as :func:`spectral_jax.evaluate` takes it)
and two figures per size: the iteration curve and the learned rows beside the tuned
Mitchell's weights they started from. :func:`learned_markdown` is the report's section,
from ``learned.json`` alone. A test material set given as a CSV path with
``missing: skip`` is left out (and named in the report) when the file is absent.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import model_validator

from .._limits import finite_number
from ..datasets import illuminant_names, is_csv_path, reflectances
from ..representations import HELD_OUT_KNOBS, check_knobs
from ._errors import ConfigError, Invalid, below, choice, did_you_mean, expect
from ._io import atomic_write_json, atomic_write_text, csv_text, save_png
from ._models import Model, _v, capped, lifted, numbers, positive_int, shown, within_cap

LEARNED_COLUMNS = (
    "samples",
    "knob",
    "label",
    "parameters",
    "split",
    "reflectances",
    "light",
    "group",
    "de00",
)
CURVE_COLUMNS = ("samples", "run", "smoothness", "iteration", "objective", "train", "validation")
ROW_MODES = ("penalty", "sum")
SPLITS = ("train", "validation", "test")


def light_group(light: str) -> str:
    """The CIE F series (FL…) is "F"; every other light (A, B, C, D65, LEDs, HP1) "NF"."""
    return "F" if light.startswith("FL") else "NF"


def _light_list(v: Any) -> tuple[str, ...]:
    expect(v, list, "a list of illuminant names")
    if not v:
        raise Invalid("empty list")
    for i, n in enumerate(v):
        with below(f"[{i}]"):
            expect(n, str, "an illuminant name")
    if len(set(v)) != len(v):
        raise Invalid(f"names repeat in {v}")
    return tuple(v)


def _sources(v: Any) -> tuple[str, ...]:
    items = v if isinstance(v, list) else [v]
    if not items:
        raise Invalid("empty list")
    for i, s in enumerate(items):
        with below(f"[{i}]" if isinstance(v, list) else ""):
            expect(s, str, "a reflectance set name or a CSV path")
    return tuple(items)


class LearnedSplit(Model):
    """One split: lights × material sets (built-in names or CSV paths)."""

    what: ClassVar[str] = "a mapping with 'illuminants' and 'reflectances'"
    illuminants: _v(_light_list, tuple)
    reflectances: _v(_sources, tuple)
    missing: _v(lambda v: choice(v, ("error", "skip"), "missing mode"), str) = "error"


def _nonneg(v: Any) -> float:
    if isinstance(v, bool) or not finite_number(v) or v < 0:
        raise Invalid(f"expected a finite number ≥ 0, got {shown(v)}")
    return float(v)


def _bandwidth(v: Any) -> float | None:
    return None if v is None else _nonneg(v)


def _late(v: Any) -> float:
    if isinstance(v, bool) or not finite_number(v) or v < 1:
        raise Invalid(f"expected a number ≥ 1, got {shown(v)}")
    return float(v)


def _patience(v: Any) -> int | None:
    return None if v is None else positive_int(v)


class LearnedFree(Model):
    """The free-form prefilter's regularisation and early stopping
    (:func:`spectral_jax.solvers.tune_free`)."""

    smoothness: numbers() = (0.0,)
    rows: _v(lambda v: None if v is None else choice(v, ROW_MODES, "rows mode"), Any) = None
    rows_weight: _v(_nonneg, float) = 1.0
    bandwidth: _v(_bandwidth, Any) = None
    max_steps: _v(positive_int, int) = 1500
    validate_every: _v(positive_int, int) = 20
    patience: _v(_patience, Any) = 15
    late_factor: _v(_late, float) = 3.0

    @model_validator(mode="after")
    def _rules(self):
        if any(x < 0 for x in self.smoothness):
            raise Invalid(f"values must be ≥ 0, got {shown(list(self.smoothness))}", ".smoothness")
        return self


def _knobs(v: Any) -> tuple[str, ...]:
    return lifted(check_knobs, v, at="")


def _sizes(v: Any) -> tuple[int, ...]:
    items = v if isinstance(v, list) else [v]
    if not items:
        raise Invalid("empty list")
    out = []
    for i, n in enumerate(items):
        with below(f"[{i}]" if isinstance(v, list) else ""):
            n = positive_int(n)
            if n < 3:
                raise Invalid(f"PS-N needs N ≥ 3 here (learned wavelengths: N − 2 ≥ 1), got {n}")
            out.append(n)
    if len(set(out)) != len(out):
        raise Invalid(f"sizes repeat in {items}")
    within_cap("samples", out)
    return tuple(out)


def _free(v: Any) -> Any:
    from ._models import _validate

    return _validate(LearnedFree, {} if v is None else v)


class Learned(Model):
    """The ``learned:`` section: the held-out protocol (:mod:`._learned`)."""

    what: ClassVar[str] = "a mapping (see docs/config.md)"
    samples: _v(_sizes, tuple) = (16,)
    train: LearnedSplit
    validation: LearnedSplit
    test: LearnedSplit
    knobs: _v(_knobs, tuple) = HELD_OUT_KNOBS
    starts: capped("starts") = 6
    kernel_steps: _v(positive_int, int) = 200
    free: _v(_free) = None

    @model_validator(mode="after")
    def _rules(self):
        for name in ("train", "validation"):
            split = getattr(self, name)
            if len(split.reflectances) != 1:
                raise Invalid("needs exactly one material set (tuning and stopping use one)",
                              f".{name}.reflectances")  # fmt: skip
            if split.missing != "error":
                raise Invalid("only a test set may be skipped when absent", f".{name}.missing")
        return self


def _source(spec: str, where: str, base_dir: Path, skip: bool, resolve) -> dict | None:
    """One material set → {name, source, sha256} by ``resolve`` (the top-level
    ``reflectances``' resolver), or None for an absent CSV with ``missing: skip``."""
    if skip and is_csv_path(spec) and not os.path.lexists(os.path.abspath(base_dir / spec)):
        return None
    src = resolve(spec, where, base_dir)
    return {"name": src.name, "source": src.source, "sha256": src.sha256}


def resolve_learned(m: Learned, base_dir: Path, resolve_source) -> dict:
    """The validated section → its resolved, JSON-able form (part of the config hash):
    illuminant names checked, CSV paths absolute with their sha256, absent test CSVs with
    ``missing: skip`` listed under ``skipped``. ``resolve_source(spec, where, base_dir)``
    resolves one material set as the config's top-level ``reflectances`` are (a
    :class:`~._schema.ReflectanceSource`)."""
    valid = illuminant_names()
    splits, skipped = {}, []
    for name in SPLITS:
        split = getattr(m, name)
        for i, n in enumerate(split.illuminants):
            if n not in valid:
                raise ConfigError(
                    f"learned.{name}.illuminants[{i}]: unknown illuminant {n!r}"
                    f"{did_you_mean(n, valid)}"
                )
        sets = []
        for i, s in enumerate(split.reflectances):
            src = _source(
                s,
                f"learned.{name}.reflectances[{i}]",
                base_dir,
                split.missing == "skip",
                resolve_source,
            )
            if src is None:
                skipped.append(str(Path(os.path.abspath(base_dir / s))))
            else:
                sets.append(src)
        names = [s["name"] for s in sets]
        if len(set(names)) != len(names):
            raise ConfigError(f"learned.{name}.reflectances: two entries share a set name")
        if not sets:
            raise ConfigError(f"learned.{name}.reflectances: every material set is absent")
        splits[name] = {"illuminants": list(split.illuminants), "reflectances": sets}
    free = m.free or LearnedFree()
    return {
        "samples": list(m.samples),
        **splits,
        "skipped": skipped,
        "knobs": list(m.knobs),
        "starts": m.starts,
        "kernel_steps": m.kernel_steps,
        "free": {k: (list(v) if isinstance(v, tuple) else v) for k, v in free.model_dump().items()},
    }


# -- running --------------------------------------------------------------------------------


def _split(spec: Mapping):
    from ..solvers import HeldOutSplit

    mats = {s["name"]: np.asarray(reflectances(s["source"])[1]) for s in spec["reflectances"]}
    return HeldOutSplit(tuple(spec["illuminants"]), mats)


def _plain(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, np.ndarray | list | tuple):
        return np.asarray(x, float).tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x


def _result_json(r) -> dict:
    """A :class:`~spectral_jax.solvers.HeldOutResult` as JSON-able data."""
    return {
        "samples": r.samples,
        "knobs": [
            {
                "knob": k.knob,
                "label": k.label,
                "parameters": k.parameters,
                "params": _plain(k.params),
                "filter": _plain(k.filter),
                "wavelengths": None if k.wavelengths is None else _plain(k.wavelengths),
                "scores": k.scores,
                "on_bound": k.on_bound,
                "tuned_s": k.tuned_s,
            }
            for k in r.knobs
        ],
        "candidates": [
            {
                "smoothness": c.smoothness,
                "best_iteration": c.best_iteration,
                "iterations": c.iterations,
                "stopped": c.stopped,
                "train": c.train,
                "validation": c.validation,
                "validation_se": c.validation_se,
                "wall_s": c.wall_s,
                "test": c.test,
            }
            for c in r.candidates
        ],
        "curves": {f"{c.smoothness:g}": c.curve for c in r.candidates},
        "chosen": r.chosen,
        "long_curve": r.long_curve,
        "start_weights": None if r.start_weights is None else _plain(r.start_weights),
        "weights": None if r.weights is None else _plain(r.weights),
        "materials": r.materials,
        "wall_s": r.wall_s,
    }


def _csv_rows(res: Mapping) -> list[dict]:
    rows = []
    for k in res["knobs"]:
        for split, sets in k["scores"].items():
            for set_name, lights in sets.items():
                for light, v in lights.items():
                    rows.append(
                        {
                            "samples": res["samples"],
                            "knob": k["knob"],
                            "label": k["label"],
                            "parameters": k["parameters"],
                            "split": split,
                            "reflectances": set_name,
                            "light": light,
                            "group": light_group(light),
                            "de00": v,
                        }
                    )
    return rows


def _curve_rows(res: Mapping) -> list[dict]:
    rows = []
    runs = [(f"smoothness {s}", float(s), c) for s, c in res["curves"].items()]
    if res["long_curve"]:
        runs.append(("long", res["chosen"]["smoothness"], res["long_curve"]))
    for run, s, curve in runs:
        for p in curve:
            rows.append({"samples": res["samples"], "run": run, "smoothness": s, **p})
    return rows


def run_learned(
    section: Mapping,
    out_dir: str | Path,
    progress: bool = False,
    cache: Path | None = None,
    key: str | None = None,
) -> dict[str, Any]:
    """Run a resolved ``learned:`` section into ``out_dir`` (module docstring). Returns
    ``results`` (one JSON-able result per size), ``markdown`` and ``figures``. With
    ``cache`` (a JSON file) each finished size is saved there under ``key`` (the config
    hash), and the sizes it holds for that key are not tuned again (a resumed run)."""
    from ..solvers import held_out

    out = Path(out_dir)
    train = _split(section["train"])
    validation = _split(section["validation"])
    test_split = _split(section["test"])
    tests = {
        f"test {name}": type(test_split)(test_split.lights, {name: refl})
        for name, refl in test_split.materials.items()
    }
    free = section["free"]
    log = (lambda line: print(line, file=sys.stderr, flush=True)) if progress else None
    done: dict[int, dict] = {}
    if cache is not None and cache.exists():
        try:
            saved = json.loads(cache.read_text(encoding="utf-8"))
            if saved.get("config_hash") == key:
                done = {int(r["samples"]): r for r in saved.get("results", [])}
        except (ValueError, KeyError, TypeError):
            done = {}
    results = []
    for n in section["samples"]:
        if n in done:
            results.append(done[n])
            continue
        r = held_out(
            n,
            train,
            validation,
            tests,
            knobs=section["knobs"],
            smoothness=free["smoothness"],
            rows=free["rows"],
            rows_weight=free["rows_weight"],
            bandwidth=free["bandwidth"],
            max_steps=free["max_steps"],
            validate_every=free["validate_every"],
            patience=free["patience"],
            late_factor=free["late_factor"],
            starts=section["starts"],
            kernel_steps=section["kernel_steps"],
            log=log,
        )
        results.append(_result_json(r))
        if cache is not None:
            atomic_write_json(cache, {"config_hash": key, "results": results})
    atomic_write_json(out / "learned.json", {"section": dict(section), "results": results})
    rows = [row for res in results for row in _csv_rows(res)]
    atomic_write_text(out / "learned.csv", csv_text(rows, LEARNED_COLUMNS))
    curves = [row for res in results for row in _curve_rows(res)]
    atomic_write_text(out / "learned_curve.csv", csv_text(curves, CURVE_COLUMNS))
    figures = []
    for res in results:
        figures += write_learned_figures(res, out)
    return {
        "results": results,
        "markdown": learned_markdown(results, section, out, figures=figures),
        "figures": [str(p) for p in figures],
    }


# -- figures ----------------------------------------------------------------------------------


def write_learned_figures(res: Mapping, out: Path) -> list[Path]:
    """``learned_curve_ps<N>.png`` and ``learned_rows_ps<N>.png`` (none without the
    free-form knob)."""
    if not res["long_curve"]:
        return []
    import matplotlib.pyplot as plt

    from . import _mpl  # noqa: F401  (the Agg backend)

    n, ch = res["samples"], res["chosen"]
    s = ch["smoothness"]
    long = res["long_curve"]
    its = [c["iteration"] for c in long]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(its, [c["train"] for c in long], label=f"train, smoothness {s:g}")
    ax.plot(its, [c["validation"] for c in long], label=f"validation, smoothness {s:g}")
    for key, curve in res["curves"].items():
        if float(key) != s:
            ax.plot(
                [p["iteration"] for p in curve],
                [p["validation"] for p in curve],
                lw=0.6,
                alpha=0.6,
                label=f"validation, smoothness {key}",
            )
    ax.axvline(ch["stop"], color="k", ls="--", lw=0.8, label=f"early stop ({ch['stop']})")
    ax.axvline(
        ch["late_iteration"],
        color="grey",
        ls=":",
        lw=0.8,
        label=f"{ch['late_factor']:g}× ({ch['late_iteration']})",
    )
    ax.set(xlabel="L-BFGS iteration", ylabel="mean ΔE00", yscale="log",
           title=f"PS{n} free-form prefilter")  # fmt: skip
    ax.legend(fontsize=7)
    fig.tight_layout()
    paths = [save_png(fig, out / f"learned_curve_ps{n}.png", dpi=110)]
    plt.close(fig)
    lam = np.arange(380, 781, 5)
    w0, w = np.asarray(res["start_weights"]), np.asarray(res["weights"])
    cols = 4
    nrows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(nrows, cols, figsize=(11, 1.7 * nrows + 0.8), sharex=True,
                             sharey=True, squeeze=False)  # fmt: skip
    for i, ax in enumerate(np.ravel(axes)):
        if i >= n:
            ax.axis("off")
            continue
        ax.plot(lam, w0[i], color="grey", lw=1, label="tuned Mitchell (start)")
        ax.plot(lam, w[i], color="C3", lw=1, label="learned")
        ax.plot(lam, 5 * (w[i] - w0[i]), color="C0", lw=0.7, ls=":", label="5 × difference")
        ax.set_title(f"sample {i} ({380 + i * 400 / (n - 1):.0f} nm)", fontsize=8)
    np.ravel(axes)[0].legend(fontsize=7)
    fig.supxlabel("dense wavelength (nm)")
    fig.supylabel("weight")
    fig.tight_layout()
    paths.append(save_png(fig, out / f"learned_rows_ps{n}.png", dpi=100))
    plt.close(fig)
    return paths


# -- the report's section -----------------------------------------------------------------------


def _mean(d: Mapping[str, float]) -> float:
    return float(np.mean(list(d.values())))


def _group_means(d: Mapping[str, float]) -> tuple[str, str]:
    """Mean over the NF lights and over the F lights ("—" for a group with none)."""
    out = []
    for g in ("NF", "F"):
        vs = [v for k, v in d.items() if light_group(k) == g]
        out.append(f"{np.mean(vs):.4f}" if vs else "—")
    return out[0], out[1]


def _table(header: list[str], body: list[list]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    cell = lambda c: str(c).replace("|", "\\|")  # noqa: E731  (a label's "|" is no column)
    return lines + ["| " + " | ".join(cell(c) for c in row) + " |" for row in body]


def _columns(res: Mapping) -> list[tuple[str, str]]:
    """(split, material set) of every score column, train first."""
    k = res["knobs"][0]["scores"]
    return [(split, s) for split in k for s in k[split]]


def _col_name(split: str, set_name: str) -> str:
    return split if split in ("train", "validation") else f"test {set_name}"


def learned_markdown(
    results: list[Mapping],
    section: Mapping,
    base: Path,
    prefix: str = "",
    figures: list[Path] | None = None,
) -> str:
    """The report's section for the ``learned:`` results (one per size): the must-show
    table per test light (learned vs the tuned Mitchell, their ratio and the error at
    ``late_factor`` × the stop), the smoothness choice, the what-generalises table (knob,
    parameters, train, validation, test; NF and F), per-light tables of every split and
    material set, and the figures (in ``base``, linked as ``prefix`` + name: those of
    ``figures``, else those on disk; a figure painter may still be saving them); only the
    parts the run produced."""
    drawn = None if figures is None else {Path(f).name for f in figures}
    tr, va, te = section["train"], section["validation"], section["test"]

    def names(split):
        return (
            ", ".join(split["illuminants"])
            + " × "
            + ", ".join(f"`{s['name']}`" for s in split["reflectances"])
        )

    free = section["free"]
    lines = [
        "## Learned prefilter: what generalises (held-out protocol)",
        "",
        f"- **train**: {names(tr)};",
        f"- **validation**: {names(va)};",
        f"- **test**: {names(te)}.",
    ]
    if section.get("skipped"):
        lines.append(f"- absent, left out: {', '.join(section['skipped'])}.")
    lines += [
        "",
        "Every knob is tuned on the training data only (PS-N, `product: samples`, mean ΔE00 "
        "per light over the set's materials; F = the CIE F series, NF = every other light). "
        "The free-form prefilter stops at its validation minimum (checked every "
        f"{free['validate_every']} L-BFGS iterations"
        + (
            f"; a run ends after {free['patience']} checks without improvement"
            if free["patience"]
            else ""
        )  # fmt: skip
        + "); its smoothness (a penalty on each row's second differences) is chosen from "
        f"{', '.join(f'{s:g}' for s in free['smoothness'])} on the validation data by the "
        "one-standard-error rule (the largest smoothness whose validation mean is within one "
        "standard error of the lowest). The test data choose nothing. Numbers: "
        "`learned.csv`, `learned_curve.csv`, `learned.json`.",
        "",
    ]
    summary = [
        f"- PS{res['samples']}, free-form prefilter (smoothness {res['chosen']['smoothness']:g} "
        f"chosen on validation, early stop at iteration {res['chosen']['stop']}) — {v}"
        for res in results
        for v in verdicts(res)
    ]
    if summary:
        lines += ["### Summary", "", *summary, ""]
    for res in results:
        lines += _size_markdown(res, base, prefix, drawn)
    return "\n".join(lines).rstrip() + "\n"


def verdicts(res: Mapping) -> list[str]:
    """One line per test material set: is the learned prefilter below the tuned Mitchell
    under every test light, with a mean at most half of it; and its mean at
    ``late_factor`` × the stop (none without the free-form knob)."""
    by = {k["knob"]: k for k in res["knobs"]}
    if "free" not in by:
        return []
    ch = res["chosen"]
    mitchell, learned, late = by["mitchell"]["scores"], by["free"]["scores"], by["late"]["scores"]
    out = []
    for sp, s in _columns(res):
        if sp in ("train", "validation"):
            continue
        lights = list(mitchell[sp][s])
        m, lv, la = _mean(mitchell[sp][s]), _mean(learned[sp][s]), _mean(late[sp][s])
        below_ = sum(learned[sp][s][k] < mitchell[sp][s][k] for k in lights)
        ok = below_ == len(lights) and lv <= 0.5 * m
        out.append(
            f"{s}: learned below the tuned Mitchell under {below_} of {len(lights)} test lights; "
            f"mean {lv:.4f} against {m:.4f}, ratio {lv / m:.3f} ({'meets' if ok else 'misses'} "
            f"“every light below and mean ≤ 0.5×”); at {ch['late_factor']:g}× the stop "
            f"({ch['late_iteration']} iterations) the mean is {la:.4f} ({la / lv:.2f}× the "
            "early-stopped one)."
        )
    return out


def _size_markdown(res: Mapping, base: Path, prefix: str, drawn: set[str] | None) -> list[str]:
    n = res["samples"]
    knobs = res["knobs"]
    by = {k["knob"]: k for k in knobs}
    cols = _columns(res)
    tests = [(sp, s) for sp, s in cols if sp not in ("train", "validation")]
    test_lights = list(knobs[0]["scores"][tests[0][0]][tests[0][1]]) if tests else []
    lines = [f"### PS{n}", ""]
    ch = res["chosen"]
    mitchell = by["mitchell"]["scores"]
    if "free" in by and tests:
        learned, late = by["free"]["scores"], by["late"]["scores"]
        lines += [
            f"#### Learned vs the tuned Mitchell on the test lights (PS{n})",
            "",
            f"Learned = the free-form prefilter stopped at iteration {ch['stop']} (smoothness "
            f"{ch['smoothness']:g}); @{ch['late_factor']:g}× = the same run at iteration "
            f"{ch['late_iteration']}"
            + (
                f" (rerun from the same start; its iterate at {ch['stop']} is the "
                f"early-stopped one: {ch['rerun_same_iterate']})."
                if ch["rerun"]
                else " (the same run)."
            ),
            "",
        ]
        head = ["light"]
        for _, s in tests:
            head += [f"{s}: Mitchell", "learned", "ratio", f"@{ch['late_factor']:g}×"]
        body = []
        for light in test_lights:
            row = [light]
            for sp, s in tests:
                m, lv, la = mitchell[sp][s][light], learned[sp][s][light], late[sp][s][light]
                row += [f"{m:.4f}", f"{lv:.4f}", f"{lv / m:.3f}", f"{la:.4f}"]
            body.append(row)
        row = ["mean"]
        for sp, s in tests:
            m, lv, la = _mean(mitchell[sp][s]), _mean(learned[sp][s]), _mean(late[sp][s])
            row += [f"**{m:.4f}**", f"**{lv:.4f}**", f"**{lv / m:.3f}**", f"**{la:.4f}**"]
        verdict = [f"- {v}" for v in verdicts(res)]
        lines += _table(head, [*body, row]) + ["", *verdict, ""]
        lines += [
            f"#### Early stopping: the smoothness chosen on validation (PS{n})",
            "",
            f"Threshold (lowest validation + 1 SE): {ch['threshold']:.4f}; lowest validation at "
            f"smoothness {ch['lowest_validation']:g}; early-stopping point: iteration "
            f"{ch['stop']}.",
            "",
        ]
        body = []
        for c in res["candidates"]:
            mark = " **chosen**" if c["smoothness"] == ch["smoothness"] else ""
            cells = [
                f"{c['smoothness']:g}{mark}",
                c["best_iteration"],
                f"{c['iterations']} ({c['stopped']})",
                f"{c['train']:.4f}",
                f"{c['validation']:.4f}",
                f"{c['validation_se']:.4f}",
            ]
            for sp, s in tests:  # after the choice, for the reader only
                d = c["test"][sp][s]
                below_ = sum(d[x] < mitchell[sp][s][x] for x in d)
                cells.append(f"{_mean(d):.4f} ({below_} of {len(d)} below)")
            body.append(cells)
        head = ["smoothness", "stop", "iterations run", "train", "validation", "± 1 SE"]
        head += [f"{s} mean (chose nothing)" for _, s in tests]
        lines += _table(head, body)
        top = max(c["smoothness"] for c in res["candidates"])
        if ch["smoothness"] == top and len(res["candidates"]) > 1:
            lines += ["", "The chosen smoothness is the largest candidate (a grid edge)."]
        for sp, s in tests:
            never = [
                x
                for x in mitchell[sp][s]
                if all(c["test"][sp][s][x] >= mitchell[sp][s][x] for c in res["candidates"])
            ]
            if never:
                lines += [
                    "",
                    f"Under {', '.join(never)} no smoothness candidate's free-form prefilter "
                    f"is below the tuned Mitchell on {s}: no choice of the smoothness meets "
                    "“every light below” there.",
                ]
        lines.append("")
    head = ["knob", "parameters"]
    for sp, s in cols:
        head += [f"{_col_name(sp, s)} NF", f"{_col_name(sp, s)} F"]
    body = []
    for k in knobs:
        row = [k["label"], k["parameters"]]
        for sp, s in cols:
            row += list(_group_means(k["scores"][sp][s]))
        body.append(row)
    lines += [f"#### What generalises, every knob (PS{n}; mean ΔE00 over lights, NF / F)", ""]
    lines += _table(head, body) + [""]
    head = ["knob", *[_col_name(sp, s) for sp, s in cols]]
    head += [f"below Mitchell, {_col_name(sp, s)}" for sp, s in tests]
    body = []
    for k in knobs:
        row = [k["label"], *[f"{_mean(k['scores'][sp][s]):.4f}" for sp, s in cols]]
        for sp, s in tests:
            d = k["scores"][sp][s]
            row.append(
                "—"
                if k["knob"] == "mitchell"
                else f"{sum(d[x] < mitchell[sp][s][x] for x in d)} of {len(d)}"
            )
        body.append(row)
    lines += [f"The same, every light of a split weighted equally (PS{n}):", ""]
    lines += _table(head, body) + [""]
    for sp, s in cols:
        lights = list(knobs[0]["scores"][sp][s])
        lines += [f"Per light, {_col_name(sp, s)}, every knob (PS{n}):", ""]
        body = [
            [
                k["label"],
                *[f"{k['scores'][sp][s][x]:.4f}" for x in lights],
                f"{_mean(k['scores'][sp][s]):.4f}",
            ]  # fmt: skip
            for k in knobs
        ]
        lines += _table(["knob", *lights, "mean"], body) + [""]
    tuned = [k for k in knobs if k["knob"] not in ("free", "late", "separate_free",
                                                    "free_learned_wavelengths")]  # fmt: skip
    lines += [
        f"Tuned parameters (PS{n}): "
        + "; ".join(
            f"{k['label']}: "
            + ", ".join(
                f"{p}={np.round(v, 1).tolist() if isinstance(v, list) else round(v, 4)}"
                for p, v in k["params"].items()
            )
            + (" (on a bound of its box)" if k["on_bound"] else "")
            for k in tuned
        )
        + ".",
        "",
    ]
    for name, what in (("curve", "iteration curve"), ("rows", "learned rows beside the tuned "
                                                      "Mitchell")):  # fmt: skip
        path = base / f"learned_{name}_ps{n}.png"
        made = path.exists() if drawn is None else path.name in drawn
        if made:
            lines += [f"![PS{n} {what}]({prefix}{path.relative_to(base).as_posix()})", ""]
    return lines
