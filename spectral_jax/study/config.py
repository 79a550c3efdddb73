"""Read and strictly validate a study config (YAML) into the typed, frozen config.

The YAML is read here (a safe loader with caps on size, nesting and aliases; numbers per
YAML 1.2), checked by the pydantic models of :mod:`._models` and :mod:`._optimise_schema`
(:class:`Study` is the top level), and resolved into a :class:`~._schema.StudyConfig`: every
parameter an explicit tuple (grids expanded; a filter's ``extent`` list is kept, and turned
into ``radius = 2.5 · e / Δ_N`` per N when the scenarios are expanded, SPEC §4), defaults
filled in, CSV paths absolute with the file's sha256. Its hash (sha256 of the canonical JSON
of ``to_dict()``, see :func:`config_hash`) identifies a run directory's results, so a rerun
can resume. Every error is a one-line :class:`ConfigError` naming the key path.

Validation imports no JAX (the facts it checks against live in jax-free modules:
:mod:`spectral_jax.filters._spec`, :mod:`spectral_jax.representations._options`,
:mod:`spectral_jax.evaluation._modes`), so a misspelt key anywhere is answered at once.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, ClassVar

import yaml
from pydantic import BeforeValidator, ValidationError, model_validator

from .._limits import (
    FileTooLarge,
    check_limit,
    current_limits,
    limit,
    override_limits,
    read_input_file,
    validate_limits,
)
from ..datasets import REFLECTANCE_SETS, illuminant_names, is_csv_path, reflectances
from ..evaluation import WHITE_MODES
from ._errors import ConfigError, Invalid, below, choice, did_you_mean, expect
from ._models import (
    Model,
    Scenario,
    _is_str,
    _scenario_list,
    _v,
    _validate,
    capped,
    first_error,
    one_of,
    positive_int,
    text,
    within_cap,
)
from ._schema import FilterEntry, FrozenDict, ReflectanceSource, ScenarioEntry, StudyConfig, freeze
from ._values import unique, value_list

#: ``sweep_dtype``: what parameter sweeps compute in (:func:`~.runner.sweep_dtype_of`).
SWEEP_DTYPES = ("auto", "float32", "float64")
#: Keys that steer how a run is executed but not its numbers: left out of the hash.
EXECUTION_KEYS = ("chunk", "batch_size", "limits")
DEFAULT_CHUNK = 64
DEFAULT_BATCH_SIZE = 256


def _reflectance_names(spec: Any) -> str | tuple[str, ...]:
    what = "a reflectance set name or a CSV path"
    if not isinstance(spec, list):
        return expect(spec, str, what)
    if not spec:
        raise Invalid("empty list")
    for i, s in enumerate(spec):
        with below(f"[{i}]"):
            expect(s, str, what)
    return tuple(spec)


def _illuminant_groups(spec: Any) -> dict[str, tuple[str, ...]]:
    expect(spec, Mapping, "a mapping label → list of illuminant names")
    if not spec:
        raise Invalid("needs at least one labelled group, e.g. NF: [A, B, C]")
    out = {}
    for label, names in spec.items():
        with below(f".{label}"):
            if not isinstance(label, str) or not label or "/" in label:
                raise Invalid("a label must be a non-empty string without '/'")
            out[label] = tuple(unique(value_list(names, _is_str, "an illuminant name")))
    return out


def _optimise(v: Any) -> Any:
    """The ``optimise:`` section's model (:mod:`._optimise_schema`, imported only when a
    config has the section)."""
    from ._optimise_schema import Optimise

    return None if v is None else _validate(Optimise, v)


def _learned(v: Any) -> Any:
    """The ``learned:`` section's model (:mod:`._learned`, imported only when given)."""
    from ._learned import Learned

    return None if v is None else _validate(Learned, v)


def _render(v: Any) -> Any:
    """The ``render:`` section's model (:mod:`._render`, imported only when given)."""
    from ._render import Render

    return None if v is None else _validate(Render, v)


class Study(Model):
    """A study config: what is evaluated (scenarios), tuned (``optimise``) and rendered
    (``render``), on which reflectances under which labelled illuminant groups."""

    what: ClassVar[str] = "a mapping at the top level"

    name: text()
    description: text("text") = ""
    reflectances: _v(_reflectance_names) = "builtin"
    illuminants: _v(_illuminant_groups, dict) = None
    white: one_of(WHITE_MODES, "white") = "reference"
    scenarios: Annotated[list[Scenario], BeforeValidator(_scenario_list)] = []
    optimise: _v(_optimise) = None
    render: _v(_render) = None
    learned: _v(_learned) = None
    chunk: capped("chunk") = DEFAULT_CHUNK
    batch_size: _v(positive_int, int) = DEFAULT_BATCH_SIZE
    sweep_dtype: one_of(SWEEP_DTYPES, "dtype") = "auto"
    limits: Any = None

    @model_validator(mode="after")
    def _rules(self):
        given = self.model_fields_set
        if "illuminants" not in given and "learned" not in given:  # learned: names its own
            raise Invalid("missing required key 'illuminants'")
        if not {"scenarios", "optimise", "render", "learned"} & given:
            raise Invalid("missing required key 'scenarios' (or an 'optimise' or 'render' section)")
        if not self.scenarios and not {"optimise", "render", "learned"} & given:
            raise Invalid(
                "needs at least one scenario (or an 'optimise' or 'render' section)",
                ".scenarios",
            )
        names = [s.name for s in self.scenarios]
        for i, n in enumerate(names):
            if n in names[:i]:
                raise Invalid(f"{n!r} is used by an earlier scenario", f".scenarios[{i}].name")
        within_cap("description_chars", [len(self.description)], ".description")
        return self


def _reflectance_source(spec: str, where: str, base_dir: Path) -> ReflectanceSource:
    """One reflectance entry: a built-in set name or a CSV path (relative to the config)."""
    if spec in REFLECTANCE_SETS:
        return ReflectanceSource(spec, spec)
    if not is_csv_path(spec):
        raise ConfigError(
            f"{where}: unknown reflectance set {spec!r}{did_you_mean(spec, REFLECTANCE_SETS)} "
            f"(valid: {', '.join(REFLECTANCE_SETS)}, or a path to a .csv/.csv.gz file)"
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
    return ReflectanceSource(stem, str(path), hashlib.sha256(path.read_bytes()).hexdigest())


def _reflectances(spec: str | tuple, base_dir: Path) -> tuple[ReflectanceSource, ...]:
    items = spec if isinstance(spec, tuple) else [spec]
    out = [
        _reflectance_source(
            s, f"reflectances[{i}]" if isinstance(spec, tuple) else "reflectances", base_dir
        )
        for i, s in enumerate(items)
    ]
    names = [o.name for o in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"reflectances: two entries share the set name {dup[0]!r}; rename a file")
    return tuple(out)


def _illuminants(groups: Mapping[str, tuple[str, ...]]) -> FrozenDict:
    valid = illuminant_names()
    for label, names in groups.items():
        for i, n in enumerate(names):
            try:
                choice(n, valid, "illuminant")
            except Invalid as e:
                raise ConfigError(f"illuminants.{label}[{i}]: {e}") from None
    return FrozenDict(groups)


def _scenario_entry(s, white: str) -> ScenarioEntry:
    filters = tuple(FilterEntry(f.kind, FrozenDict(f.params)) for f in (s.filter or ()))
    return ScenarioEntry(
        name=s.name,
        methods=s.method,
        samples=s.samples,
        white=s.white or (white,),
        options=FrozenDict(s.options),
        filters=filters,
    )


def validate_config(
    raw: Any, base_dir: str | Path = ".", limits: Mapping[str, float] | None = None
) -> StudyConfig:
    """Check a parsed config strictly and return the typed config (see module doc).

    Sizes are checked against the caps of :mod:`spectral_jax._limits` before anything is
    built: the defaults, raised or lowered by the config's ``limits:`` section and then by
    ``limits`` (the CLI's ``--limit``). The caps in force are kept in the resolved config
    (``limits``, an execution key: not part of the hash)."""
    if isinstance(raw, Mapping) and "limits" in raw:
        try:
            own = validate_limits(raw.get("limits"), "limits")
        except ValueError as e:
            raise ConfigError(str(e)) from None
    else:
        own = {}
    base = Path(base_dir)
    with override_limits({**own, **(limits or {})}):
        raw = _absolute_generalise(raw, base)
        try:
            model = Study.model_validate(raw)
        except ValidationError as e:
            raise first_error(e) from None
        config = _resolve(model, raw, base)
        return dataclasses.replace(config, limits=FrozenDict(current_limits()))


def _absolute_generalise(raw: Any, base_dir: Path) -> Any:
    """CSV paths in ``optimise.generalise`` made absolute, relative to the config file."""
    opt = raw.get("optimise") if isinstance(raw, Mapping) else None
    gen = opt.get("generalise") if isinstance(opt, Mapping) else None
    if not isinstance(gen, Mapping):
        return raw

    def _abs(v):
        return str((base_dir / v).resolve()) if is_csv_path(v) else v

    fixed = {k: ([_abs(x) for x in v] if isinstance(v, list) else _abs(v)) for k, v in gen.items()}
    return {**raw, "optimise": {**opt, "generalise": fixed}}


def _resolve(m: Study, raw: Mapping, base_dir: Path) -> StudyConfig:
    """The validated models → the typed config, checking what needs data: the expanded
    scenarios' count, illuminant names, CSV files, the optimise rules, the render."""
    from .scenarios import check_representations, check_unique_names, count_scenarios

    scenarios = tuple(_scenario_entry(s, m.white) for s in m.scenarios)
    check_limit("scenarios", count_scenarios(scenarios), "scenarios", ConfigError)
    optimise = None
    if m.optimise is not None:
        from ._optimise_schema import resolve_optimise

        optimise = resolve_optimise(m.optimise, raw["optimise"])
    refl = _reflectances(m.reflectances, base_dir)
    illuminants = _illuminants(m.illuminants or {})
    render = None
    if m.render is not None:  # only when present: other configs keep their hash
        from ._render import resolve_render

        groups = {k: list(v) for k, v in illuminants.items()}
        render = freeze(resolve_render(m.render, groups, base_dir))
    learned = None
    if m.learned is not None:  # only when present: other configs keep their hash
        from ._learned import resolve_learned

        learned = freeze(resolve_learned(m.learned, base_dir, _reflectance_source))
    config = StudyConfig(
        name=m.name,
        description=m.description,
        reflectances=refl,
        illuminants=illuminants,
        white=m.white,
        scenarios=scenarios,
        optimise=optimise,
        chunk=m.chunk,
        batch_size=m.batch_size,
        sweep_dtype=m.sweep_dtype,
        render=render,
        learned=learned,
    )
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

# Numbers per YAML 1.2's core schema, not PyYAML's YAML 1.1: `1_0` (1.1: ten) and `1:30`
# (1.1: sexagesimal ninety) are text, so a typo is refused by the key that wanted a number;
# `010` is ten (1.1: octal eight), `0o10` octal, `0x1f` hex; `1e-3` is a number (1.1 wants
# a dot: 1.0e-3). Booleans stay YAML's true/false and are never numbers (the schema's
# checks refuse them by key).
_INT_TAG, _FLOAT_TAG = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
_StrictLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in (_INT_TAG, _FLOAT_TAG)]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_StrictLoader.add_implicit_resolver(
    _INT_TAG, re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"), list("-+0123456789")
)
_StrictLoader.add_implicit_resolver(
    _FLOAT_TAG,
    re.compile(
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
    ),
    list("-+0123456789."),
)


def _int_12(loader, node) -> int:
    text = loader.construct_scalar(node)
    if text[:2] in ("0o", "0x"):
        return int(text, 0)
    if len(text.lstrip("+-")) > 400:  # Python refuses str → int past 4,300 digits
        raise _Refused(f"a {len(text):,}-digit integer (no config needs one)", node.start_mark)
    return int(text, 10)


_StrictLoader.add_constructor(_INT_TAG, _int_12)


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
