"""Read and strictly validate a study config (YAML) into the typed, frozen config.

The YAML is parsed once, here, into a :class:`~._schema.StudyConfig`: every parameter is
an explicit tuple (grids expanded; a filter's ``extent`` list is kept, and turned into
``radius = 2.5 · e / Δ_N`` per N when the scenarios are expanded, SPEC §4), defaults are
filled in, CSV paths are absolute and carry the file's sha256, the optimise section is
validated (:mod:`._optimise_schema`). Its hash (sha256 of the canonical JSON of
``to_dict()``, see :func:`config_hash`) identifies a run directory's results, so a rerun can
resume. Every error is a one-line :class:`ConfigError` naming the key path.

Validation imports no JAX (the facts it checks against live in jax-free modules:
:mod:`spectral_jax.filters._spec`, :mod:`spectral_jax.representations._options`,
:mod:`spectral_jax.evaluation._modes`), so a misspelt key anywhere is answered at once.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from .._limits import (
    FileTooLarge,
    check_count,
    check_limit,
    current_limits,
    limit,
    override_limits,
    read_input_file,
    validate_limits,
)
from ..datasets import REFLECTANCE_SETS, illuminant_names, is_csv_path, reflectances
from ..evaluation import WHITE_MODES
from ..filters import (
    EDGE_MODES,
    FILTER_SPECS,
    MAX_RADIUS,
    SHAPE_TAKERS,
    check_filter_params,
    extent_to_radius,
    min_radius,
    radius_to_extent,
)
from ..representations import BASES, FITS, METHOD_OPTIONS, PRODUCT_MODES
from ._errors import ConfigError, check_keys, expect_type
from ._schema import FilterEntry, FrozenDict, ReflectanceSource, ScenarioEntry, StudyConfig, freeze
from ._values import is_number, unique, value_list

#: The top-level keys of a config.
TOP_KEYS = (
    "name",
    "description",
    "reflectances",
    "illuminants",
    "white",
    "scenarios",
    "optimise",
    "render",
    "chunk",
    "batch_size",
    "sweep_dtype",
    "limits",
)
#: ``sweep_dtype``: what parameter sweeps compute in (:func:`~.runner.sweep_dtype_of`).
SWEEP_DTYPES = ("auto", "float32", "float64")
#: Keys that steer how a run is executed but not its numbers: left out of the hash.
EXECUTION_KEYS = ("chunk", "batch_size", "limits")
DEFAULT_CHUNK = 64
DEFAULT_BATCH_SIZE = 256
#: Options with a closed set of values (validated here to name the key and the choices).
OPTION_CHOICES: dict[str, tuple[str, ...]] = {
    "edge": tuple(EDGE_MODES),
    "product": tuple(PRODUCT_MODES),
    "basis": tuple(BASES),
    "fit": tuple(FITS),
}
FILTER_KEYS_FIXED = ("kind", "extent", "radius")


def _option_table() -> dict[str, tuple[type, tuple[str, ...]]]:
    """Representation option → (value type, methods taking it), from the options' fields
    (:data:`spectral_jax.representations.METHOD_OPTIONS`)."""
    table: dict[str, tuple[type, list[str]]] = {}
    for method, cls in METHOD_OPTIONS.items():
        for f in dataclasses.fields(cls):
            # separate filters (PS) are an optimise entry, not a scenario option
            if f.name in ("samples", "filter", "separate") or f.default is dataclasses.MISSING:
                continue
            kind = type(f.default)
            table.setdefault(f.name, (kind, []))[1].append(method)
    return {k: (t, tuple(ms)) for k, (t, ms) in table.items()}


OPTIONS = _option_table()
SCENARIO_KEYS = ("name", "method", "samples", "white", "filter", *OPTIONS)
#: shape parameter → the kinds that take it (a view of the registry).
SHAPE_PARAMS: dict[str, tuple[str, ...]] = SHAPE_TAKERS
FILTER_KEYS = (*FILTER_KEYS_FIXED, *SHAPE_PARAMS)


def _choice(value: Any, valid, where: str, what: str) -> str:
    """``value`` if it is one of ``valid``, else a ConfigError with a did-you-mean hint."""
    valid = list(valid)
    if value in valid:
        return value
    close = difflib.get_close_matches(str(value), valid, n=1, cutoff=0.5)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ConfigError(f"{where}: unknown {what} {value!r}{hint} (valid: {', '.join(valid)})")


def _number_list(spec, where: str, positive: bool = False) -> list[float]:
    values = value_list(spec, where, is_number, "a number")
    bad = [v for v in values if not math.isfinite(float(v))]
    if bad:
        raise ConfigError(f"{where}: values must be finite numbers, got {bad[0]!r}")
    if positive and any(v <= 0 for v in values):
        raise ConfigError(f"{where}: values must be > 0, got {values}")
    return unique([float(v) for v in values])


def _sha256_file(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _reflectance_source(spec: Any, where: str, base_dir: Path) -> ReflectanceSource:
    """One reflectance entry: a built-in set name or a CSV path (relative to the config)."""
    expect_type(spec, str, where, "a reflectance set name or a CSV path")
    if spec in REFLECTANCE_SETS:
        return ReflectanceSource(spec, spec)
    if not is_csv_path(spec):
        close = difflib.get_close_matches(spec, REFLECTANCE_SETS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(
            f"{where}: unknown reflectance set {spec!r}{hint} (valid: "
            f"{', '.join(REFLECTANCE_SETS)}, or a path to a .csv/.csv.gz file)"
        )
    # lexically absolute: resolve() raises on a symbolic-link loop; what the path names
    # (a FIFO, a device, a directory, a loop) is refused by the reader, one line, no wait
    path = Path(os.path.abspath(base_dir / spec))
    if not os.path.lexists(path):
        raise ConfigError(f"{where}: CSV file not found: {path}")

    try:
        reflectances(str(path))
    except ValueError as e:
        raise ConfigError(f"{where}: {e}") from None
    stem = path.name.removesuffix(".gz").removesuffix(".csv").removesuffix(".CSV")
    return ReflectanceSource(stem, str(path), _sha256_file(path))


def _reflectances(spec: Any, base_dir: Path) -> tuple[ReflectanceSource, ...]:
    where = "reflectances"
    items = spec if isinstance(spec, list) else [spec]
    if not items:
        raise ConfigError(f"{where}: empty list")
    out = [
        _reflectance_source(s, f"{where}[{i}]" if isinstance(spec, list) else where, base_dir)
        for i, s in enumerate(items)
    ]
    names = [o.name for o in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"{where}: two entries share the set name {dup[0]!r}; rename a file")
    return tuple(out)


def _illuminants(spec: Any) -> FrozenDict:
    where = "illuminants"
    expect_type(spec, Mapping, where, "a mapping label → list of illuminant names")
    if not spec:
        raise ConfigError(f"{where}: needs at least one labelled group, e.g. NF: [A, B, C]")
    valid = illuminant_names()
    out: dict[str, tuple[str, ...]] = {}
    for label, names in spec.items():
        at = f"{where}.{label}"
        if not isinstance(label, str) or not label or "/" in label:
            raise ConfigError(f"{at}: a label must be a non-empty string without '/'")
        names = value_list(names, at, lambda x: isinstance(x, str), "an illuminant name")
        for i, n in enumerate(names):
            _choice(n, valid, f"{at}[{i}]", "illuminant")
        out[label] = tuple(unique(names))
    return FrozenDict(out)


def _option(name: str, spec: Any, where: str) -> list:
    """An option's values, typed after the representation field (int accepted for float)."""
    kind, _ = OPTIONS[name]
    if kind is float:
        return _number_list(spec, where)
    if kind is bool:
        return unique(value_list(spec, where, lambda x: isinstance(x, bool), "true or false"))
    if kind is int:
        values = value_list(
            spec, where, lambda x: is_number(x) and float(x).is_integer(), "an integer"
        )
        return unique([int(v) for v in values])
    values = value_list(spec, where, lambda x: isinstance(x, str), "a string")
    if name in OPTION_CHOICES:
        values = [_choice(v, OPTION_CHOICES[name], where, name) for v in values]
    return unique(values)


def _filter(spec: Any, where: str) -> FilterEntry:
    """One filter mapping → a :class:`FilterEntry` (kinds; ``radius`` or ``extent`` and the
    shape parameters given, each a tuple of values).

    ``extent`` (the thesis's e, dense 5 nm samples) stays an extent here: its radius
    ``2.5 · e / Δ_N`` depends on N, so :mod:`.scenarios` converts it per scenario."""
    expect_type(spec, Mapping, where, "a mapping with 'kind' and 'extent' or 'radius'")
    check_keys(spec, FILTER_KEYS, where)
    if "kind" not in spec:
        raise ConfigError(f"{where}: missing 'kind' (valid: {', '.join(FILTER_SPECS)})")
    kinds = value_list(spec["kind"], f"{where}.kind", lambda x: isinstance(x, str), "a name")
    kinds = unique([_choice(k, FILTER_SPECS, f"{where}.kind", "filter") for k in kinds])
    if ("extent" in spec) == ("radius" in spec):
        raise ConfigError(
            f"{where}: give exactly one of 'extent' (thesis extent e in dense 5 nm samples, "
            "radius 2.5·e/Δ_N) or 'radius' (in target sample spacings)"
        )
    if "extent" in spec:
        params: dict[str, list[float]] = {
            "extent": _number_list(spec["extent"], f"{where}.extent", True)
        }
    else:
        params = {"radius": _number_list(spec["radius"], f"{where}.radius", True)}
    for name, takers in SHAPE_PARAMS.items():
        if name not in spec:
            continue
        if not set(takers) & set(kinds):
            raise ConfigError(
                f"{where}.{name}: none of the kinds {kinds} takes {name!r} "
                f"(kinds that do: {', '.join(takers)})"
            )
        params[name] = _number_list(spec[name], f"{where}.{name}")
        for kind in set(takers) & set(kinds):  # the domain declared with the kernel
            try:
                check_filter_params(kind, {name: params[name]}, f"{where}.{name}")
            except ValueError as e:
                raise ConfigError(str(e)) from None
    return FilterEntry(tuple(kinds), FrozenDict((k, tuple(v)) for k, v in params.items()))


def _methods(spec: Any, where: str) -> list[str]:
    values = value_list(spec, where, lambda x: isinstance(x, str), "a method name")
    return unique([_choice(str(m).upper(), METHOD_OPTIONS, where, "method") for m in values])


def _scenario(spec: Any, where: str, default_white: str) -> ScenarioEntry:
    expect_type(spec, Mapping, where, "a mapping")
    check_keys(spec, SCENARIO_KEYS, where)
    for key in ("name", "method", "samples"):
        if key not in spec:
            raise ConfigError(f"{where}: missing required key {key!r}")
    name = expect_type(spec["name"], str, f"{where}.name", "a string")
    if not name or "/" in name:
        raise ConfigError(f"{where}.name: must be a non-empty string without '/'")
    methods = _methods(spec["method"], f"{where}.method")
    samples = value_list(
        spec["samples"],
        f"{where}.samples",
        lambda x: is_number(x) and float(x).is_integer() and x >= 1,
        "a positive integer",
    )
    check_limit("samples", max(samples), f"{where}.samples", ConfigError)
    white = value_list(
        spec.get("white", default_white), f"{where}.white", lambda x: isinstance(x, str), "a string"
    )
    white = unique([_choice(w, WHITE_MODES, f"{where}.white", "white") for w in white])
    options: dict[str, list] = {}
    for key in OPTIONS:
        if key not in spec:
            continue
        takers = OPTIONS[key][1]
        if not set(takers) & set(methods):
            raise ConfigError(
                f"{where}.{key}: none of the methods {methods} takes {key!r} "
                f"(methods that do: {', '.join(takers)})"
            )
        options[key] = _option(key, spec[key], f"{where}.{key}")
        if key == "max_radius" and min(options[key]) <= 0:
            raise ConfigError(f"{where}.max_radius: must be > 0, got {options[key]}")
        if key == "max_radius":
            check_limit("max_radius", max(options[key]), f"{where}.max_radius", ConfigError)
    filters: list[FilterEntry] = []
    if spec.get("filter") is not None:
        if methods != ["PS"]:
            raise ConfigError(
                f"{where}.filter: a filter applies to point sampling only; use method: PS "
                f"(got {methods})"
            )
        fspec = spec["filter"]
        items = fspec if isinstance(fspec, list) else [fspec]
        if not items:
            raise ConfigError(f"{where}.filter: empty list")
        filters = [
            _filter(f, f"{where}.filter[{i}]" if isinstance(fspec, list) else f"{where}.filter")
            for i, f in enumerate(items)
        ]
        reach = min(options.get("max_radius", [MAX_RADIUS]))
        for f in filters:
            p = f.params
            widest = (
                max(extent_to_radius(max(p["extent"]), n) for n in samples if n >= 2)
                if "extent" in p and any(n >= 2 for n in samples)
                else max(p.get("radius", [0.0]))
            )
            if widest > reach:
                what = "2.5·extent/Δ_N" if "extent" in p else "radius"
                raise ConfigError(
                    f"{where}.filter: radius {widest:g} ({what}) exceeds "
                    f"max_radius {reach:g} target spacings, the reach of the extended grid"
                )
            for n in (n for n in samples if n >= 2):  # every sample's support needs a node
                narrow = (
                    float(extent_to_radius(min(p["extent"]), n))
                    if "extent" in p
                    else min(p["radius"])
                )
                if not narrow > min_radius(n):
                    e_min = float(radius_to_extent(min_radius(n), n))
                    raise ConfigError(
                        f"{where}.filter: radius {narrow:g} on PS{n} leaves target samples "
                        f"with no dense 5 nm node in the support; PS{n} needs radius > "
                        f"{min_radius(n):.4g} (extent > {e_min:.3g});"
                        " for no filter leave 'filter' out (linear interpolation)"
                    )
    return ScenarioEntry(
        name=name,
        methods=tuple(methods),
        samples=tuple(unique([int(s) for s in samples])),
        white=tuple(white),
        options=FrozenDict((k, tuple(v)) for k, v in options.items()),
        filters=tuple(filters),
    )


def _positive_int(spec: Any, where: str) -> int:
    if not (is_number(spec) and float(spec).is_integer() and spec >= 1):
        raise ConfigError(f"{where}: expected a positive integer, got {spec!r}")
    return int(spec)


def _optimise(spec: Any, base_dir: Path):
    """The typed optimise section (:func:`._optimise_schema.validate_optimise`); CSV paths in
    ``generalise`` are made absolute, relative to the config file."""
    expect_type(spec, Mapping, "optimise", "a mapping")
    gen = spec.get("generalise")
    if isinstance(gen, Mapping):

        def _abs(v):
            return str((base_dir / v).resolve()) if is_csv_path(v) else v

        fixed = {
            k: ([_abs(x) for x in v] if isinstance(v, list) else _abs(v)) for k, v in gen.items()
        }
        spec = {**spec, "generalise": fixed}
    from ._optimise_schema import validate_optimise

    return validate_optimise(dict(spec), where="optimise")


def validate_config(
    raw: Any, base_dir: str | Path = ".", limits: Mapping[str, float] | None = None
) -> StudyConfig:
    """Check a parsed config strictly and return the typed config (see module doc).

    Sizes are checked against the caps of :mod:`spectral_jax._limits` before anything is
    built: the defaults, raised or lowered by the config's ``limits:`` section and then by
    ``limits`` (the CLI's ``--limit``). The caps in force are kept in the resolved config
    (``limits``, an execution key: not part of the hash)."""
    expect_type(raw, Mapping, "config", "a mapping at the top level")
    check_keys(raw, TOP_KEYS, "config")
    try:
        own = validate_limits(raw.get("limits"), "limits")
    except ValueError as e:
        raise ConfigError(str(e)) from None
    with override_limits({**own, **(limits or {})}):
        config = _validate_config(raw, base_dir)
        return dataclasses.replace(config, limits=FrozenDict(current_limits()))


def _validate_config(raw: Any, base_dir: str | Path) -> StudyConfig:
    for key in ("name", "illuminants"):
        if key not in raw:
            raise ConfigError(f"config: missing required key {key!r}")
    if "scenarios" not in raw and "optimise" not in raw and "render" not in raw:
        raise ConfigError(
            "config: missing required key 'scenarios' (or an 'optimise' or 'render' section)"
        )
    name = expect_type(raw["name"], str, "name", "a string")
    white = _choice(raw.get("white", "reference"), WHITE_MODES, "white", "white")
    scenarios = expect_type(raw.get("scenarios", []), list, "scenarios", "a list of scenarios")
    if not scenarios and "optimise" not in raw and "render" not in raw:
        raise ConfigError(
            "scenarios: needs at least one scenario (or an 'optimise' or 'render' section)"
        )
    check_limit("scenarios", len(scenarios), "scenarios", ConfigError)
    resolved = tuple(_scenario(s, f"scenarios[{i}]", white) for i, s in enumerate(scenarios))
    from .scenarios import count_scenarios

    check_limit("scenarios", count_scenarios(resolved), "scenarios", ConfigError)
    names = [s.name for s in resolved]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise ConfigError(f"scenarios[{i}].name: {n!r} is used by an earlier scenario")
    description = expect_type(raw.get("description", ""), str, "description", "text")
    check_limit("description_chars", len(description), "description", ConfigError)
    # the sections' own structure before the data checks that read colour-science's lists
    # (illuminant names, CSV files): a misspelt key anywhere is answered without them
    optimise = (
        _optimise(raw["optimise"], Path(base_dir)) if raw.get("optimise") is not None else None
    )
    if raw.get("render") is not None:
        from ._render import check_render_keys

        check_render_keys(raw["render"])
    chunk = check_count("chunk", raw.get("chunk", DEFAULT_CHUNK), "chunk", ConfigError)
    batch_size = _positive_int(raw.get("batch_size", DEFAULT_BATCH_SIZE), "batch_size")
    sweep_dtype = _choice(raw.get("sweep_dtype", "auto"), SWEEP_DTYPES, "sweep_dtype", "dtype")
    reflectances = _reflectances(raw.get("reflectances", "builtin"), Path(base_dir))
    illuminants = _illuminants(raw["illuminants"])
    render = None
    if raw.get("render") is not None:  # only when present: other configs keep their hash
        from ._render import validate_render

        groups = {k: list(v) for k, v in illuminants.items()}
        render = freeze(validate_render(raw["render"], groups, Path(base_dir)))
    config = StudyConfig(
        name=name,
        description=description,
        reflectances=reflectances,
        illuminants=illuminants,
        white=white,
        scenarios=resolved,
        optimise=optimise,
        chunk=chunk,
        batch_size=batch_size,
        sweep_dtype=sweep_dtype,
        render=render,
    )
    from .scenarios import check_representations, check_unique_names

    check_representations(config)
    check_unique_names(config)
    return config


class _DuplicateKey(yaml.YAMLError):
    def __init__(self, key, mark):
        super().__init__(f"duplicate key {key!r}")
        self.problem_mark = mark


class _Refused(yaml.YAMLError):
    """A YAML document refused before it is built (its message names the cap)."""

    def __init__(self, message: str, mark):
        super().__init__(message)
        self.problem_mark = mark


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that rejects a key given twice in one mapping (YAML keeps the last), a list
    or mapping as a key, nesting deeper than ``limits.yaml_depth`` (the composer recurses:
    20,000 ``[`` would be a RecursionError) and more than ``limits.yaml_nodes`` nodes with
    aliases expanded (a 514-byte "billion laughs" is 10⁹ nodes once something walks it),
    each counted on the composed node graph before anything is constructed."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._max_depth = int(limit("yaml_depth"))
        self._max_nodes = int(limit("yaml_nodes"))

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > self._max_depth:
                mark = self.peek_event().start_mark
                raise _Refused(
                    f"nested deeper than {self._max_depth} (limits.yaml_depth; raise it with "
                    "--limit yaml_depth=… if you mean it)",
                    mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def compose_document(self):
        node = super().compose_document()
        _check_expanded_size(node, self._max_nodes)
        return node


def _check_expanded_size(root, cap: int) -> None:
    """Refuse a node graph whose tree (aliases expanded) has more than ``cap`` nodes, or
    that refers to itself; each distinct node is visited once (sizes memoised)."""
    sizes: dict[int, int] = {}
    busy: set[int] = set()

    def size(node) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in busy:
            raise _Refused("an alias refers to a node that contains it", node.start_mark)
        busy.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            total += sum(size(child) for child in node.value)
        elif isinstance(node, yaml.MappingNode):
            total += sum(size(k) + size(v) for k, v in node.value)
        busy.discard(key)
        if total > cap:
            raise _Refused(
                f"{total:,}+ nodes with aliases expanded, over the cap {cap:,} "
                "(limits.yaml_nodes; raise it with --limit yaml_nodes=… if you mean it)",
                node.start_mark,
            )
        sizes[key] = total
        return total

    if root is not None:
        size(root)


_MERGE_TAG = "tag:yaml.org,2002:merge"


def _mapping_without_duplicates(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == _MERGE_TAG:  # `<<: *defaults`: merged by construct_mapping
            continue
        if not isinstance(key_node, yaml.ScalarNode):
            kind = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
            raise _Refused(
                f"a {kind} as a mapping key; keys must be plain names", key_node.start_mark
            )
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise _DuplicateKey(key, key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping_without_duplicates
)


def load_config(path: str | Path, limits: Mapping[str, float] | None = None) -> StudyConfig:
    """Parse a YAML file and validate it (CSV paths are relative to the file).

    Errors name the file: ``cfg.yaml: scenarios[0].filter.kind: unknown filter …``. A file
    larger than ``limits.config_bytes`` (only ``limits`` can raise it: the file is not read)
    or not UTF-8 text is rejected before parsing."""
    path = Path(path)
    try:
        with override_limits(limits):
            cap = limit("config_bytes")
        try:  # a FIFO, device or directory is refused before anything blocks on it
            data = read_input_file(path, int(cap), "limits.config_bytes")
        except FileTooLarge as e:
            raise ConfigError(
                f"{path}: config {e}; raise it with --limit config_bytes=… if you mean it"
            ) from None
        text = data.decode("utf-8")
    except OSError as e:
        raise ConfigError(f"{path}: cannot read config ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: not a YAML text file (not UTF-8 at byte {e.start})") from None
    except ConfigError:
        raise
    except ValueError as e:  # a bad --limit value
        raise ConfigError(f"{path}: {e}") from None
    if "\x00" in text:
        raise ConfigError(f"{path}: not a YAML text file (contains NUL bytes)")
    try:
        with override_limits(limits):  # --limit yaml_depth=… / yaml_nodes=… apply here
            raw = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except _Refused as e:
        mark = e.problem_mark
        at = f" (line {mark.line + 1})" if mark is not None else ""
        raise ConfigError(f"{path}: YAML{at}: {e}") from None
    except yaml.YAMLError as e:
        first = str(e).splitlines()[0] if str(e) else "invalid YAML"
        mark = getattr(e, "problem_mark", None)
        at = f" (line {mark.line + 1})" if mark is not None else ""
        raise ConfigError(f"{path}: invalid YAML{at}: {first}") from None
    try:
        return validate_config(raw, path.resolve().parent, limits)
    except ConfigError as e:
        raise type(e)(f"{path}: {e}") from None


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and no spaces: the same config always gives the same text."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False, default=str)


def config_hash(config: StudyConfig | Mapping) -> str:
    """sha256 of the canonical JSON of the resolved config (``to_dict()`` of the typed
    config), execution keys left out."""
    if isinstance(config, StudyConfig):
        config = config.to_dict()
    core = {k: v for k, v in config.items() if k not in EXECUTION_KEYS}
    return hashlib.sha256(canonical_json(core).encode("utf-8")).hexdigest()
