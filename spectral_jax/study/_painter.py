"""Figures saved by worker processes while the run goes on.

Laying out and rasterising a PNG (matplotlib's ``tight_layout`` and Agg ``savefig``) is
most of a figure's cost and holds the GIL, so on one core it keeps the others idle. A
:class:`Painter` takes each figure as built (its artists, pickled: cheap) and spawned
worker processes lay it out and save it, so the run writes its CSV, JSON and report meanwhile.

The run directory's bookkeeping stays in the run's process: :func:`~._io.save_png` claims
the path (the manifest's write guard) before the figure goes to the worker, and the run
waits for every figure (:meth:`Painter.wait`, re-raising a worker's error) before it calls
itself finished. A figure that does not pickle, or a worker that died, is saved in-process
instead: the same file either way.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
import signal
import threading
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from ._io import PAINTER, atomic_write_text, atomic_write_with

#: Worker processes: figures are independent, and at the end the run only waits for them
#: (docs/timings.md says what measures the gain).
WORKERS = max(1, min(2, os.cpu_count() or 1))


def _warm() -> None:
    """Worker start-up: import matplotlib while the run is still evaluating. Ctrl-C is the
    run's to handle (the worker would print a traceback of its idle wait), and the worker
    exits when the run's process is gone, even SIGKILLed (else it waits for work forever)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()
    if parent is not None:

        def watch():
            parent.join()  # returns when the parent's process ends
            os._exit(1)

        threading.Thread(target=watch, name="spectral-jax-parent-watch", daemon=True).start()
    import matplotlib.pyplot  # noqa: F401

    from . import _mpl  # noqa: F401


def _noop() -> None:
    """A task that makes the pool spawn its worker (:meth:`Painter.start`)."""


def _remove_temps(path: str) -> None:
    """Temp files of an atomic write of ``path`` that a killed worker left behind."""
    p = Path(path)
    for tmp in p.parent.glob(f".{p.name}.*.tmp"):
        with contextlib.suppress(OSError):
            tmp.unlink()


def save_pickled(blob: bytes, path: str, dpi: int) -> str:
    """Unpickle a figure and save it as PNG atomically (what the worker runs)."""
    import matplotlib.pyplot as plt

    fig = pickle.loads(blob)
    try:
        atomic_write_with(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi))
    finally:
        plt.close(fig)
    return path


def write_text_file(path: str, render, *args) -> str:
    """``atomic_write_text(path, render(*args))`` (what the worker runs for a text file)."""
    atomic_write_text(path, render(*args))
    return path


class Painter:
    """Spawned worker processes (:data:`WORKERS`) that save pickled figures (and write
    other files the run hands over, :meth:`submit_call`)."""

    def __init__(self):
        self._pool = None  # started by the first figure: not while the run compiles
        self._jobs: list[tuple[object, tuple, str, object]] = []  # (fn, args, path, future)

    def start(self) -> None:
        """Start the worker now (it imports matplotlib while the run goes on); idempotent."""
        with contextlib.suppress(Exception):  # no processes here: figures in-process
            pool = self._started()
            for _ in range(WORKERS):  # the pool spawns a worker per task it cannot place
                pool.submit(_noop)

    def _started(self):
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                WORKERS, mp_context=multiprocessing.get_context("spawn"), initializer=_warm
            )
        return self._pool

    def submit(self, fig, path: Path, dpi: int) -> bool:
        """Queue ``fig`` for ``path``; False (nothing queued) when it does not pickle."""
        try:
            blob = pickle.dumps(fig, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:  # an artist holding a closure…: in-process
            return False
        return self.submit_call(save_pickled, (blob, str(path), dpi), path)

    def submit_text(self, path: Path | str, render, *args) -> bool:
        """Queue ``atomic_write_text(path, render(*args))``; False when no worker takes it."""
        return self.submit_call(write_text_file, (str(path), render, *args), path)

    def submit_call(self, fn, args: tuple, path: Path | str) -> bool:
        """Queue ``fn(*args)`` (module-level, picklable arguments), which writes ``path``
        atomically; False (nothing queued) when no worker takes it. :meth:`wait` runs it
        in-process if the worker could not."""
        try:
            future = self._started().submit(fn, *args)
        except Exception:  # no processes here…: in-process
            return False
        self._jobs.append((fn, args, str(path), future))
        return True

    def wait(self) -> None:
        """Block until every queued figure is saved. A worker's OSError (the file could not
        be written) is raised here; a figure the worker could not take (its process died,
        or it could not unpickle the figure) is saved in-process, and a killed worker's temp
        file removed."""
        jobs, self._jobs = self._jobs, []
        for fn, args, path, future in jobs:
            try:
                future.result()
            except OSError:
                raise
            except BrokenProcessPool:
                _remove_temps(path)
                fn(*args)
            except Exception:  # e.g. a class the worker cannot import: the same file here
                fn(*args)

    def close(self, wait: bool = True) -> None:
        """Shut the workers down; ``wait=False`` (an interrupted run): kill them at once,
        so none is left starting (a spawned worker that outlives its parent's queues prints
        a traceback)."""
        if self._pool is None:
            return
        if wait:
            self._pool.shutdown(wait=True, cancel_futures=True)
            return
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        for p in procs:
            with contextlib.suppress(Exception):
                p.kill()
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(0.5)
        with contextlib.suppress(Exception):
            self._pool.shutdown(wait=False, cancel_futures=True)


def wait_for_figures() -> None:
    """Block until the current painter (if any) has saved every figure queued so far."""
    painter = PAINTER.get()
    if painter is not None:
        painter.wait()


@contextlib.contextmanager
def painting(enabled: bool = True) -> Iterator[Painter | None]:
    """Within the block :func:`~._io.save_png` hands figures to a worker process (when
    ``enabled``; started by the first figure; in-process where none starts). Call
    :meth:`Painter.wait` before relying on the files; on an exception the queued figures
    are dropped with the worker."""
    from ._outdir import emergency_cleanup

    painter = Painter() if enabled else None
    token = PAINTER.set(painter)
    failed = True
    try:
        with emergency_cleanup(lambda: painter is not None and painter.close(wait=False)):
            yield painter
        failed = False
    finally:
        PAINTER.reset(token)
        if painter is not None:  # interrupted: do not wait for workers still starting
            painter.close(wait=not failed)
