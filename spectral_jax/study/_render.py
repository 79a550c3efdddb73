"""The ``render:`` section of a study config: Mitsuba renders against ``sj.evaluate``.

The section's model is :class:`Render`; :func:`resolve_render` returns it resolved, JSON-able
(part of the config hash); :func:`run_render` renders every patch dense and through every
representation under every illuminant, and writes ``render.csv`` (:data:`RENDER_COLUMNS`,
one row per patch × illuminant × representation × product), ``render_xyz.npz`` and the
figures of :mod:`._render_figures`. ``de_render`` is ΔE00 between the dense render and the
representation's render, both scaled by the dense white render (Y = 100, SPEC §1
``white: reference``); ``de_predicted`` is ``sj.evaluate`` for the same pair and product.
Mitsuba computes the ``interpolants`` product, so that column should agree with
``de_render`` to render noise.
"""

import dataclasses
import functools
import json
import operator
import os
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import BeforeValidator, Discriminator, Tag, create_model, model_validator

from .._grid import WAVELENGTHS
from ..datasets import REFLECTANCE_SETS, illuminant_names, is_csv_path, reflectances
from ..render import DEFAULT_SEEDS, DEFAULT_SPP
from ..representations import METHOD_OPTIONS
from ._errors import ConfigError, Invalid, below, choice, did_you_mean, expect
from ._io import atomic_write_text, atomic_write_with, csv_text
from ._models import Model, _nonempty, _v, is_number, shown, text, within_cap
from ._render_figures import write_render_figures

RENDER_COLUMNS = (
    "patch",
    "illuminant",
    "method",
    "samples",
    "filter",
    "params",
    "product",
    "de_render",
    "de_predicted",
)


# -- render ------------------------------------------------------------------------------------

PRODUCTS = ("interpolants", "samples")


def _names(spec: Any) -> tuple[str, ...]:
    items = spec if isinstance(spec, list) else [spec]
    if not items or not all(isinstance(x, str) and x for x in items):
        raise Invalid(f"expected a name or a non-empty list of names, got {spec!r}")
    if len(set(items)) != len(items):
        raise Invalid(f"names repeat in {items}")
    return tuple(items)


def _named(valid, what: str):
    def check(spec: Any) -> tuple[str, ...]:
        names = _names(spec)
        for i, n in enumerate(names):
            with below(f"[{i}]"):
                choice(n, valid, what, listed=False)
        return names

    return _v(check, tuple)


def _power_of_two(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1 or v & (v - 1):
        raise Invalid(f"expected a power of two (ldsampler), got {v!r}")
    return v


def _seeds(v: Any) -> tuple[int, ...]:
    if (
        not isinstance(v, list | tuple)
        or not v
        or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in v)
    ):
        raise Invalid("expected a non-empty list of non-negative integers")
    return tuple(int(s) for s in v)


def _plain(x: Any) -> Any:
    """JSON-able copy of YAML data (mappings, lists, numbers, strings)."""
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    return x


def _render_samples(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise Invalid(f"expected a positive integer, got {shown(v)}")
    within_cap("samples", [v])
    return v


def _wavelengths(v: Any) -> list[float] | None:
    if v is None:
        return None
    if not (isinstance(v, list) and all(is_number(x) for x in v)):
        raise Invalid("expected a list of numbers (nm)")
    return [float(x) for x in v]


def _filter_mapping(v: Any) -> dict | None:
    if v is not None and not isinstance(v, Mapping):
        raise Invalid("expected a mapping such as {kind: mitchell, radius: 2.5}")
    return None if v is None else _plain(v)


class _Representation(Model):
    """One rendered representation: its method, size and options (the method's own:
    :data:`spectral_jax.representations.METHOD_OPTIONS`)."""

    what: ClassVar[str] = "a mapping with 'method' and 'samples'"
    name: _v(_nonempty, str) | None = None
    method: _v(lambda v: str(v).upper(), str)
    samples: _v(_render_samples, int)

    @classmethod
    def misplaced(cls, key: Any) -> None:
        if key in ("filter", "wavelengths"):
            raise Invalid("applies to point sampling (PS) only", f".{key}")

    @property
    def options(self) -> dict[str, Any]:
        fixed = ("name", "method", "samples", "filter", "wavelengths")
        given = [k for k in type(self).model_fields if k in self.model_fields_set]
        return {k: _plain(getattr(self, k)) for k in given if k not in fixed}


#: Representation fields an entry does not set as options (``filter`` resolves them).
_NOT_OPTIONS = ("samples", "filter", "weights", "separate")


def _representation_model(method: str, cls) -> type[Model]:
    """The model of one method's entries: its options are the fields of its options class."""
    ps = {"filter": (_v(_filter_mapping), None), "wavelengths": (_v(_wavelengths), None)}
    fields = {f.name: (Any, None) for f in dataclasses.fields(cls) if f.name not in _NOT_OPTIONS}
    return create_model(
        f"Render{method}", __base__=_Representation, **(ps if method == "PS" else {}), **fields
    )


RENDER_REPRESENTATIONS = {m: _representation_model(m, c) for m, c in METHOD_OPTIONS.items()}


def _method_of(v: Any) -> str:
    method = str(v.get("method")).upper() if isinstance(v, Mapping) else ""
    return f"<{method}>" if method in RENDER_REPRESENTATIONS else "<unknown>"


class _UnknownMethod(Model):
    """An entry whose method is missing or unknown: refused, naming what is wrong."""

    @classmethod
    def prepare(cls, data: Any) -> Any:
        expect(data, Mapping, "a mapping with 'method' and 'samples'")
        for key in ("method", "samples"):
            if key not in data:
                raise Invalid(f"missing required key {key!r}")
        return choice(str(data["method"]).upper(), METHOD_OPTIONS, "method")


#: The union of representation models, one per method, chosen by ``method``.
RenderRepresentation = Annotated[
    functools.reduce(
        operator.or_,
        [Annotated[m, Tag(f"<{k}>")] for k, m in RENDER_REPRESENTATIONS.items()]
        + [Annotated[_UnknownMethod, Tag("<unknown>")]],
    ),
    Discriminator(_method_of),
]


def _representations(spec: Any) -> list:
    if not isinstance(spec, list) or not spec:
        raise Invalid("expected a non-empty list of representations")
    return spec


class Render(Model):
    """The ``render:`` section: Mitsuba renders against ``sj.evaluate`` (:mod:`._render`)."""

    what: ClassVar[str] = "a mapping (see docs/config.md)"
    reflectances: text("a set name or a CSV path") = "ohta24"
    illuminants: _v(_names, tuple) | None = None
    products: _named(PRODUCTS, "product") = PRODUCTS
    spp: _v(_power_of_two, int) = DEFAULT_SPP
    seeds: _v(_seeds, tuple) = DEFAULT_SEEDS
    representations: Annotated[list[RenderRepresentation], BeforeValidator(_representations)]
    figure: _v(_names, tuple) | None = None

    @model_validator(mode="after")
    def _rules(self):
        names = self.names
        for i, n in enumerate(names):
            if n in names[:i]:
                raise Invalid(f"{n!r} is used by an earlier entry", f".representations[{i}].name")
        for i, n in enumerate(self.figure or ()):
            with below(f".figure[{i}]"):
                choice(n, names, "representation name", listed=False)
        return self

    @property
    def names(self) -> list[str]:
        return [r.name or label(r) for r in self.representations]


def label(r) -> str:
    """A representation's default name: ``PS16``, ``PS16 mitchell``."""
    filt = getattr(r, "filter", None)
    return f"{r.method}{r.samples}" + (f" {filter_label(filt)}" if filt else "")


def filter_label(spec: Mapping | None) -> str:
    """A filter's kind, or ``illuminants:<kind>/reflectances:<kind>`` for separate ones."""
    if spec is None:
        return ""
    if "kind" in spec:
        return str(spec["kind"])
    return "/".join(f"{role}:{(spec.get(role) or {}).get('kind', 'none')}" for role in spec)


def _build(entry: Mapping):
    """(representation, params) of a resolved entry, through ``sj.evaluate``'s own filter
    resolution (``resolve_filter``: a kind with radius or extent, ``weights``, separate
    filters for lights and materials) plus non-uniform ``wavelengths``."""
    from ..evaluation import check_wavelengths, resolve_filter
    from ..representations import representation

    method, samples = entry["method"], entry["samples"]
    extra, params = {}, {}
    if method == "PS":
        extra, params = resolve_filter(entry["filter"], samples)
        if entry["wavelengths"] is not None:
            params = {**params, "wavelengths": check_wavelengths(entry["wavelengths"], samples)}
    rep = representation(method, samples, **entry["options"], **extra)
    if method == "PS" and rep.filtered:
        import jax

        dtype = np.float64 if jax.config.jax_enable_x64 else np.float32
        rep.sampling_matrix(params, dtype)  # checks the numbers now (radius range …)
    return rep, params


def resolve_render(m: Render, groups: Mapping[str, list[str]], base_dir: Path) -> dict:
    """The validated ``render:`` section (:class:`~._models.Render`) → its resolved,
    JSON-able form, checking what needs data: illuminant names, the CSV, and each
    representation built through ``sj.evaluate``'s own filter resolution. ``groups`` are the
    config's illuminant groups (the default illuminants: all of them, in order); CSV paths
    are relative to ``base_dir``."""
    where, refl = "render", m.reflectances
    if is_csv_path(refl):
        path = Path(os.path.abspath(Path(base_dir) / refl))  # no resolve(): a link loop raises
        if not os.path.lexists(path):
            raise ConfigError(f"{where}.reflectances: CSV file not found: {path}")
        try:  # read now: a NaN cell or a NUL is refused before run.json, by its key
            reflectances(str(path))
        except ValueError as e:
            raise ConfigError(f"{where}.reflectances: {e}") from None
        refl = str(path)
    elif refl not in REFLECTANCE_SETS:
        hint = did_you_mean(refl, REFLECTANCE_SETS)
        raise ConfigError(f"{where}.reflectances: unknown reflectance set {refl!r}{hint}")
    illum = m.illuminants or tuple(dict.fromkeys(n for names in groups.values() for n in names))
    valid = illuminant_names()
    for i, n in enumerate(illum):
        if n not in valid:
            hint = did_you_mean(n, valid)
            raise ConfigError(f"{where}.illuminants[{i}]: unknown illuminant {n!r}{hint}")
    resolved = []
    for i, (r, name) in enumerate(zip(m.representations, m.names, strict=True)):
        entry = {
            "method": r.method,
            "samples": r.samples,
            "filter": getattr(r, "filter", None),
            "wavelengths": getattr(r, "wavelengths", None),
            "options": r.options,
        }
        try:
            _build(entry)
        except (ValueError, TypeError) as e:
            raise ConfigError(f"{where}.representations[{i}]: {e}") from None
        resolved.append({"name": name, **entry})
    return {
        "reflectances": refl,
        "illuminants": list(illum),
        "products": list(m.products),
        "spp": m.spp,
        "seeds": list(m.seeds),
        "representations": resolved,
        "figure": list(m.figure or m.names[:3]),
    }


def _params_json(entry: Mapping) -> str:
    """What was rendered and evaluated: filter numbers, wavelengths, options (JSON)."""
    out = dict(entry["options"])
    if entry["filter"] is not None:
        out["filter"] = entry["filter"]
    if entry["wavelengths"] is not None:
        out["wavelengths"] = entry["wavelengths"]
    return json.dumps(out, sort_keys=True)


def render_section(section: Mapping, progress: bool = False) -> dict[str, Any]:
    """Render and predict everything a resolved section asks for (no files written).

    Returns ``rows`` (dicts with :data:`RENDER_COLUMNS`), ``xyz`` (name → (I, K, 3) XYZ on
    the dense-white scale, ``"dense"`` included), ``white`` (I, 3), ``labels``, ``wall_s``.
    """
    from ..colorimetry import ciede2000, reference_xyz, xyz_to_lab
    from ..datasets import illuminant, reflectances
    from ..evaluation import evaluate
    from ..render import render_raw_patches, represented_spectra

    t0 = time.perf_counter()
    spp, seeds = section["spp"], section["seeds"]
    labels, refl = reflectances(section["reflectances"])
    refl = np.asarray(refl, dtype=np.float64)
    names = section["illuminants"]
    illum = np.stack([np.asarray(illuminant(n), dtype=np.float64) for n in names])
    ones = (WAVELENGTHS, np.ones(WAVELENGTHS.size))
    dense_pairs = [(WAVELENGTHS, r) for r in refl]
    xyz = {"dense": np.zeros((len(names), len(refl), 3))}
    white = np.zeros((len(names), 3))
    white_y = np.zeros(len(names))  # raw Y of the dense white render: the scale of everything
    for i, s in enumerate(illum):
        raw = render_raw_patches((WAVELENGTHS, s), [ones, *dense_pairs], spp, seeds)
        white_y[i] = raw[0, 1]
        scale = 100.0 / white_y[i]
        white[i], xyz["dense"][i] = raw[0] * scale, raw[1:] * scale
    lab_dense = np.asarray(xyz_to_lab(xyz["dense"], white[:, None]))
    # the dense render against SPEC §3's interpolants reference (a check of the renderer)
    x_ref, w_ref, _ = reference_xyz(refl[None], illum[:, None], "interpolants")
    lab_ref = xyz_to_lab(x_ref, w_ref)
    dense_check = np.asarray(ciede2000(lab_ref, lab_dense))
    rows = []
    for entry in section["representations"]:
        rep, params = _build(entry)
        state = rep.prepare(illum, refl)
        wl_s, s_rep = represented_spectra(rep, illum, params, state, role="illuminants")
        wl_r, r_rep = represented_spectra(rep, refl, params, state, role="reflectances")
        out = np.zeros((len(names), len(refl), 3))
        for i in range(len(names)):
            raw = render_raw_patches((wl_s, s_rep[i]), [(wl_r, r) for r in r_rep], spp, seeds)
            out[i] = raw * (100.0 / white_y[i])
        xyz[entry["name"]] = out
        de_render = np.asarray(ciede2000(lab_dense, xyz_to_lab(out, white[:, None])))
        products = section["products"] if entry["method"] == "PS" else ["samples"]
        for product in products:
            extra = {"product": product} if entry["method"] == "PS" else {}
            if entry["wavelengths"] is not None:
                extra["wavelengths"] = entry["wavelengths"]
            pred = evaluate(
                entry["method"],
                entry["samples"],
                names,
                refl,
                filter=entry["filter"],
                **extra,
                **entry["options"],
            )
            pred = np.asarray(pred, dtype=np.float64)
            for i, ill in enumerate(names):
                for k, patch in enumerate(labels):
                    rows.append(
                        {
                            "patch": patch,
                            "illuminant": ill,
                            "method": entry["method"],
                            "samples": entry["samples"],
                            "filter": filter_label(entry["filter"]),
                            "params": _params_json(entry),
                            "product": product,
                            "de_render": float(de_render[i, k]),
                            "de_predicted": float(pred[i, k]),
                            "name": entry["name"],
                        }
                    )
    return {
        "rows": rows,
        "xyz": xyz,
        "white": white,
        "labels": list(labels),
        "illuminants": names,
        "dense_check": dense_check,
        "wall_s": time.perf_counter() - t0,
    }


def summary(rows: list[Mapping]) -> list[dict]:
    """Per (representation, illuminant, product): mean ΔE rendered and predicted, and the
    mean and max of |predicted − rendered| over the patches."""
    groups: dict[tuple, list[Mapping]] = {}
    for r in rows:
        groups.setdefault((r["name"], r["illuminant"], r["product"]), []).append(r)
    out = []
    for (name, ill, product), rs in groups.items():
        ren = np.array([r["de_render"] for r in rs])
        pre = np.array([r["de_predicted"] for r in rs])
        gap = np.abs(pre - ren)
        out.append(
            {
                "name": name,
                "illuminant": ill,
                "product": product,
                "n": len(rs),
                "de_render": float(ren.mean()),
                "de_predicted": float(pre.mean()),
                "gap_mean": float(gap.mean()),
                "gap_max": float(gap.max()),
            }
        )
    return out


def markdown(result: Mapping, section: Mapping, figures: list[tuple[str, Path]], base: Path):
    """The report section: what was rendered, the agreement table, the figures."""
    lines = [
        "## Renderer in the loop (Mitsuba 3)",
        "",
        f"Mitsuba {_mitsuba_version()} `scalar_spectral`: each patch of "
        f"`{Path(section['reflectances']).name}` is a 1×1-pixel orthographic view of a diffuse "
        f"rectangle under a `constant` sky, `direct` integrator (BSDF sampling), `ldsampler` "
        f"{section['spp']} spp, seeds {section['seeds']} averaged; XYZ scaled by the dense "
        "white render (Y = 100). PS spectra are handed over as their samples at their "
        "wavelengths; RS, CS, RE and LIN through their reconstruction on the dense 5 nm grid "
        "(the renderer cannot take their stored values as pairs). `de_render`: ΔE00 dense "
        "render → representation render; `de_predicted`: `sj.evaluate` for the same pair and "
        f"product. Wall time {result['wall_s']:.1f} s.",
        "",
        "Dense render against SPEC §3's `interpolants` reference (ΔE00 over the patches): "
        + ", ".join(
            f"{ill} mean {d.mean():.5f} / max {d.max():.5f}"
            for ill, d in zip(result["illuminants"], result["dense_check"], strict=True)
        )
        + ".",
        "",
    ]
    body = [
        [
            s["name"],
            s["illuminant"],
            s["product"],
            f"{s['de_render']:.4f}",
            f"{s['de_predicted']:.4f}",
            f"{s['gap_mean']:.5f}",
            f"{s['gap_max']:.5f}",
        ]
        for s in summary(result["rows"])
    ]
    lines.append(
        table(
            [
                "representation",
                "illuminant",
                "product",
                "mean ΔE render",
                "mean ΔE predicted",
                "mean \\|pred − render\\|",
                "max \\|pred − render\\|",
            ],
            body,
        )
    )
    for caption, path in figures:
        rel = Path(os.path.relpath(path, base)).as_posix()
        lines += ["", f"**{caption}**", "", f"![{caption}]({rel})"]
    return "\n".join(lines)


def table(header: list[str], body: list[list]) -> str:
    """A GitHub-flavoured markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(str(c) for c in row) + " |" for row in body])


def _mitsuba_version() -> str:
    from ..render import mitsuba

    return str(mitsuba().__version__)


def run_render(section: Mapping, out_dir: str | Path, progress: bool = False) -> dict[str, Any]:
    """Run a resolved ``render:`` section and write render.csv, render_xyz.npz and figures
    into ``out_dir``. Returns ``rows``, ``summary``, ``markdown``, ``figures``, ``wall_s``."""
    out = Path(out_dir)
    result = render_section(section, progress)
    atomic_write_text(out / "render.csv", csv_text(result["rows"], RENDER_COLUMNS))
    arrays = {f"xyz|{k}": v for k, v in result["xyz"].items()} | {"white": result["white"]}
    atomic_write_with(out / "render_xyz.npz", lambda fh: np.savez_compressed(fh, **arrays))
    figures = write_render_figures(result, section, out)
    return {
        "rows": result["rows"],
        "summary": summary(result["rows"]),
        "markdown": markdown(result, section, figures, out),
        "figures": [str(p) for _, p in figures],
        "wall_s": result["wall_s"],
    }
