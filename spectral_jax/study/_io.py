"""Durable file output: atomic replacement of final files and fsync'd JSON-lines appends.

A final file is written to a temporary file in the same directory, flushed, fsync'd, and
moved over the target with :func:`os.replace` — a reader sees the old file or the new one,
never half of one. Partial results are appended one JSON line per scenario (a sweep's
appends fsync'd at least once a second and at the end of each group), so an interruption
loses at most the batch in flight; a torn last line is skipped on read.
"""

from __future__ import annotations

import contextlib
import contextvars
import csv
import hashlib
import io
import json
import os
import re
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import orjson

#: The painter (:class:`~._painter.Painter`) that :func:`save_png` and :func:`write_csv`
#: hand their work to (None: write in-process); set by :func:`~._painter.painting`.
PAINTER: contextvars.ContextVar[Any] = contextvars.ContextVar("spectral_jax_painter", default=None)


#: Called with every path about to be written (set by the runner to its manifest's
#: ``claim``, which refuses to replace a file the run directory's manifest does not list).
WRITE_GUARD: contextvars.ContextVar[Callable[[Path], None] | None] = contextvars.ContextVar(
    "spectral_jax_write_guard", default=None
)


#: Called with every path just written in full (set by the runner to its manifest's
#: ``written``, which records the file's sha256 so ``--force`` never deletes a changed file).
WRITE_DONE: contextvars.ContextVar[Callable[[Path], None] | None] = contextvars.ContextVar(
    "spectral_jax_write_done", default=None
)


def _guard(path: Path) -> None:
    guard = WRITE_GUARD.get()
    if guard is not None:
        guard(path)


def _written(path: Path) -> None:
    done = WRITE_DONE.get()
    if done is not None:
        done(path)


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO]:
    """Open a temp file beside ``path``; on success fsync it and ``os.replace`` it there.

    The temp file is removed on every exit path Python sees (exceptions, KeyboardInterrupt,
    SIGTERM turned into one by the CLI); a SIGKILL leftover is removed by the next run."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _guard(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        encoding = None if "b" in mode else "utf-8"
        newline = None if "b" in mode else ""
        with os.fdopen(fd, mode, encoding=encoding, newline=newline) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; final files get the usual mode
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    _written(path)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_open(path) as fh:
        fh.write(text)


def atomic_write_with(path: str | Path, write: Callable[[IO[bytes]], None]) -> None:
    """Atomically write binary content produced by ``write(fh)`` (e.g. ``savefig``)."""
    with atomic_open(path, "wb") as fh:
        write(fh)


def save_png(fig, path: str | Path, dpi: int = 110) -> Path:
    """Write a matplotlib figure as PNG atomically and close it. Inside
    :func:`~._painter.painting` the path is claimed here and the figure laid out and saved
    by the painter's worker process (wait for it before relying on the file)."""
    import matplotlib.pyplot as plt

    painter = PAINTER.get()
    if painter is not None:
        _guard(Path(path))
        if painter.submit(fig, Path(path), dpi):
            plt.close(fig)
            return Path(path)
    atomic_write_with(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi))
    plt.close(fig)
    return Path(path)


def write_csv(path: str | Path, rows: list, columns: Sequence[str]) -> Path:
    """:func:`csv_text` written atomically to ``path``; inside :func:`~._painter.painting`
    the path is claimed here and the text formatted and written by a worker process (a
    sweep's many rows take a while to format, time the run spends on its JSON and report
    meanwhile)."""
    painter = PAINTER.get()
    if painter is not None:
        _guard(Path(path))
        if painter.submit_text(path, csv_text, rows, columns):
            return Path(path)
    atomic_write_text(path, csv_text(rows, columns))
    return Path(path)


def safe_file_stem(text: str, max_len: int = 60) -> str:
    """A file-name-safe stem for a label: ``[A-Za-z0-9_.-]`` kept, the rest ``_``; when that
    changes the text or it is longer than ``max_len``, a hash of the label is appended (so two
    labels never share a file), and the whole stays under ``max_len + 9`` characters."""
    slug = re.sub(r"[^A-Za-z0-9_.+-]+", "_", text).strip("._") or "label"
    if slug == text and len(slug) <= max_len:
        return slug
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:8]
    return f"{slug[:max_len]}-{digest}"


# One encoder each, built once: ``json.dumps`` with options builds a new one per call,
# a third of the cost of a 10⁵-row sweep's rows.
_COMPACT_JSON = json.JSONEncoder(separators=(",", ":"))
_LINE_JSON = json.JSONEncoder(separators=(",", ":"), ensure_ascii=False, default=str)


def _finite(obj: Any) -> bool:
    """No NaN or infinity anywhere in ``obj`` (dicts, lists and tuples of JSON values; a
    numpy float or array counts as not finite: the standard encoder takes it, as before)."""
    if isinstance(obj, float):
        return obj - obj == 0
    if type(obj).__module__ == "numpy":  # (numpy not imported here: config checks are fast)
        return type(obj).__name__.startswith(("int", "uint", "bool"))
    if isinstance(obj, dict):
        return all(map(_finite, obj.values()))
    if isinstance(obj, list | tuple):
        if all(type(x) is float for x in obj):  # a ΔE list: one sum in C (NaN if any is
            total = sum(obj)  # not finite; an overflow to inf only costs the slow encoder)
            return total - total == 0
        return all(map(_finite, obj))
    return True


def _orjson_default(v: Any) -> Any:
    """orjson's hook for what it does not write itself: numpy integers and booleans as
    numbers (as orjson's numpy option would), other numpy values refused (the record goes
    through the standard encoder, as before), anything else as ``str``."""
    if type(v).__module__ == "numpy":
        if type(v).__name__.startswith(("int", "uint", "bool")):
            return v.item()
        raise TypeError(type(v).__name__)
    return str(v)


def json_lines(
    records: Sequence[Mapping[str, Any]], sep: bytes = b"\n", finite: bool = False
) -> bytes:
    """Each record as one compact JSON text, joined by ``sep`` (UTF-8).

    orjson (much faster than the standard library on a sweep's many rows), except for a record
    that it refuses (a numpy float or array, an integer beyond 64 bits) or that holds a NaN
    or an infinity, which orjson writes as ``null``: that record takes the standard
    encoder's ``NaN``/``Infinity``, which every reader here parses back. Only a record whose
    orjson text holds ``null`` is scanned for such values; ``finite=True``: the caller has
    checked that none is (numpy over its columns), and no record is scanned."""
    dumps, opts, error = orjson.dumps, orjson.OPT_NON_STR_KEYS, orjson.JSONEncodeError

    def line(r: Mapping[str, Any]) -> bytes:
        try:
            text = dumps(r, default=_orjson_default, option=opts)
        except error:
            return _LINE_JSON.encode(dict(r)).encode("utf-8")
        if not finite and b"null" in text and not _finite(r):
            return _LINE_JSON.encode(dict(r)).encode("utf-8")
        return text

    return sep.join(map(line, records))


def atomic_write_json(path: str | Path, obj: Any) -> None:
    """Indented JSON (small files: run.json, caches)."""
    atomic_write_text(path, json.dumps(obj, indent=2, ensure_ascii=False, default=str) + "\n")


def atomic_write_rows_json(path: str | Path, head: Mapping[str, Any], rows: list) -> None:
    """``{**head, "rows": [...]}`` with one compact row per line (sweeps have 10⁵ rows)."""
    start = json.dumps(dict(head), indent=2, ensure_ascii=False, default=str)[:-2]
    body = json_lines(rows, b",\n")
    with atomic_open(path, "wb") as fh:
        fh.write(start.encode("utf-8") + b',\n  "rows": [\n')
        fh.write(body)
        fh.write(b"\n  ]\n}\n")


def csv_text(rows: Iterable[Mapping[str, Any]], columns: Sequence[str]) -> str:
    """CSV with exactly ``columns``; floats written with ``repr`` so they round-trip."""
    rows = list(rows)
    cells = []
    for c in columns:  # column by column: one converter mapped over a column of one type
        values = [row.get(c) for row in rows]
        kinds = set(map(type, values))
        fast = _CELL.get(kinds.pop()) if len(kinds) == 1 else None
        cells.append(list(map(fast or _cell, values)))
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    writer.writerows(zip(*cells, strict=True))
    return buf.getvalue()


def _cell(v: Any) -> str:
    fast = _CELL.get(type(v))
    if fast is not None:  # the common exact types, without the isinstance chain below
        return fast(v)
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, Mapping | list):
        return _COMPACT_JSON.encode(v)
    return str(v)


_CELL: dict[type, Callable[[Any], str]] = {
    float: float.__repr__,
    str: str,
    int: int.__repr__,
    bool: lambda v: "true" if v else "false",
    type(None): lambda v: "",
}


def append_jsonl(
    path: str | Path,
    records: Iterable[Mapping[str, Any]],
    finite: bool = False,
    sync: bool = True,
) -> None:
    """Append records as JSON lines and (``sync``) fsync, so they survive an operating-system
    crash right after; a killed process loses nothing written either way (``finite``: see
    :func:`json_lines`)."""
    records = list(records)
    text = json_lines(records, finite=finite) + b"\n" if records else b""
    _guard(Path(path))
    with open(path, "ab") as fh:
        fh.write(text)
        fh.flush()
        if sync:
            os.fsync(fh.fileno())


def fsync_file(path: str | Path) -> None:
    """fsync an existing file (appends made with ``sync=False``)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def read_jsonl(path: str | Path) -> list[dict]:
    """All complete JSON lines of ``path`` ([] if absent); a torn or bad line is skipped."""
    path = Path(path)
    if not path.exists():
        return []
    out = []
    with open(path, "rb") as fh:  # bytes: a torn line may end inside a UTF-8 character
        for line in fh:
            if not line.endswith(b"\n"):
                break  # torn last line of an interrupted append
            try:
                out.append(json.loads(line))
            except (json.JSONDecodeError, UnicodeDecodeError):
                continue
    return out


def repair_jsonl(path: str | Path) -> None:
    """Cut a torn last line (no newline) so the next append starts on a fresh line."""
    path = Path(path)
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as fh:
            fh.truncate(data.rfind(b"\n") + 1)
            fh.flush()
            os.fsync(fh.fileno())
