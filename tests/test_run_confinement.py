"""Deletion is confined to the files this tool wrote inside ``--out``.

Every ``--force`` case is refused *before* anything is deleted when one manifest entry is
not a plain relative path to a regular file of this directory (absolute, ``..``, through a
symbolic link, a directory, inside a nested run's directory) or its content changed since
the tool wrote it (sha256 in the manifest). Files that appear during a run are never listed.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from spectral_jax.cli import main
from spectral_jax.study import RunDirError, run_study
from spectral_jax.study import runner as runner_mod
from spectral_jax.study._outdir import MANIFEST_NAME, Manifest, file_sha256

SMALL = """\
name: small
reflectances: ohta24
illuminants:
  F: [FL2]
scenarios:
  - name: plain
    method: PS
    samples: 8
"""


@pytest.fixture(scope="module")
def cfg(tmp_path_factory):
    p = tmp_path_factory.mktemp("cfg") / "small.yaml"
    p.write_text(SMALL)
    return p


@pytest.fixture(scope="module")
def done(cfg, tmp_path_factory):
    out = tmp_path_factory.mktemp("done") / "run"
    run_study(cfg, out, progress=False)
    return out


def _copy(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst, symlinks=True)
    return dst


def _cli(capsys, *argv):
    code = main([*map(str, argv)])
    err = capsys.readouterr().err.strip()
    return code, err


def _one_line(err: str) -> bool:
    return err.count("\n") == 0 and "Traceback" not in err and err.startswith("spectral-jax:")


def _tree(root: Path) -> dict[str, bytes]:
    return {
        p.relative_to(root).as_posix(): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file() and not p.is_symlink()
    }


def _add_entries(out: Path, *entries: str, legacy: bool = False) -> None:
    m = json.loads((out / MANIFEST_NAME).read_text())
    if legacy:
        m = {"files": sorted(m["files"]) + list(entries)}
    else:
        m["files"].update(dict.fromkeys(entries))
    (out / MANIFEST_NAME).write_text(json.dumps(m))


def test_manifest_records_every_written_file_with_its_hash(done):
    m = json.loads((done / MANIFEST_NAME).read_text())
    assert m["version"] == 2
    on_disk = {
        p.relative_to(done).as_posix()
        for p in done.rglob("*")
        if p.is_file() and p.name not in (MANIFEST_NAME,)
    }
    assert on_disk == set(m["files"])  # nothing unlisted, nothing listed that is not there
    for rel, digest in m["files"].items():
        assert digest == file_sha256(done / rel), rel


@pytest.mark.parametrize("legacy", [False, True])
def test_force_refuses_entries_outside_out_and_deletes_nothing(cfg, done, tmp_path, capsys, legacy):
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "x.txt").write_text("keep me")
    link_target = tmp_path / "elsewhere"
    link_target.mkdir()
    (link_target / "y.txt").write_text("keep me too")
    run = _copy(done, tmp_path / "a" / "b" / "run")
    (run / "notes").mkdir()
    (run / "notes" / "mine.txt").write_text("a directory entry")
    (run / "linked").symlink_to(link_target, target_is_directory=True)
    (run / "file_link.txt").symlink_to(outside / "x.txt")
    cases = {
        "../../../outside/x.txt": "not a plain relative path",
        str(outside / "x.txt"): "not a plain relative path",
        "figures/../../../../outside/x.txt": "not a plain relative path",
        "linked/y.txt": "symbolic link",
        "file_link.txt": "symbolic link",
        "notes": "not a regular file",
    }
    for entry, expect in cases.items():
        before = _tree(tmp_path)
        manifest_text = (run / MANIFEST_NAME).read_text()
        _add_entries(run, entry, legacy=legacy)
        code, err = _cli(capsys, "run", cfg, "--out", run, "--force", "--no-progress")
        assert code == 2 and _one_line(err) and expect in err, (entry, err)
        (run / MANIFEST_NAME).write_text(manifest_text)
        assert _tree(tmp_path) == before, entry  # nothing deleted anywhere
    assert (outside / "x.txt").read_text() == "keep me"
    assert (link_target / "y.txt").read_text() == "keep me too"


def test_force_keeps_a_file_the_user_changed(cfg, done, tmp_path, capsys):
    run = _copy(done, tmp_path / "run")
    (run / "report.md").write_text("my edits")
    before = _tree(run)
    code, err = _cli(capsys, "run", cfg, "--out", run, "--force", "--no-progress")
    assert code == 2 and _one_line(err) and "changed since spectral-jax wrote it" in err
    assert _tree(run) == before
    # a resume (no --force) would replace it too: refused the same way
    code, err = _cli(capsys, "run", cfg, "--out", run, "--no-progress")
    assert code == 2 and "changed since" in err and (run / "report.md").read_text() == "my edits"


def test_old_list_manifest_still_works(cfg, done, tmp_path, capsys):
    run = _copy(done, tmp_path / "run")
    m = json.loads((run / MANIFEST_NAME).read_text())
    (run / MANIFEST_NAME).write_text(json.dumps({"files": sorted(m["files"])}))
    (run / "mine.txt").write_text("user")
    code, err = _cli(capsys, "run", cfg, "--out", run, "--force", "--no-progress")
    assert code == 0, err
    assert (run / "mine.txt").read_text() == "user"
    assert json.loads((run / MANIFEST_NAME).read_text())["version"] == 2


def test_files_appearing_during_a_run_are_never_adopted(cfg, tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    real = runner_mod._write_outputs

    def user_writes_meanwhile(ctx, *args, **kwargs):
        (out / "my_notes.txt").write_text("notes")
        (out / "analysis").mkdir()
        (out / "analysis" / "keep.csv").write_text("a,b\n")
        (out / "figures").mkdir(exist_ok=True)
        (out / "figures" / "mine.png").write_bytes(b"png")
        return real(ctx, *args, **kwargs)

    monkeypatch.setattr(runner_mod, "_write_outputs", user_writes_meanwhile)
    run_study(cfg, out, progress=False)
    monkeypatch.undo()
    listed = json.loads((out / MANIFEST_NAME).read_text())["files"]
    assert not {"my_notes.txt", "analysis/keep.csv", "figures/mine.png"} & set(listed)
    code, err = _cli(capsys, "run", cfg, "--out", out, "--force", "--no-progress")
    assert code == 0, err
    assert (out / "my_notes.txt").read_text() == "notes"
    assert (out / "analysis" / "keep.csv").read_text() == "a,b\n"
    assert (out / "figures" / "mine.png").read_bytes() == b"png"


def test_a_nested_run_directory_is_never_another_runs(cfg, done, tmp_path, capsys):
    x = tmp_path / "X"
    _copy(done, x / "sub")  # a run with its own manifest under X
    sub_files = _tree(x / "sub")
    run_study(cfg, x, progress=False)
    listed = json.loads((x / MANIFEST_NAME).read_text())["files"]
    assert not any(k.startswith("sub/") for k in listed)
    code, err = _cli(capsys, "run", cfg, "--out", x, "--force", "--no-progress")
    assert code == 0, err
    assert _tree(x / "sub") == sub_files
    # a manifest entry reaching into the nested run's directory is refused, nothing deleted
    _add_entries(x, "sub/results.csv")
    before = _tree(x)
    code, err = _cli(capsys, "run", cfg, "--out", x, "--force", "--no-progress")
    assert code == 2 and _one_line(err) and "another run's output directory" in err, err
    assert _tree(x) == before
    # a run into X/figures makes it another run's directory: X's run no longer writes there
    _add_entries(x)  # (the bad entry above removed below)
    m = json.loads((x / MANIFEST_NAME).read_text())
    del m["files"]["sub/results.csv"]
    (x / MANIFEST_NAME).write_text(json.dumps(m))
    run_study(cfg, x / "figures", progress=False)
    figures = _tree(x / "figures")
    with pytest.raises(RunDirError, match="another run's output directory"):
        run_study(cfg, x, force=True, progress=False)
    assert _tree(x / "figures") == figures


def test_claim_refuses_writing_through_a_symlink(done, tmp_path):
    run = _copy(done, tmp_path / "run")
    target = tmp_path / "target"
    target.mkdir()
    (run / "figures").rename(tmp_path / "old_figures")
    (run / "figures").symlink_to(target, target_is_directory=True)
    m = Manifest(run)
    with pytest.raises(RunDirError, match="symbolic link"):
        m.claim(run / "figures" / "box_F.png")
    with pytest.raises(RunDirError, match="outside the output directory"):
        m.claim(tmp_path / "x.txt")
    assert list(target.iterdir()) == []


@pytest.mark.parametrize(
    "field, value",
    [("x64", False), ("device_kind", "gpu:NVIDIA H100"), ("spectral_jax", "0.0.1")],
)
def test_resume_under_other_settings_is_refused(cfg, done, tmp_path, capsys, field, value):
    run = _copy(done, tmp_path / "run")
    meta = json.loads((run / "run.json").read_text())
    assert meta["resume_key"]["x64"] is True and set(meta["resume_key"]) == {
        "config_hash",
        "x64",
        "device_kind",
        "spectral_jax",
    }
    meta["resume_key"][field] = value  # as an interrupted run under those settings records
    (run / "run.json").write_text(json.dumps(meta))
    from spectral_jax.study._outdir import file_sha256 as sha

    m = json.loads((run / MANIFEST_NAME).read_text())
    m["files"]["run.json"] = sha(run / "run.json")
    (run / MANIFEST_NAME).write_text(json.dumps(m))
    before = _tree(run)
    with pytest.raises(RunDirError, match=f"computed with {field} {value!r}") as e:
        run_study(cfg, run, progress=False)
    assert "\n" not in str(e.value) and "--force" in str(e.value)
    assert _tree(run) == before
    result = run_study(cfg, run, force=True, progress=False)  # --force starts over
    assert result.resumed == 0 and result.evaluated == len(result.rows)


def test_resume_under_other_precision_is_refused_cli(cfg, done, tmp_path):
    import subprocess
    import sys

    run = _copy(done, tmp_path / "run")  # computed in float64 (the suite runs x64)
    cmd = [sys.executable, "-m", "spectral_jax.cli", "run", str(cfg), "--out", str(run)]
    p = subprocess.run([*cmd, "--no-x64", "--no-progress"], capture_output=True, text=True)
    err = p.stderr.strip()
    assert p.returncode == 2 and _one_line(err) and "x64 True (this run False)" in err, err


def test_fifos_devices_and_directories_are_refused_as_input_files(cfg, tmp_path, capsys):
    import threading

    fifo = tmp_path / "spectra.csv"
    os.mkfifo(fifo)
    loop = tmp_path / "loop.csv"
    loop.symlink_to(loop)
    zero = tmp_path / "zero.csv"
    zero.symlink_to("/dev/zero")
    a_dir = tmp_path / "dir.csv"
    a_dir.mkdir()
    inputs = {
        fifo: "a FIFO, not a regular file",
        zero: "a character device, not a regular file",
        a_dir: "a directory, not a regular file",
        loop: "symbolic links",
    }
    # a FIFO without a writer blocks a plain open() forever: end the test if it does
    watchdog = threading.Timer(60, lambda: os._exit(3))
    watchdog.daemon = True
    watchdog.start()
    try:
        for path, expect in inputs.items():
            code, err = _cli(
                capsys, "choose", "--illuminants", "FL2", "--reflectances", path, "--budget", "1"
            )
            assert code == 2 and _one_line(err) and expect in err and str(path) in err, err
            text = SMALL.replace("reflectances: ohta24", f"reflectances: {path}")
            p = tmp_path / "c.yaml"
            p.write_text(text)
            out = tmp_path / "out"
            code, err = _cli(capsys, "run", p, "--out", out, "--no-progress")
            assert code == 2 and _one_line(err) and expect in err, err
            assert not out.exists()
            code, err = _cli(capsys, "run", path, "--out", out, "--no-progress")  # as config
            assert code == 2 and _one_line(err) and expect in err and str(path) in err, err
            assert not out.exists()
    finally:
        watchdog.cancel()


@pytest.mark.parametrize(
    "env, expect",
    [
        ({"JAX_PLATFORMS": "tpu"}, "JAX backend unavailable"),
        ({"XLA_FLAGS": "--no_such"}, "XLA_FLAGS '--no_such' refused by XLA: Unknown flag"),
    ],
)
def test_backend_failures_leave_nothing_behind(cfg, tmp_path, env, expect):
    """The backend starts before --out is touched: an unavailable platform is one line and
    exit 2; XLA_FLAGS XLA would abort on (uncatchable in-process) are tried in a child
    process first: one line naming XLA_FLAGS, exit 2, no directory, no lock."""
    import subprocess
    import sys

    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "spectral_jax.cli", "run", str(cfg), "--out", str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **env})
    assert p.returncode != 0 and not out.exists(), p.stderr
    if expect is not None:
        assert p.returncode == 2 and _one_line(p.stderr.strip()) and expect in p.stderr
