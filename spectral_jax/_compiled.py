"""Ahead-of-time compiled programs with chosen XLA options, once per key and shapes.

``jax.jit`` compiles with XLA's defaults; a program that compiles far longer than it runs
(a compiled-in solver loop, a single-set evaluation asked a few times) is cheaper at a
lower optimisation level. :func:`compiled` lowers and compiles such a program once per
(key, argument shapes and dtypes) and shares it across threads: a study's runner compiles
programs ahead in worker threads while the main thread waits only for the one it needs.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping

import jax
import numpy as np

_EXECUTABLES: dict = {}
_LOCK = threading.Lock()
_IN_FLIGHT: dict = {}


def _signature(args) -> tuple:
    """Tree, shapes, dtypes and placements (an executable is compiled for its devices)."""
    leaves, tree = jax.tree.flatten(args)
    return tree, tuple(
        (np.shape(x), np.dtype(getattr(x, "dtype", type(x))).str, _placement(x)) for x in leaves
    )


def _placement(x):
    sharding = getattr(x, "sharding", None)
    try:
        hash(sharding)
    except TypeError:
        return None
    return sharding


def compiled(key, jitted, *args, options: Mapping):
    """AOT-compile ``jitted`` for ``args`` once per (key, shapes) with XLA ``options``;
    return it and the seconds this call spent compiling or waiting for another thread's
    compilation of it (0.0 when it existed).

    Thread-safe: a program compiled ahead in a worker thread is compiled once; a caller
    that needs it meanwhile waits for it (if that compilation fails, the caller compiles).
    """
    full = (key, _signature(args))
    t0, waited = time.perf_counter(), False
    while True:
        with _LOCK:
            if full in _EXECUTABLES:
                return _EXECUTABLES[full], (time.perf_counter() - t0 if waited else 0.0)
            pending = _IN_FLIGHT.get(full)
            if pending is None:
                _IN_FLIGHT[full] = threading.Event()
                break
        waited = True
        pending.wait()  # the owner finished (or failed: then compile here)
    try:
        exe = jitted.lower(*args).compile(dict(options))
        with _LOCK:
            _EXECUTABLES[full] = exe
    finally:
        with _LOCK:
            _IN_FLIGHT.pop(full).set()
    return exe, time.perf_counter() - t0
