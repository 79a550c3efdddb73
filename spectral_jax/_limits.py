"""Size budgets checked before anything is allocated or written.

A config (or a CSV, or a grid) asks for work whose size is known before it starts: the
number of expanded scenarios, grid points, heat-map cells, samples of a representation,
the reach of the extended filter grid, the bytes of an input file. Each has a documented
cap (:data:`DEFAULT_LIMITS`); exceeding it is a one-line error naming the key, the size
asked for and the cap, raised at validation. A user who means it raises a cap with a
``limits:`` section in the config or ``spectral-jax run --limit KEY=VALUE``; inside Python,
``with override_limits(scenarios=10**6): ...``.

The caps are far above every shipped config (``thesis_filters.yaml`` expands 34,983
scenarios; its largest grid has 31 values per axis) and far below what exhausts a
workstation (each is sized so the work it admits fits in a few GiB and minutes to hours).
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from collections.abc import Iterator, Mapping

#: key → (cap, what it counts). The caps are documented in docs/config.md ("limits").
LIMITS_DOC: dict[str, tuple[float, str]] = {
    "scenarios": (500_000, "expanded scenarios of a config (before × sets × labels)"),
    "grid_values": (100_000, "values one {grid: [start, stop, step]} may produce"),
    "grid_points": (1_000_000, "points of one optimise grid search (product of its axes)"),
    "heatmap_cells": (250_000, "cells of one optimise heat map (resolution²)"),
    "samples": (4096, "stored values N of one representation (PS/RS/RE-N, CS-m, LIN-n)"),
    "max_radius": (64.0, "reach of the extended filter grid, in target spacings"),
    "file_bytes": (512 * 2**20, "bytes of an input CSV, on disk and after gunzip"),
    "config_bytes": (4 * 2**20, "bytes of a YAML config file (CLI --limit only)"),
    "description_chars": (10_000, "characters of a config's description"),
    "chunk": (4096, "parameter sets one compiled call evaluates at once (chunk)"),
    "starts": (1024, "start points of one optimise tuning (starts)"),
    "screen": (1024, "shape points per radius level of one start screening (screen)"),
    "yaml_nodes": (1_000_000, "nodes of a YAML config, aliases expanded"),
    "yaml_depth": (100, "nesting depth of a YAML config's lists and mappings"),
}
#: Largest |spectral value| an input (a CSV, an array given to ``sj.evaluate``/``Evaluator``)
#: may hold: values, gradients and ΔE stay finite up to it in float32 and float64
#: (tests/test_stability.py); 1e38 overflows float32 XYZ, 1e300 float64 XYZ·Lab products.
MAX_ABS_VALUE = 1e30
DEFAULT_LIMITS: dict[str, float] = {k: v for k, (v, _) in LIMITS_DOC.items()}

_CURRENT: contextvars.ContextVar[Mapping[str, float]] = contextvars.ContextVar(
    "spectral_jax_limits", default=DEFAULT_LIMITS
)


def limit(key: str) -> float:
    """The cap in force for ``key`` (the default unless overridden)."""
    return _CURRENT.get()[key]


def current_limits() -> dict[str, float]:
    """All caps in force."""
    return dict(_CURRENT.get())


def validate_limits(spec: Mapping | None, where: str = "limits") -> dict[str, float]:
    """Check a ``limits:`` mapping (known keys, positive finite numbers) → overrides."""
    if spec is None:
        return {}
    if not isinstance(spec, Mapping):
        raise ValueError(f"{where}: expected a mapping key → cap, got {type(spec).__name__}")
    out = {}
    for key, value in spec.items():
        if key not in DEFAULT_LIMITS:
            raise ValueError(
                f"{where}: unknown key {key!r} (valid keys: {', '.join(DEFAULT_LIMITS)})"
            )
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not ok or not finite_number(value) or value <= 0:
            raise ValueError(
                f"{where}.{key}: expected a positive finite number, got {shown(value)}"
            )
        if key != "max_radius" and value < 1:  # a count: 0.5 must not become a cap of 0
            raise ValueError(f"{where}.{key}: expected a count ≥ 1, got {shown(value)}")
        out[key] = float(value) if key == "max_radius" else int(value)
    return out


@contextlib.contextmanager
def override_limits(overrides: Mapping[str, float] | None = None, **more) -> Iterator[dict]:
    """Raise (or lower) caps inside the ``with`` block; nested blocks stack."""
    new = {**_CURRENT.get(), **validate_limits({**(overrides or {}), **more})}
    token = _CURRENT.set(new)
    try:
        yield new
    finally:
        _CURRENT.reset(token)


def over_cap(key: str, asked: float) -> str | None:
    """Why ``asked`` is refused for ``key`` (the size asked for and the cap), or None."""
    cap = limit(key)
    if asked <= cap:  # NaN is refused too
        return None
    return (
        f"asks for {_fmt(asked)} ({LIMITS_DOC[key][1]}), over the cap {_fmt(cap)}; raise it "
        f"with 'limits: {{{key}: …}}' in the config or --limit {key}=… if you mean it"
    )


def check_limit(key: str, asked: float, where: str, error: type[Exception] = ValueError) -> None:
    """Raise ``error`` naming ``where``, the size asked for and the cap, if ``asked > cap``."""
    reason = over_cap(key, asked)
    if reason is not None:
        raise error(f"{where}: {reason}")


def check_count(
    key: str, value, where: str, error: type[Exception] = ValueError, minimum: int = 1
) -> int:
    """``value`` as an int: an integer (an integral float too) ≥ ``minimum`` within the
    cap of ``key``; else ``error`` naming ``where`` (one line, before anything is sized)."""
    if not _is_integral(value) or value < minimum:
        raise error(f"{where}: expected an integer ≥ {minimum}, got {shown(value)}")
    check_limit(key, value, where, error)
    return int(value)


#: Seeds index Halton sequences (skip = 1000·seed) and numpy generators: 0 … 2³² − 1.
MAX_SEED = 2**32 - 1


def check_seed(value, where: str, error: type[Exception] = ValueError) -> int:
    """A seed: an integer in [0, :data:`MAX_SEED`]; else ``error`` naming ``where``."""
    if not _is_integral(value) or not 0 <= value <= MAX_SEED:
        raise error(f"{where}: expected an integer seed in [0, {MAX_SEED:,}], got {shown(value)}")
    return int(value)


def finite_number(value) -> bool:
    """``math.isfinite`` that reads an int beyond float range as not finite (no OverflowError)."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _is_integral(value) -> bool:
    import numbers

    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return False
    try:
        return math.isfinite(value) and float(value).is_integer()
    except (OverflowError, TypeError, ValueError):
        return isinstance(value, numbers.Integral)


def shown(value) -> str:
    """``repr(value)`` for an error message, an integer of 16 or more digits in compact
    form (``1e+300``, not 300 digits; beyond float range ``±1e+N``); lists element-wise."""
    if isinstance(value, list | tuple):
        inner = ", ".join(shown(v) for v in value)
        if isinstance(value, tuple):
            return f"({inner}{',' if len(value) == 1 else ''})"
        return f"[{inner}]"
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**15:
        try:
            return f"{float(value):.3g}"
        except OverflowError:  # past 1.8e308: the digit count alone (bit_length is exact)
            return f"{'-' if value < 0 else ''}1e+{int(value.bit_length() * math.log10(2))}"
    return repr(value)


def _fmt(x: float) -> str:
    if isinstance(x, float) and not x.is_integer():
        return f"{x:g}"
    if not math.isfinite(x):
        return str(x)
    if abs(x) >= 1e15:  # not a 300-digit number
        return shown(int(x)) if isinstance(x, int) else f"{float(x):.3g}"
    return f"{int(x):,}"


def _kind(mode: int) -> str:
    import stat

    for test, what in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return what
    return "not a regular file"


def read_input_file(path, cap: int, what: str) -> bytes:
    """At most ``cap + 1`` bytes of the regular file ``path`` (the caller compares with
    ``cap``). A directory, FIFO, device or socket is refused (OSError with a message naming
    its kind) without blocking: opened with ``O_NONBLOCK`` (a FIFO with no writer would
    block ``open``) and checked with ``fstat`` on that descriptor, before any read. ``what``
    names the file in the size message (e.g. ``limits.file_bytes``)."""
    import os
    import stat

    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise IsADirectoryError(0, f"{_kind(st.st_mode)}, not a regular file")
        if st.st_size > cap:
            raise FileTooLarge(st.st_size, cap, what)
        os.set_blocking(fd, True)
        chunks, left = [], cap + 1
        while left > 0:
            block = os.read(fd, min(left, 1 << 20))
            if not block:
                break
            chunks.append(block)
            left -= len(block)
        return b"".join(chunks)
    finally:
        os.close(fd)


class FileTooLarge(ValueError):
    """An input file over its byte cap (raised before it is read)."""

    def __init__(self, size: int, cap: int, what: str):
        super().__init__(f"file is {size:,} bytes, over the cap {cap:,} ({what})")
        self.size, self.cap = size, cap
