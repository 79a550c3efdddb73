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


@pytest.mark.slow  # a whole optimise run with its figure worker: compile-heavy
def test_optimise_cache_is_written_after_its_figures_are_on_disk(tmp_path, monkeypatch):
    """A resumed run skips a cached optimise section: its heat maps, saved by the worker,
    must exist before optimise.partial.json says the section is done."""
    from pathlib import Path

    from spectral_jax.study import runner

    config = {
        "name": "painter",
        "reflectances": "builtin",
        "illuminants": {"F": ["FL2"]},
        "scenarios": [{"name": "u", "method": "PS", "samples": 8}],
        "optimise": {
            "samples": 8,
            "filters": {"mitchell": {"tune": ["radius", "b", "c"]}},
            "solvers": ["optimistix-bfgs", "grid"],
            "starts": 2,
            "max_steps": 5,
            "grid": {"extent": [3, 5, 2], "b": [-1, 1, 1], "c": [0, 1, 1]},
            "heatmap": {"resolution": 5},
        },
    }
    cfg, _ = runner._load(config, ".", None)
    ctx = {"config": cfg, "hash": "h", "out": tmp_path, "data": runner._Data(cfg)}
    written, real = [], runner.atomic_write_json

    def spy(path, obj):
        if Path(path).name == runner.OPTIMISE_PARTIAL:
            written.append([Path(f).exists() for f in obj["figures"]])
        return real(path, obj)

    monkeypatch.setattr(runner, "atomic_write_json", spy)
    with painting(True) as painter:
        runner._run_optimise(ctx, progress=False)
        assert painter._pool is not None  # the heat map went to the worker
    assert written == [[True]]


def test_worker_writes_the_same_csv_and_a_killed_worker_leaves_it_to_the_run(tmp_path):
    """study._io.write_csv inside painting(): the worker's file equals the in-process one
    (NaN, None, dicts, non-ASCII included); if the worker's process dies, wait() writes it
    here instead and leaves no temp file."""
    import os
    import signal

    from spectral_jax.study._io import csv_text, write_csv

    rows = [
        {"name": "ΔE/1", "mean": 0.1 + 0.2, "params": {"b": -1.0}, "x": None},
        {"name": "a,b", "mean": float("nan"), "params": {}, "x": True},
    ]
    columns = ["name", "mean", "params", "x"]
    with painting(True) as painter:
        write_csv(tmp_path / "w.csv", rows, columns)
        painter.wait()
        assert (tmp_path / "w.csv").read_text(encoding="utf-8") == csv_text(rows, columns)
        for pid in list(painter._pool._processes):  # every worker gone: the pool breaks
            os.kill(pid, signal.SIGKILL)
        write_csv(tmp_path / "k.csv", rows, columns)
        painter.wait()
        assert (tmp_path / "k.csv").read_text(encoding="utf-8") == csv_text(rows, columns)
    assert not list(tmp_path.glob("*.tmp"))
