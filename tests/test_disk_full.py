"""A full disk mid-run: one line naming the file being written, run.json marked
"failed" (rewritten in place when there is no room for a new copy), the lock released
and no temp file left; freeing the space and rerunning finishes the run."""

from __future__ import annotations

import errno
import json
import os
import tempfile

from spectral_jax.cli import main

CONFIG = """\
name: full
reflectances: ohta24
illuminants:
  F: [FL2]
scenarios:
  - {name: p, method: PS, samples: 8}
"""


def test_disk_full_names_the_file_and_marks_the_run_failed(tmp_path, capsys, monkeypatch):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(CONFIG)
    out = tmp_path / "out"
    full = {"on": False}
    real_mkstemp, real_fsync = tempfile.mkstemp, os.fsync

    def mkstemp(*args, **kwargs):
        if str(kwargs.get("prefix", "")).startswith(".results.json."):
            full["on"] = True  # the disk fills up as results.json is written
        return real_mkstemp(*args, **kwargs)

    def fsync(fd):
        if full["on"]:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_fsync(fd)

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
    monkeypatch.setattr(os, "fsync", fsync)
    code = main(["run", str(cfg), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert full["on"], "the run never wrote results.json"
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert "No space left on device" in err and str(out / "results.json") in err, err
    run = json.loads((out / "run.json").read_text())
    assert run["state"] == "failed", run["state"]
    leftovers = sorted(p.name for p in out.iterdir() if p.name.endswith((".tmp", ".lock")))
    assert leftovers == [], leftovers

    monkeypatch.undo()  # space freed: the same command resumes and finishes
    assert main(["run", str(cfg), "--out", str(out), "--no-progress"]) == 0
    assert json.loads((out / "run.json").read_text())["state"] == "finished"
