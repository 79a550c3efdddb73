"""A run's output directory: checked path, exclusive lock, manifest of the files a run wrote.

- :func:`check_out_path` turns every unusable ``--out`` (empty, an existing file, a path
  under a file, not writable) into one :class:`RunDirError` line before anything is written.
- :class:`RunLock` holds ``fcntl.flock(LOCK_EX | LOCK_NB)`` on ``DIR/.spectral-jax.lock``
  for the whole run, so a second run into the same directory is refused at once. The lock
  dies with its process (the kernel drops it, even after SIGKILL), so a stale lock file
  never blocks: the file only records pid, host and start time for the message.
- :class:`Manifest` (``DIR/.spectral-jax-manifest.json``) lists every file a run writes,
  *before* it is written, and its sha256 once written. ``--force`` deletes only those
  files, each checked first (relative, inside ``DIR``, no symbolic link on the way, a
  regular file, not in a nested run's directory, unchanged since written; one failing entry
  refuses the whole deletion), and a run refuses to replace a file that exists but is not
  listed (the user's own ``report.md``, CSV, figure). Nothing is listed that the run did
  not write itself: files appearing meanwhile stay the user's.
- :func:`remove_stale_temps` deletes the ``.NAME.*.tmp`` files an atomic write leaves when
  its process is killed (SIGKILL cannot be caught); it runs under the lock, so no live run
  owns them.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import fcntl
import hashlib
import json
import os
import socket
import stat
from collections.abc import Iterator
from pathlib import Path

from ._errors import ConfigError

LOCK_NAME = ".spectral-jax.lock"
#: Cleanups an emergency exit runs (:func:`run_emergency_cleanups`): the CLI's signal
#: watchdog calls them when the main thread, stuck in native code (a compile, one long XLA
#: call, a render), has not ended within the grace period after SIGINT/SIGTERM.
_EMERGENCY: list = []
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
    """The files (paths relative to the run directory, each with the sha256 of the content
    this tool wrote) runs here have written.

    Version 2 of the file is ``{"version": 2, "files": {REL: SHA256 | null}}``; a null hash
    is a file claimed but not yet (or never) hashed, e.g. after a SIGKILL. The version 1
    format (a plain list of paths) is read with every hash null. Every path is checked before
    it is claimed and before ``--force`` deletes it (:meth:`check_entry`): relative, no
    ``..``, no symbolic link on the way, a regular file, not inside a nested directory that
    holds another run's manifest, and (when hashed) unchanged since it was written.
    """

    def __init__(self, out: Path):
        self.out = Path(out)
        self.root = Path(os.path.abspath(self.out))
        self.path = self.out / MANIFEST_NAME
        self.files: dict[str, str | None] = {}
        #: the tool's own resume state, appended to and repaired in place (a torn line
        #: cut): checked as paths, not by content (each record carries its config hash)
        self.state_files: set[str] = set()
        self._this_run: set[str] = set()  # claimed by this process: written, so not checked
        if os.path.lexists(self.path):
            try:
                if not stat.S_ISREG(os.lstat(self.path).st_mode):
                    raise ValueError("not a regular file")
                data = json.loads(self.path.read_text(encoding="utf-8"))
                files = data["files"]
                if isinstance(files, list):  # version 1: a list of paths, no hashes
                    files = dict.fromkeys(files)
                if not isinstance(files, dict):
                    raise TypeError
                for rel, digest in files.items():
                    if not isinstance(rel, str) or not (digest is None or isinstance(digest, str)):
                        raise TypeError
                self.files = dict(files)
            except (OSError, ValueError, KeyError, TypeError, AttributeError):
                raise RunDirError(
                    f"{self.path}: unreadable manifest; move the directory's own files away "
                    "and delete it, or choose another --out"
                ) from None

    # -- paths -----------------------------------------------------------------------------

    def rel(self, path: str | os.PathLike) -> str:
        """``path`` relative to the run directory (lexically: no symbolic link is resolved);
        RunDirError if it lies outside."""
        full = os.path.abspath(os.fspath(path))
        rel = os.path.relpath(full, self.root)
        if rel == "." or rel == ".." or rel.startswith(".." + os.sep) or os.path.isabs(rel):
            raise RunDirError(f"{full}: outside the output directory {self.root}")
        return Path(rel).as_posix()

    def owns(self, path: str | os.PathLike) -> bool:
        return self.rel(path) in self.files

    def _walk(self, rel: str, what: str) -> Path:
        """Check a relative entry lexically and along its directories; return its path."""
        bad = (
            not rel
            or "\x00" in rel
            or rel.startswith("/")
            or os.path.isabs(rel)
            or any(part in ("", ".", "..") for part in rel.split("/"))
            or rel in (MANIFEST_NAME, LOCK_NAME)
        )
        if bad:
            raise RunDirError(
                f"{self.path}: {what} {rel!r} is not a plain relative path inside "
                f"{self.root}; nothing deleted — fix or delete the manifest"
            )
        parts = rel.split("/")
        d = self.root
        for part in parts[:-1]:
            d = d / part
            try:
                st = os.lstat(d)
            except FileNotFoundError:
                return self.root.joinpath(*parts)  # nothing below exists
            except OSError as e:
                raise RunDirError(f"{d}: cannot inspect ({_reason(e)})") from None
            if stat.S_ISLNK(st.st_mode):
                raise RunDirError(
                    f"{d}: is a symbolic link; spectral-jax writes and deletes only regular "
                    f"files inside {self.root} ({what} {rel!r})"
                )
            if not stat.S_ISDIR(st.st_mode):
                raise RunDirError(f"{d}: is not a directory ({what} {rel!r})")
            if os.path.lexists(d / MANIFEST_NAME) or os.path.lexists(d / LOCK_NAME):
                raise RunDirError(
                    f"{d}: is another run's output directory (it has its own "
                    f"{MANIFEST_NAME}); {what} {rel!r} is not this directory's"
                )
        return self.root.joinpath(*parts)

    def check_entry(self, rel: str, what: str = "manifest entry") -> Path | None:
        """The path of a listed file that may be replaced or deleted, None if it is gone;
        RunDirError (one line) if it is not a regular file inside the directory or its
        content changed since this tool wrote it."""
        p = self._walk(rel, what)
        try:
            st = os.lstat(p)
        except FileNotFoundError:
            return None
        except OSError as e:
            raise RunDirError(f"{p}: cannot inspect ({_reason(e)})") from None
        if not stat.S_ISREG(st.st_mode):
            kind = "a symbolic link" if stat.S_ISLNK(st.st_mode) else "not a regular file"
            raise RunDirError(
                f"{p}: is {kind}; spectral-jax writes and deletes only regular files "
                "it wrote; move it away"
            )
        real = os.path.realpath(p)
        if os.path.commonpath([real, os.path.realpath(self.root)]) != os.path.realpath(self.root):
            raise RunDirError(f"{p}: resolves outside {self.root}; nothing deleted")
        digest = None if rel in self.state_files else self.files.get(rel)
        if digest is not None and file_sha256(p) != digest and _unmarked_sha256(p) != digest:
            raise RunDirError(
                f"{p}: changed since spectral-jax wrote it (sha256 differs from "
                f"{MANIFEST_NAME}); move it away or choose another --out"
            )
        return p

    # -- writing ---------------------------------------------------------------------------

    def claim(self, path: str | os.PathLike) -> None:
        """Record ``path`` before it is written; refuse a foreign file of that name, one
        changed since this tool wrote it, a symbolic link, or a nested run's file."""
        rel = self.rel(path)
        if rel in self._this_run or rel in (MANIFEST_NAME, LOCK_NAME):
            return
        p = self._walk(rel, "output")
        if os.path.lexists(p):
            if rel not in self.files:
                raise RunDirError(
                    f"{p}: exists and was not written by spectral-jax (not in "
                    f"{MANIFEST_NAME}); move it away or choose another --out"
                )
            self.check_entry(rel, "output")
        self.files[rel] = None  # hashed once written (:meth:`written`, :meth:`finish`)
        self._this_run.add(rel)
        self.save()

    def written(self, path: str | os.PathLike) -> None:
        """Record the content hash of a file this run just wrote in full."""
        rel = self.rel(path)
        if rel not in self._this_run:
            return
        with contextlib.suppress(OSError):
            self.files[rel] = file_sha256(self.root / rel)
            self.save()

    def finish(self, state: bool = True) -> None:
        """Hash this run's files not hashed yet (appended files, a worker's writes).
        ``state=False`` (a signal's emergency exit, which must end within 2 s): the resume
        state files stay unhashed (null: checked as paths only, as they always are; the
        resumed run hashes them) — a thesis-sized ``results.partial.jsonl`` is tens of MB."""
        changed = False
        for rel in sorted(self._this_run):
            if self.files.get(rel) is not None or (not state and rel in self.state_files):
                continue
            p = self.root / rel
            with contextlib.suppress(OSError):
                if stat.S_ISREG(os.lstat(p).st_mode):
                    self.files[rel] = file_sha256(p)
                    changed = True
        if changed:
            with contextlib.suppress(OSError):
                self.save()

    def adopt(self, path: str | os.PathLike) -> None:
        """List an existing regular file as this tool's (a pre-manifest run's outputs)."""
        rel = self.rel(path)
        try:
            p = self._walk(rel, "output")
            if stat.S_ISREG(os.lstat(p).st_mode):
                self.files[rel] = file_sha256(p)
        except (RunDirError, OSError):
            pass

    def save(self) -> None:
        from ._io import atomic_write_json

        atomic_write_json(self.path, {"version": 2, "files": dict(sorted(self.files.items()))})

    def remove_all(self) -> None:
        """Delete every listed file (``--force``); foreign files stay. Every entry is
        checked first (:meth:`check_entry`): one that fails is a RunDirError and nothing is
        deleted."""
        doomed = [(rel, self.check_entry(rel)) for rel in sorted(self.files)]
        for _, p in doomed:
            if p is not None:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(p)
        dirs = {
            self.root.joinpath(*rel.split("/")[:k])
            for rel, _ in doomed
            for k in range(1, rel.count("/") + 1)
        }
        for d in sorted(dirs, key=lambda d: len(d.parts), reverse=True):
            with contextlib.suppress(OSError):
                if stat.S_ISDIR(os.lstat(d).st_mode):
                    d.rmdir()  # only if now empty
        self.files = {}
        self.save()


#: run.json's running state and the same bytes marked failed (a space pads it): a full disk
#: has no room for a new copy of run.json, nor for the manifest that would record its hash.
_RUNNING, _FAILED = b'"state": "running"', b'"state": "failed" '


def mark_failed_in_place(path: Path) -> None:
    """Best effort on a full disk: run.json's ``"state": "running"`` rewritten as
    ``"failed"`` where those bytes are (no new block is needed). The manifest accepts the
    file so marked (:meth:`Manifest.check_entry`): its hash is the unmarked one's."""
    with contextlib.suppress(OSError), open(path, "r+b") as fh:
        at = fh.read().find(_RUNNING)
        if at >= 0:
            fh.seek(at)
            fh.write(_FAILED)
            fh.flush()
            os.fsync(fh.fileno())


def _unmarked_sha256(path: Path) -> str | None:
    """sha256 of run.json as it was before :func:`mark_failed_in_place` (None: not marked)."""
    if path.name != "run.json":
        return None
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if _FAILED not in data:
        return None
    return hashlib.sha256(data.replace(_FAILED, _RUNNING, 1)).hexdigest()


def file_sha256(path: str | os.PathLike) -> str:
    """Hex sha256 of a file's content (read without following a final symbolic link)."""
    h = hashlib.sha256()
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    try:
        with os.fdopen(fd, "rb") as fh:
            fd = -1
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    finally:
        if fd != -1:
            os.close(fd)
    return h.hexdigest()


@contextlib.contextmanager
def owned_directory(out: str | os.PathLike, force: bool = False, fixed: tuple[str, ...] = ()):
    """Check ``out``, lock it, read its manifest, refuse foreign files at the ``fixed``
    names, with ``force`` delete this tool's earlier files there, and route every write of
    :mod:`._io` through the manifest (claimed before, hashed after) until the block ends.
    Yields the :class:`Manifest`."""
    from ._io import WRITE_DONE, WRITE_GUARD

    path = check_out_path(out)
    with RunLock(path) as lock:
        remove_stale_temps(path)
        manifest = Manifest(path)
        for name in fixed:
            if os.path.lexists(path / name) and not manifest.owns(path / name):
                raise RunDirError(
                    f"{path / name}: exists and was not written by spectral-jax (not in "
                    f"{MANIFEST_NAME}); move it away or choose another --out"
                )
        if force:
            manifest.remove_all()
        tokens = WRITE_GUARD.set(manifest.claim), WRITE_DONE.set(manifest.written)

        def emergency() -> None:
            manifest.finish(state=False)
            lock.release()

        try:
            with emergency_cleanup(emergency):
                yield manifest
        finally:
            WRITE_DONE.reset(tokens[1])
            WRITE_GUARD.reset(tokens[0])
            manifest.finish()


@contextlib.contextmanager
def emergency_cleanup(fn) -> Iterator[None]:
    """Register ``fn`` (no arguments) for :func:`run_emergency_cleanups` inside the block."""
    _EMERGENCY.append(fn)
    try:
        yield
    finally:
        with contextlib.suppress(ValueError):
            _EMERGENCY.remove(fn)


def run_emergency_cleanups() -> None:
    """Run the registered cleanups, innermost first (from any thread; errors ignored):
    run.json marked interrupted, manifest hashes saved, locks released."""
    for fn in reversed(list(_EMERGENCY)):
        with contextlib.suppress(BaseException):
            fn()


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
