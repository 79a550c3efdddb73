"""A run's output directory: checked path, exclusive lock, manifest of the files a run wrote.

- :func:`check_out_path` turns every unusable ``--out`` (empty, an existing file, a path
  under a file, not writable) into one :class:`RunDirError` line before anything is written.
- :class:`RunLock` holds ``fcntl.flock(LOCK_EX | LOCK_NB)`` on ``DIR/.spectral-jax.lock``
  for the whole run, so a second run into the same directory is refused at once. The lock
  dies with its process (the kernel drops it, even after SIGKILL), so a stale lock file
  never blocks: the file only records pid, host and start time for the message.
- :class:`Manifest` (``DIR/.spectral-jax-manifest.json``) lists every file a run writes,
  *before* it is written. ``--force`` deletes only those files, and a run refuses to
  replace a file that exists but is not listed (the user's own ``report.md``, CSV, figure).
- :func:`remove_stale_temps` deletes the ``.NAME.*.tmp`` files an atomic write leaves when
  its process is killed (SIGKILL cannot be caught); it runs under the lock, so no live run
  owns them.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import fcntl
import json
import os
import socket
from pathlib import Path

from ._errors import ConfigError

LOCK_NAME = ".spectral-jax.lock"
MANIFEST_NAME = ".spectral-jax-manifest.json"


class RunDirError(ConfigError):
    """The output directory is unusable, busy, or holds another config's results."""


def check_out_path(out: str | os.PathLike) -> Path:
    """Create ``out`` (with parents) or raise RunDirError naming the path and the reason."""
    text = os.fspath(out)
    if not text.strip():
        raise RunDirError("--out: empty path; name an output directory")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise RunDirError(f"{path}: exists and is not a directory")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise RunDirError(f"{path}: {parent} is a file, not a directory")
            break
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise RunDirError(f"{path}: cannot create the output directory ({_reason(e)})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise RunDirError(f"{path}: output directory is not writable")
    probe = path / f".spectral-jax-probe.{os.getpid()}.tmp"
    try:
        probe.write_bytes(b"")
        probe.unlink(missing_ok=True)  # a starting run's temp sweep may have taken it
    except OSError as e:
        raise RunDirError(f"{path}: output directory is not writable ({_reason(e)})") from None
    return path


def _reason(e: OSError) -> str:
    return e.strerror or errno.errorcode.get(e.errno or 0, str(e))


class RunLock:
    """Exclusive, non-blocking lock on a run directory (a context manager)."""

    def __init__(self, out: Path):
        self.path = Path(out) / LOCK_NAME
        self.fd: int | None = None

    def acquire(self) -> None:
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as e:
                raise RunDirError(f"{self.path}: cannot create lock ({_reason(e)})") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = _read_holder(fd)
                os.close(fd)
                raise RunDirError(
                    f"{self.path.parent}: another run is writing into this directory "
                    f"({holder}); wait for it or choose another --out"
                ) from None
            # the holder may have unlinked the file between our open and flock: retry then
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        info = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "since": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        }
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
        self.fd = fd

    def release(self) -> None:
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)  # while still held: no one can hold the old inode after us
        os.close(self.fd)
        self.fd = None

    def __enter__(self) -> RunLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _read_holder(fd: int) -> str:
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
        return f"pid {info['pid']} on {info['host']} since {info['since']}"
    except (ValueError, KeyError, OSError, TypeError):
        return "lock held"


class Manifest:
    """The set of files (paths relative to the run directory) runs here have written."""

    def __init__(self, out: Path):
        self.out = Path(out)
        self.path = self.out / MANIFEST_NAME
        self.files: set[str] = set()
        if self.path.exists():
            try:
                data = json.loads(self.path.read_text(encoding="utf-8"))
                self.files = {str(f) for f in data["files"]}
            except (OSError, ValueError, KeyError, TypeError):
                raise RunDirError(
                    f"{self.path}: unreadable manifest; move the directory's own files away "
                    "and delete it, or choose another --out"
                ) from None

    def rel(self, path: str | os.PathLike) -> str:
        return Path(path).resolve().relative_to(self.out.resolve()).as_posix()

    def owns(self, path: str | os.PathLike) -> bool:
        return self.rel(path) in self.files

    def claim(self, path: str | os.PathLike) -> None:
        """Record ``path`` before it is written; refuse a foreign file of that name."""
        rel = self.rel(path)
        if rel in self.files or rel in (MANIFEST_NAME, LOCK_NAME):
            return
        if (self.out / rel).exists():
            raise RunDirError(
                f"{self.out / rel}: exists and was not written by spectral-jax (not in "
                f"{MANIFEST_NAME}); move it away or choose another --out"
            )
        self.files.add(rel)
        self.save()

    def save(self) -> None:
        from ._io import atomic_write_json

        atomic_write_json(self.path, {"files": sorted(self.files)})

    def remove_all(self) -> None:
        """Delete every listed file (``--force``); foreign files stay."""
        for rel in sorted(self.files):
            with contextlib.suppress(FileNotFoundError, IsADirectoryError):
                (self.out / rel).unlink()
        for d in sorted({(self.out / r).parent for r in self.files}, reverse=True):
            if d != self.out:
                with contextlib.suppress(OSError):
                    d.rmdir()  # only if now empty
        self.files = set()
        self.save()


def remove_stale_temps(out: Path) -> list[Path]:
    """Delete temp files of atomic writes killed mid-way (``.NAME.XXXX.tmp``), in ``out`` and
    its ``figures/``; call only while holding the :class:`RunLock`."""
    removed = []
    for d in (out, out / "figures"):
        if not d.is_dir():
            continue
        for p in d.glob(".*.tmp"):
            with contextlib.suppress(OSError):
                p.unlink()
                removed.append(p)
    return removed
