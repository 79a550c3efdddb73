"""ΔE00 of a very large material set in bounded memory: chunks over K (issue 23, scale).

:func:`delta_e_chunked` evaluates one parameter set over K spectra read ``chunk`` at a time
from any sliceable source (an array, a ``numpy.memmap``, a generated texture such as
:class:`spectral_jax.datasets.MixtureTexture`): each chunk's reference and test colour are
one compiled program (the last chunk padded to the same shape, so every chunk runs the same
program), and only the (I, K) ΔE comes back. Memory: one chunk of spectra and its
intermediates, plus the result.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ..representations import Representation
from ._evaluate import (
    Evaluator,
    Prepared,
    _check_values,
    _reference,
    delta_e_from,
    resolve_illuminants,
)

#: Spectra per chunk by default: small enough that a chunk's intermediates (MESE: its
#: (C, 81, n) complex reconstruction terms) stay in cache, large enough to amortise a call.
DEFAULT_CHUNK = 1024


def _data_dependent(rep: Representation) -> bool:
    """True when the representation fits state to the spectra it is given (LIN's basis):
    chunks would each fit their own, so the answer would depend on the chunking."""
    return type(rep).prepare is not Representation.prepare


@functools.partial(jax.jit, static_argnums=(0, 1, 2))
def _chunk_delta_e(rep, core_rep, white, params, illuminants, reflectances):
    """ΔE00 (I, C) of one chunk: the reference (Lab, white, k) and the test colour in one
    program."""
    lab_ref, white_ref, k = _reference(
        illuminants, reflectances, getattr(rep, "product", "samples")
    )
    state = rep.prepare(illuminants, reflectances)
    arrays = Prepared(illuminants, reflectances, lab_ref, white_ref, k, state)
    return delta_e_from(core_rep, white, params, arrays)


def delta_e_chunked(
    rep: Representation,
    illuminants,
    reflectances: Any,
    params: Mapping | None = None,
    *,
    chunk: int = DEFAULT_CHUNK,
    white: str = "reference",
    dtype: str | None = None,
    timings: list | None = None,
) -> np.ndarray:
    """ΔE00 (I, K) of ``rep`` at ``params`` over K spectra, ``chunk`` at a time.

    ``reflectances``: anything with ``len()`` whose slices ``reflectances[a:b]`` are
    (b − a, 81) arrays on the 380–780/5 nm grid (an array, a memmap, a texture that makes
    its spectra on demand). ``illuminants`` as :class:`Evaluator` takes them. Equal to
    ``Evaluator(rep, illuminants, reflectances, white).delta_e(params)`` (the same per-pair
    arithmetic). A representation that fits its state to the spectra (LIN) is refused: each
    chunk would fit its own basis. ``timings``, a list, receives each chunk's
    ``(seconds, spectra)``: its evaluation from the host array to the host result (the
    source's own slicing not included).
    """
    if _data_dependent(rep):
        raise ValueError(
            f"{rep.method}{rep.samples} fits its state to the spectra it is given; chunks "
            "over K would each fit their own (evaluate it with Evaluator)"
        )
    if isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1:
        raise ValueError(f"chunk: expected a positive integer, got {chunk!r}")
    total = len(reflectances)
    if total < 1:
        raise ValueError("reflectances: no spectra")
    size = int(min(chunk, total))
    _, ill = resolve_illuminants(illuminants)
    first = np.asarray(reflectances[0:size])
    # the first chunk checks every argument (values, shapes, params) the way Evaluator does
    ev = Evaluator(rep, ill, first, white, dtype)
    params = ev._canonical(params or {})
    illum = ev.illuminants
    out = np.empty((illum.shape[0], total), dtype=np.dtype(ev.reflectances.dtype))
    for start in range(0, total, size):
        block = first if start == 0 else np.asarray(reflectances[start : start + size])
        n = block.shape[0]
        if block.ndim != 2 or block.shape[1] != 81 or n == 0:
            raise ValueError(f"reflectances[{start}:{start + size}]: expected (n, 81) spectra")
        if start:
            _check_values(block, f"reflectances[{start}:{start + n}]")
        if n < size:  # the last chunk: padded by repeating its last spectrum
            block = np.concatenate([block, np.repeat(block[-1:], size - n, 0)])
        t0 = time.perf_counter()
        d = _chunk_delta_e(
            ev.rep, ev.core_rep, white, params, illum, jnp.asarray(block, ev.reflectances.dtype)
        )
        out[:, start : start + n] = np.asarray(d)[:, :n]
        if timings is not None:
            timings.append((time.perf_counter() - t0, n))
    return out
