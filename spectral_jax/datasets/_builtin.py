"""Built-in spectral data, all taken from colour-science and aligned to the dense grid.

SPEC §1: built-in datasets are aligned with ``SpectralDistribution.align`` defaults onto
380–780 nm at 5 nm. The aligned arrays ship as a snapshot, ``builtin.npz`` next to this
file, written by ``make data-snapshot`` (:func:`write_snapshot`) from the installed
colour-science (its version is stored in the file): importing colour-science and aligning
the 342 spectra would be a noticeable part of every run's start, and config validation needs the
illuminant names before anything else loads. ``tests/test_datasets_builtin.py`` checks the
snapshot against colour-science itself. Results are cached per name (the arrays are
read-only).
"""

from __future__ import annotations

import difflib
import functools
import os
import warnings
from pathlib import Path

import numpy as np

from .._grid import WAVELENGTHS
from ._csv import read_spectra_csv

CMFS_NAME = "CIE 1931 2 Degree Standard Observer"

#: Order of the sets inside ``builtin`` (342 spectra).
BUILTIN_SETS = ("ohta24", "tcs1995", "cqs90", "cie2017", "aces190")
REFLECTANCE_SETS = (*BUILTIN_SETS, "builtin")
#: The shipped snapshot of the colour-science data (see the module docstring).
SNAPSHOT = Path(__file__).with_name("builtin.npz")


def _shape():
    import colour

    return colour.SpectralShape(WAVELENGTHS[0], WAVELENGTHS[-1], WAVELENGTHS[1] - WAVELENGTHS[0])


def _align(sd) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return np.asarray(sd.copy().align(_shape()).values, dtype=np.float64)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def _load_set(name: str) -> tuple[list[str], np.ndarray]:
    import colour

    if name == "ohta24":
        sds = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
        return list(sds), np.stack([_align(sd) for sd in sds.values()])
    if name == "tcs1995":
        from colour.quality.datasets import SDS_TCS

        sds = SDS_TCS["CIE 1995"]
        return list(sds), np.stack([_align(sd) for sd in sds.values()])
    if name == "cqs90":
        from colour.quality.datasets import SDS_VS

        sds = SDS_VS["NIST CQS 9.0"]
        return list(sds), np.stack([_align(sd) for sd in sds.values()])
    if name == "cie2017":
        from colour.quality.cfi2017 import load_TCS_CIE2017

        msds = load_TCS_CIE2017(_shape())
        return [f"TCS{i}" for i in range(len(msds.labels))], _align(msds).T
    if name == "aces190":
        from colour.characterisation import read_training_data_rawtoaces_v1

        msds = read_training_data_rawtoaces_v1()
        return list(msds.labels), _align(msds).T
    raise KeyError(name)


@functools.cache
def _snapshot() -> dict[str, np.ndarray]:
    with np.load(SNAPSHOT, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


@functools.cache
def _reflectances(name: str) -> tuple[tuple[str, ...], np.ndarray]:
    names = BUILTIN_SETS if name == "builtin" else (name,)
    snap = _snapshot()
    labels, arrays = [], []
    for set_name in names:
        labels += [f"{set_name}:{x}" for x in snap[f"labels:{set_name}"].tolist()]
        arrays.append(snap[f"reflectances:{set_name}"])
    return tuple(labels), _readonly(np.concatenate(arrays))


@functools.lru_cache(maxsize=8)
def _read_csv_cached(path: str, key: tuple) -> tuple[tuple[str, ...], np.ndarray]:
    """A CSV parsed once per ``key`` = (absolute path, modification time, size): config
    validation and the run that follows read the same file. Errors name ``path`` as given."""
    labels, arr = read_spectra_csv(path)
    return tuple(labels), _readonly(arr)


def is_csv_path(name: object) -> bool:
    """True for a ``.csv`` or ``.csv.gz`` file name (any letter case)."""
    return isinstance(name, str) and name.lower().endswith((".csv", ".csv.gz"))


def reflectances(name: str = "builtin") -> tuple[list[str], np.ndarray]:
    """Labels and reflectances (K, 81) of a built-in set or a CSV file.

    ``name`` is one of :data:`REFLECTANCE_SETS` or a path to a CSV / CSV.GZ file (see
    :func:`read_spectra_csv`). Labels are ``"<set>:<name>"`` for built-in sets.
    """
    name = str(name)
    if name in REFLECTANCE_SETS:
        labels, arr = _reflectances(name)
        return list(labels), arr
    if is_csv_path(name):
        try:
            st = os.stat(name)
        except OSError:
            return read_spectra_csv(name)  # raises its one-line error naming the file
        key = (os.path.abspath(name), st.st_mtime_ns, st.st_size)
        labels, arr = _read_csv_cached(name, key)
        return list(labels), arr.copy()
    raise ValueError(
        f"unknown reflectance set {name!r}; valid names: {', '.join(REFLECTANCE_SETS)}, "
        "or a path to a .csv/.csv.gz file"
    )


@functools.cache
def _illuminant_table() -> dict[str, int]:
    return {n: i for i, n in enumerate(_snapshot()["illuminant_names"].tolist())}


def illuminant_names() -> list[str]:
    """Every illuminant colour-science ships in ``colour.SDS_ILLUMINANTS`` (names without
    surrounding spaces), sorted."""
    return sorted(_illuminant_table())


def illuminant(name: str) -> np.ndarray:
    """Relative spectral power (81,) of a colour-science illuminant, e.g. ``"A"``, ``"FL11"``
    (also in any letter case or slug form, as colour-science's own mapping accepts them:
    ``"fl11"`` is FL11, ``"iso-7589-photographic-daylight"`` is ISO 7589 Photographic
    Daylight)."""
    table = _illuminant_table()
    if name not in table:
        alias = _illuminant_aliases().get(_canonical(name)) if isinstance(name, str) else None
        if alias is not None:
            return _illuminant(alias)

        close = difflib.get_close_matches(str(name), illuminant_names(), n=3)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        raise ValueError(
            f"unknown illuminant {name!r}{hint}; valid names: {', '.join(illuminant_names())}"
        )
    return _illuminant(name)


def _canonical(name: str) -> str:
    """A name without letter case, spaces and punctuation (``"fl3-1"`` → ``"fl31"``)."""
    return "".join(ch for ch in name.casefold() if ch.isalnum())


@functools.cache
def _illuminant_aliases() -> dict[str, str]:
    """Canonical form → name, for the forms only one name has (colour-science's mapping
    accepted lower-case and slug forms, e.g. ``"iso-7589-photographic-daylight"``)."""
    forms: dict[str, list[str]] = {}
    for n in _illuminant_table():
        forms.setdefault(_canonical(n), []).append(n)
    return {k: v[0] for k, v in forms.items() if len(v) == 1}


@functools.cache
def _illuminant(name: str) -> np.ndarray:
    return _readonly(_snapshot()["illuminants"][_illuminant_table()[name]])


@functools.cache
def cmfs() -> np.ndarray:
    """CIE 1931 2° colour-matching functions x̄, ȳ, z̄ on the dense grid, shape (81, 3)."""
    return _readonly(_snapshot()["cmfs"])


def wavelengths() -> np.ndarray:
    """The dense grid (81,) in nm."""
    return WAVELENGTHS.copy()


def snapshot_from_colour() -> dict[str, np.ndarray]:
    """The snapshot's arrays computed now from the installed colour-science."""
    import colour

    out: dict[str, np.ndarray] = {"colour_version": np.asarray(colour.__version__)}
    for set_name in BUILTIN_SETS:
        labels, values = _load_set(set_name)
        out[f"labels:{set_name}"] = np.asarray(labels, dtype=str)
        out[f"reflectances:{set_name}"] = np.ascontiguousarray(values, dtype=np.float64)
    names = sorted(k for k in colour.SDS_ILLUMINANTS.keys() if k == k.strip())
    out["illuminant_names"] = np.asarray(names, dtype=str)
    out["illuminants"] = np.stack([_align(colour.SDS_ILLUMINANTS[n]) for n in names])
    out["cmfs"] = _align(colour.MSDS_CMFS[CMFS_NAME])
    return out


def write_snapshot(path: str | Path = SNAPSHOT) -> Path:
    """Write :func:`snapshot_from_colour` to ``path`` (atomically: a temp file, renamed)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, **snapshot_from_colour())
    os.replace(tmp, path)
    return path
