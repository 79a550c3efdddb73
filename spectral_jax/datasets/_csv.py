"""Read user spectra (CSV files, colour-science objects) onto the dense 380–780/5 nm grid."""

from __future__ import annotations

import csv
import gzip
import io
import os
import warnings
import zlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from spectral_jax._grid import WAVELENGTH_MAX, WAVELENGTH_MIN, WAVELENGTH_STEP, WAVELENGTHS
from spectral_jax._limits import FileTooLarge, limit, read_input_file

from .._limits import MAX_ABS_VALUE  # the one definition, beside the caps

__all__ = ["read_spectra_csv", "spectra_from_colour"]

_HALF = WAVELENGTH_STEP / 2.0
_NODE_ATOL = 1e-6  # nm; a file wavelength this close to a dense node counts as that node


def _read_text(path: str | os.PathLike, name: str) -> str:
    """The file's text; gzip (by magic bytes) is decompressed in a stream. The file on disk
    and its decompressed data may each hold at most ``limits.file_bytes`` (a gzip bomb stops
    at the cap, never fills memory); corrupt data of any kind is a ValueError naming it."""
    cap = int(limit("file_bytes"))
    try:  # a FIFO, device or directory is refused before anything blocks on it
        raw = read_input_file(path, cap, "limits.file_bytes")
    except FileTooLarge as exc:
        raise ValueError(
            f"{name}: {exc}; raise it with 'limits: {{file_bytes: …}}' if you mean it"
        ) from None
    except OSError as exc:
        raise ValueError(f"{name}: cannot read file ({exc.strerror or exc})") from None
    if raw[:2] == b"\x1f\x8b":  # gzip magic, whatever the file is called
        raw = _gunzip(raw, name, cap)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{name}: not UTF-8 text (byte {exc.start})") from None


def _gunzip(raw: bytes, name: str, cap: int) -> bytes:
    """Decompress (all members) without ever holding more than ``cap`` + one chunk."""
    out = bytearray()
    try:
        with gzip.GzipFile(fileobj=io.BytesIO(raw)) as fh:
            while chunk := fh.read(1 << 20):
                out += chunk
                if len(out) > cap:
                    raise ValueError(
                        f"{name}: decompresses to more than {cap:,} bytes (limits.file_bytes; "
                        "a gzip bomb?); raise the cap with 'limits: {file_bytes: …}' if meant"
                    )
    except (OSError, EOFError, zlib.error) as exc:
        raise ValueError(f"{name}: corrupt gzip data ({exc})") from None
    return bytes(out)


def _is_float(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def read_spectra_csv(path: str | os.PathLike) -> tuple[list[str], np.ndarray]:
    """Read spectra from a CSV file and resample them onto the dense 380–780 nm, 5 nm grid.

    Format: comma-separated text, optionally gzip-compressed (``.csv.gz``; detected by
    content). The first row is a header of names: the first cell names the wavelength
    column (any name), each further cell names one spectrum. Each following row holds a
    wavelength in nm, then one value per spectrum. Surrounding whitespace in cells is
    ignored, as are blank lines; CSV quoting is honoured. Wavelengths must be strictly
    increasing and cover 380–780 nm; any step or range, regular or irregular, is accepted.

    Resampling rule (s = median wavelength step of the file):

    * if s >= 5 nm and every dense node (380, 385, ..., 780) is among the file's
      wavelengths (data already on the 5 nm nodes), those values are taken unchanged;
    * if s < 5 nm (data finer than 5 nm), each dense node λ gets the mean of the samples
      with λ − 2.5 <= wavelength < λ + 2.5 (a box average over the half-open cell; the end
      cells, around 380 and 780, use any samples outside 380–780 that fall in them);
      a cell holding no sample falls back to linear interpolation (np.interp) at λ;
    * otherwise (coarser or off-node data) values are linearly interpolated at the nodes
      (np.interp).

    Returns ``(labels, values)``: the spectrum names from the header, in file order, and a
    float64 array of shape (K, 81).

    Raises ``ValueError`` with a one-line message naming the file and, where applicable,
    the row (1-based line number in the file, the header being line 1) and column (1-based
    index and header name), e.g. ``spectra.csv: row 7, column 3 ('patch 2'): non-numeric
    value 'abc'``, for: an empty file or a header with no data rows; a header that looks
    like data (every cell numeric); fewer than 2 columns; an empty or duplicate spectrum
    name; a row with a different number of cells than the header; a non-numeric, NaN or
    infinite cell; wavelengths not strictly increasing; a range not covering 380–780 nm.
    """
    name = os.fspath(path)
    if isinstance(name, bytes):
        name = os.fsdecode(name)
    text = _read_text(path, name)

    reader = csv.reader(io.StringIO(text), skipinitialspace=True)
    header: list[str] | None = None
    rows: list[tuple[int, list[str]]] = []
    try:
        for cells in reader:
            cells = [c.strip() for c in cells]
            if not cells or (len(cells) == 1 and not cells[0]):
                continue  # blank line
            if header is None:
                header = cells
                header_line = reader.line_num
            else:
                rows.append((reader.line_num, cells))
    except csv.Error as exc:
        raise ValueError(f"{name}: row {reader.line_num}: malformed CSV ({exc})") from None

    if header is None:
        raise ValueError(f"{name}: empty file (expected a header row and data rows)")
    where = f"{name}: row {header_line}"
    if all(_is_float(c) for c in header):
        raise ValueError(
            f"{where}: the first row is numeric; expected a header row of names "
            f"(wavelength column name, then one name per spectrum)"
        )
    ncol = len(header)
    if ncol < 2:
        raise ValueError(
            f"{where}: only {ncol} column; need a wavelength column and at least one spectrum"
        )
    seen: dict[str, int] = {}
    for j, label in enumerate(header[1:], start=2):
        if not label:
            raise ValueError(f"{where}, column {j}: empty spectrum name")
        if label in seen:
            raise ValueError(
                f"{where}: duplicate spectrum name {label!r} in columns {seen[label]} and {j}"
            )
        seen[label] = j
    if not rows:
        raise ValueError(f"{name}: no data rows after the header")

    data = np.empty((len(rows), ncol), dtype=np.float64)
    for i, (line, cells) in enumerate(rows):
        if len(cells) != ncol:
            raise ValueError(
                f"{name}: row {line}: {len(cells)} cells, but the header has {ncol} columns"
            )
        for j, cell in enumerate(cells):
            try:
                v = float(cell)
            except ValueError:
                raise ValueError(
                    f"{name}: row {line}, column {j + 1} ({header[j]!r}): "
                    f"non-numeric value {cell!r}"
                ) from None
            if not np.isfinite(v):
                raise ValueError(
                    f"{name}: row {line}, column {j + 1} ({header[j]!r}): non-finite value {cell!r}"
                )
            if j > 0 and abs(v) > MAX_ABS_VALUE:
                raise ValueError(
                    f"{name}: row {line}, column {j + 1} ({header[j]!r}): value {cell!r} is "
                    f"beyond ±{MAX_ABS_VALUE:g}, the range the pipeline keeps finite"
                )
            data[i, j] = v

    wl = data[:, 0]
    values = data[:, 1:]  # (N, K)
    for i in range(1, wl.size):
        if not wl[i] > wl[i - 1]:
            raise ValueError(
                f"{name}: row {rows[i][0]}, column 1 ({header[0]!r}): wavelength "
                f"{rows[i][1][0]} is not greater than the previous row's {rows[i - 1][1][0]} "
                f"(wavelengths must be strictly increasing)"
            )
    if wl[0] > WAVELENGTH_MIN or wl[-1] < WAVELENGTH_MAX:
        raise ValueError(
            f"{name}: wavelengths span {wl[0]:g}–{wl[-1]:g} nm, which does not cover "
            f"{WAVELENGTH_MIN:g}–{WAVELENGTH_MAX:g} nm"
        )

    labels = header[1:]
    return labels, _resample(wl, values)


def _interp(wl: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """np.interp per column: (N,), (N, K), (M,) -> (M, K)."""
    return np.stack([np.interp(at, wl, values[:, k]) for k in range(values.shape[1])], axis=1)


def _resample(wl: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Apply the resampling rule of :func:`read_spectra_csv`; returns (K, 81) float64."""
    step = float(np.median(np.diff(wl))) if wl.size > 1 else np.inf
    if step < WAVELENGTH_STEP:
        cell = np.floor((wl - (WAVELENGTH_MIN - _HALF)) / WAVELENGTH_STEP).astype(np.int64)
        inside = (cell >= 0) & (cell < WAVELENGTHS.size)
        sums = np.zeros((WAVELENGTHS.size, values.shape[1]))
        np.add.at(sums, cell[inside], values[inside])
        counts = np.bincount(cell[inside], minlength=WAVELENGTHS.size)
        out = np.empty_like(sums)
        full = counts > 0
        out[full] = sums[full] / counts[full, None]
        if not full.all():
            out[~full] = _interp(wl, values, WAVELENGTHS[~full])
        return np.ascontiguousarray(out.T)
    pos = np.searchsorted(wl, WAVELENGTHS)
    pos = np.clip(pos, 0, wl.size - 1)
    near = np.clip(pos - 1, 0, wl.size - 1)
    best = np.where(np.abs(wl[pos] - WAVELENGTHS) <= np.abs(wl[near] - WAVELENGTHS), pos, near)
    if np.all(np.abs(wl[best] - WAVELENGTHS) <= _NODE_ATOL):
        return np.ascontiguousarray(values[best].T)
    return np.ascontiguousarray(_interp(wl, values, WAVELENGTHS).T)


class SpectrumExtendedWarning(UserWarning):
    """A spectrum that does not cover 380–780 nm was extended to it."""


def _short_range(shape) -> tuple[float, float] | None:
    """The measured range of a spectrum that does not cover 380–780 nm, else None."""
    lo, hi = float(shape.start), float(shape.end)
    return None if lo <= WAVELENGTH_MIN and hi >= WAVELENGTH_MAX else (lo, hi)


def _warn_extension(short: list[tuple[str, tuple[float, float]]], total: int) -> None:
    """One warning for the spectra that colour-science's ``align`` extended beyond their
    measured range (its default extrapolator repeats the end values: constant extension)."""
    if not short:
        return

    name, (lo, hi) = short[0]
    more = f" and {len(short) - 1} more of {total}" if len(short) > 1 else ""
    warnings.warn(
        f"spectra_from_colour: {name!r}{more} measured over {lo:g}–{hi:g} nm only, extended "
        f"to {WAVELENGTH_MIN:g}–{WAVELENGTH_MAX:g} nm by repeating the end values "
        "(colour-science's default constant extrapolation)",
        SpectrumExtendedWarning,
        stacklevel=3,
    )


def spectra_from_colour(obj: Any) -> tuple[list[str], np.ndarray]:
    """Spectra from colour-science objects, aligned to the dense 380–780 nm, 5 nm grid.

    Accepts a ``colour.SpectralDistribution`` (one spectrum; label = its ``name``), a
    ``colour.MultiSpectralDistributions`` (labels = its ``labels``), a mapping of
    label -> ``SpectralDistribution`` (labels = the keys, e.g.
    ``colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]``) or a list/tuple of
    ``SpectralDistribution`` (labels = their names). Each is resampled with
    ``obj.copy().align(colour.SpectralShape(380, 780, 5))`` (colour-science's default
    interpolator and extrapolator); the input is not modified. A spectrum that does not
    cover 380–780 nm is extended by repeating its end values (constant extrapolation) and a
    :class:`SpectrumExtendedWarning` says so.

    Returns ``(labels, values)`` with values float64 of shape (K, 81). Raises
    ``ValueError`` for any other input, an empty collection, or duplicate labels.
    """
    import colour

    shape = colour.SpectralShape(WAVELENGTH_MIN, WAVELENGTH_MAX, WAVELENGTH_STEP)
    SD = colour.SpectralDistribution
    MSDS = colour.MultiSpectralDistributions
    short: list[tuple[str, tuple[float, float]]] = []

    def one(sd, what: str) -> np.ndarray:
        if not isinstance(sd, SD):
            raise ValueError(
                f"spectra_from_colour: {what} is {type(sd).__name__}, "
                f"expected colour.SpectralDistribution"
            )
        if (r := _short_range(sd.shape)) is not None:
            short.append((str(sd.name), r))
        return np.asarray(sd.copy().align(shape).values, dtype=np.float64)

    if isinstance(obj, MSDS):
        labels = [str(x) for x in obj.labels]
        if (r := _short_range(obj.shape)) is not None:
            short.extend((label, r) for label in labels)
        values = np.asarray(obj.copy().align(shape).values, dtype=np.float64).T
    elif isinstance(obj, SD):
        labels = [str(obj.name)]
        values = one(obj, "input")[None, :]
    elif isinstance(obj, Mapping):
        labels = [str(k) for k in obj.keys()]
        values = [one(v, f"item {k!r}") for k, v in obj.items()]
        values = np.stack(values) if values else None
    elif isinstance(obj, Sequence) and not isinstance(obj, str | bytes):
        labels = []
        values = []
        for i, sd in enumerate(obj):
            values.append(one(sd, f"item {i}"))
            labels.append(str(sd.name))
        values = np.stack(values) if values else None
    else:
        raise ValueError(
            f"spectra_from_colour: unsupported input {type(obj).__name__}; expected a "
            f"colour.SpectralDistribution, colour.MultiSpectralDistributions, or a dict/list "
            f"of SpectralDistribution"
        )
    if values is None:
        raise ValueError("spectra_from_colour: empty collection, no spectra")
    seen: set[str] = set()
    for label in labels:
        if label in seen:
            raise ValueError(f"spectra_from_colour: duplicate label {label!r}")
        seen.add(label)
    _warn_extension(short, len(labels))
    return labels, np.ascontiguousarray(values)
