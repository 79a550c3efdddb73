"""Figures saved by the painter's worker process (study._painter): same file, errors raised."""

import threading

import matplotlib

matplotlib.use("Agg", force=True)
import matplotlib.pyplot as plt
import numpy as np
import pytest

from spectral_jax.study._io import save_png
from spectral_jax.study._painter import PAINTER, painting


def _figure(title: str):
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot(np.arange(5), np.arange(5) ** 2, marker="o")
    ax.set_title(title)
    fig.set_layout_engine("tight")
    return fig


def _png_shape(path):
    return plt.imread(path).shape


def test_worker_saves_the_same_figure_and_errors_reach_the_run(tmp_path):
    save_png(_figure("a"), tmp_path / "inline.png")
    with painting(True) as painter:
        assert PAINTER.get() is painter
        save_png(_figure("a"), tmp_path / "worker.png")
        painter.wait()
        assert _png_shape(tmp_path / "worker.png") == _png_shape(tmp_path / "inline.png")
        assert np.array_equal(
            plt.imread(tmp_path / "worker.png"), plt.imread(tmp_path / "inline.png")
        )
        blocker = tmp_path / "not_a_dir"
        blocker.write_text("x")
        save_png(_figure("b"), blocker / "fig.png")  # its folder cannot be made: in the worker
        with pytest.raises(OSError):
            painter.wait()
    assert PAINTER.get() is None
    assert not list(tmp_path.glob("**/*.tmp"))


def test_a_figure_that_does_not_pickle_is_saved_in_process(tmp_path):
    fig = _figure("lock")
    fig.lock_attr = threading.Lock()  # unpicklable
    with painting(True) as painter:
        save_png(fig, tmp_path / "inline.png")
        assert (tmp_path / "inline.png").exists()  # before any wait: saved here
        assert painter._pool is None  # nothing went to a worker, none was started
