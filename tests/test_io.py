"""JSON lines and rows (study._io.json_lines: orjson, the standard encoder for NaN/inf)."""

import json

import numpy as np
import pytest

from spectral_jax.study._io import append_jsonl, atomic_write_rows_json, json_lines, read_jsonl


def test_json_lines_round_trip_as_the_standard_library_reads_it():
    rows = [
        {"mean": np.float64(0.1) * 3, "q": 1e-300, "big": 1.7e308, "n": 1026, "s": "Δé/€"},
        {"delta_e": [0.5, 2.0 / 3.0, 12345.678], "params": {"b": -1.0, "c": 0.5}, "x": None},
    ]
    lines = json_lines(rows).split(b"\n")
    assert [json.loads(line) for line in lines] == json.loads(json.dumps(rows, default=float))
    assert json.loads(lines[0])["mean"] == float(np.float64(0.1) * 3)  # every bit kept


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_json_lines_keeps_nan_and_inf_where_orjson_would_write_null(bad, tmp_path):
    for rec in ({"mean": bad}, {"delta_e": [1.0, bad, 2.0]}, {"params": {"b": bad}}):
        back = json.loads(json_lines([rec]))
        value = json.dumps(back)
        assert "null" not in value and ("NaN" in value or "Infinity" in value)
    append_jsonl(tmp_path / "p.jsonl", [{"mean": 1.0}, {"mean": bad}])
    got = read_jsonl(tmp_path / "p.jsonl")
    assert got[0] == {"mean": 1.0} and np.isnan(got[1]["mean"]) == np.isnan(bad)
    atomic_write_rows_json(tmp_path / "r.json", {"metadata": {}}, [{"mean": bad}, {"mean": 2.0}])
    rows = json.loads((tmp_path / "r.json").read_text())["rows"]
    assert rows[1] == {"mean": 2.0} and str(rows[0]["mean"]) == str(bad)


def test_json_lines_finite_hint_skips_the_scan_only():
    rows = [{"mean": 0.25, "delta_e": [1.0, 2.0]}]
    assert json_lines(rows, finite=True) == json_lines(rows)
    # the hint is the caller's word: a NaN under it is orjson's null (why the runner checks)
    assert json_lines([{"mean": float("nan")}], finite=True) == b'{"mean":null}'


def test_a_torn_line_ending_inside_a_utf8_character_is_skipped(tmp_path):
    """orjson writes raw UTF-8: an append cut inside 'Δ' must not block a resume."""
    path = tmp_path / "p.jsonl"
    append_jsonl(path, [{"name": "ΔE/1", "mean": 1.0}, {"name": "ΔE/2", "mean": 2.0}])
    data = path.read_bytes()
    cut = data.rindex("Δ".encode()) + 1  # inside the last line's two-byte Δ
    path.write_bytes(data[:cut])
    assert read_jsonl(path) == [{"name": "ΔE/1", "mean": 1.0}]


def test_json_lines_takes_what_orjson_refuses():
    big = 2**64  # beyond orjson's 64-bit integers: the standard encoder writes it
    assert json.loads(json_lines([{"max_width": big}])) == {"max_width": big}
    assert json.loads(json_lines([{"x": np.float32(0.5)}])) == {"x": "0.5"}  # as before


def test_json_lines_sends_only_the_record_orjson_cannot_write_to_the_standard_encoder():
    """One NaN (or numpy float) among 10⁵ rows must not slow every row down, nor change
    them: the other records keep orjson's text (1e-05 → 0.00001), numpy integers stay
    numbers, and ``None`` (also ``null``) is no reason to fall back."""
    rows = [{"q": 1e-05, "n": np.int64(3), "f": None}, {"q": float("nan")}, {"q": 1e-05}]
    lines = json_lines(rows).split(b"\n")
    assert lines[0] == b'{"q":0.00001,"n":3,"f":null}' and lines[2] == b'{"q":0.00001}'
    assert lines[1] == b'{"q":NaN}'
    assert json_lines([{"q": 1e-05, "x": np.float32(0.5)}]) == b'{"q":1e-05,"x":"0.5"}'
