"""A plan's compiled programs, kept on disk as executables beside JAX's compilation cache.

JAX's persistent cache stores compiled XLA, but finds an entry by the lowered program:
every run traces and lowers each program again before it can look it up, and for a plan
(a few dozen programs, each run a few hundred times at most) tracing and lowering is most of
a warm run. Here a program is stored as a serialized executable
(``jax.experimental.serialize_executable``) under a key computed without tracing: the
program's name and static arguments, its arguments' tree, shapes and dtypes, the JAX
version, its configuration and what else shapes a compilation (``XLA_FLAGS``, backend,
device) and a digest of this package's files (code and data), so an edit to any of them is a new
key. A key that cannot be computed (a static argument of a kind :func:`_describe` does not
know) and a program with a custom call (:data:`_CUSTOM_CALL`) are never stored: they are
compiled as usual (JAX's own cache still holds them). The store lives in
``<jax_compilation_cache_dir>/planner`` and is off whenever that cache is
(``--no-cache``); an entry that cannot be read is compiled again and rewritten. A loaded
executable takes its XLA configuration from ``XLA_FLAGS`` only, so a program is stored only
where ``XLA_FLAGS`` holds the options it was compiled with (the CLI's ``plan`` sets them)
and only after the executable loaded back gave the same values.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
import pickle
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import jax
import numpy as np

_MEMORY: dict = {}
#: A program calling a custom target (LAPACK's, a host callback) is not stored: its
#: handler is registered when a program using it is lowered, which a loaded one never is,
#: so it would call a handler this process does not have.
_CUSTOM_CALL = "custom_call_target="
#: Bumped when the stored format changes.
_FORMAT = 1


@functools.cache
def _package_digest() -> str:
    """sha256 over every file of the package (relative path and bytes), caches skipped."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*")):
        if path.is_dir() or "__pycache__" in path.parts or path.suffix in (".pyc", ".pyo"):
            continue
        h.update(str(path.relative_to(root)).encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


class _Unknown(Exception):
    pass


def _describe(x: Any) -> str:
    """A text that determines ``x`` (a static argument): dataclasses by their class and
    fields, containers by their items, arrays by dtype, shape and bytes; anything else
    raises :class:`_Unknown` (its repr may not determine it)."""
    if x is None or isinstance(x, bool | int | float | str | bytes):
        return f"{type(x).__name__}:{x!r}"
    if isinstance(x, tuple | list):
        return f"{type(x).__name__}(" + ",".join(_describe(v) for v in x) + ")"
    if isinstance(x, dict):
        items = sorted((_describe(k), _describe(v)) for k, v in x.items())
        return "dict(" + ",".join(f"{k}={v}" for k, v in items) + ")"
    if isinstance(x, np.ndarray | np.generic | jax.Array):
        a = np.asarray(x)
        return f"array({a.dtype.str},{a.shape},{hashlib.sha256(a.tobytes()).hexdigest()})"
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        cls = type(x)
        fields = ",".join(
            f"{f.name}={_describe(getattr(x, f.name))}" for f in dataclasses.fields(x)
        )
        return f"{cls.__module__}.{cls.__qualname__}({fields})"
    raise _Unknown(type(x).__qualname__)


def _signature(args) -> tuple:
    leaves, tree = jax.tree.flatten(args)
    return tree, tuple(
        (np.shape(x), np.dtype(getattr(x, "dtype", type(x))).str, bool(getattr(x, "weak_type", 0)))
        for x in leaves
    )


def _same(a, b) -> bool:
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    return len(la) == len(lb) and all(
        np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True)
        for x, y in zip(la, lb, strict=True)
    )


def _store() -> Path | None:
    if not jax.config.jax_enable_compilation_cache:
        return None
    d = jax.config.jax_compilation_cache_dir
    return Path(d) / "planner" if d else None


def _config() -> str:
    """JAX's configuration (x64, matmul precision, …), less the caches' and logging's own
    settings, which do not change a program."""
    items = sorted(
        (k, repr(v)) for k, v in jax.config.values.items() if "cache" not in k and "log" not in k
    )
    return repr(items)


def _key(name: str, static, sig, options) -> str | None:
    try:
        described = _describe(static)
    except _Unknown:
        return None
    dev = jax.devices()[0]
    text = "\n".join(
        [
            str(_FORMAT),
            name,
            described,
            str(sig[0]),
            repr(sig[1]),
            _describe(dict(options or {})),
            jax.__version__,
            os.environ.get("XLA_FLAGS", ""),
            _config(),
            dev.platform,
            str(getattr(dev, "device_kind", "")),
            _package_digest(),
        ]
    )
    return hashlib.sha256(text.encode()).hexdigest()


def _flags_hold(options: Mapping | None, environ=os.environ) -> bool:
    """Whether ``XLA_FLAGS`` sets every compile option in ``options`` to its value. A
    loaded executable is configured from ``XLA_FLAGS`` alone (the options a program was
    compiled with do not travel with it), so only such programs are stored."""
    given = dict(f[2:].split("=", 1) for f in environ.get("XLA_FLAGS", "").split() if "=" in f)
    for k, v in (options or {}).items():
        want = str(v).lower() if isinstance(v, bool) else str(v)
        if given.get(k, "").lower() != want.lower():
            return False
    return True


def stored_program(
    name: str,
    static,
    compile_: Callable[[], Any],
    args: tuple,
    options: Mapping | None = None,
) -> Callable:
    """The executable of program ``name`` (static arguments ``static``, hashable) for
    ``args``: from this process's memory, else from the store, else ``compile_()`` (a
    ``jax.stages.Compiled`` for ``args``, compiled with XLA ``options``), then stored —
    where ``XLA_FLAGS`` holds ``options`` (:func:`_flags_hold`) and the executable loaded
    back gives the compiled one's values bit for bit. An executable that JAX's own
    persistent cache served does not load back, so it is not stored (the next run is
    served by that cache again). Call it with ``*args``."""
    from jax.experimental.serialize_executable import deserialize_and_load, serialize

    sig = _signature(args)
    mem = (name, static, sig)
    if mem in _MEMORY:
        return _MEMORY[mem]
    store = _store() if _flags_hold(options) else None
    key = None if store is None else _key(name, static, sig, options)
    path = None if key is None else store / f"{name}-{key}.bin"
    exe = None
    if path is not None and path.is_file():
        try:
            blob, out_tree = pickle.loads(path.read_bytes())
            exe = deserialize_and_load(blob, jax.tree.structure((args, {})), out_tree)
        except Exception:  # noqa: BLE001 - a torn or foreign entry: compile it again
            exe = None
    if exe is None:
        exe = compile_()
        if path is not None and _CUSTOM_CALL in exe.as_text():
            path = None  # its handler may be registered only by a lowering (see above)
        if path is not None:
            try:
                blob, _, out_tree = serialize(exe)
                back = deserialize_and_load(blob, jax.tree.structure((args, {})), out_tree)
                if _same(back(*args), exe(*args)):
                    path.parent.mkdir(parents=True, exist_ok=True)
                    tmp = path.with_suffix(f".{os.getpid()}.tmp")
                    tmp.write_bytes(pickle.dumps((blob, out_tree)))
                    os.replace(tmp, path)
            except Exception:  # noqa: BLE001 - the store is an optimisation: never fail for it
                pass
    _MEMORY[mem] = exe
    return exe
