"""read_spectra_csv / spectra_from_colour: format, resampling rule, error messages."""

import gzip
import re

import numpy as np
import pytest

from spectral_jax._grid import WAVELENGTHS
from spectral_jax.datasets._csv import (
    SpectrumExtendedWarning,
    read_spectra_csv,
    spectra_from_colour,
)


def _write(tmp_path, text, name="spectra.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _csv(wl, values, names=None, first="wavelength_nm"):
    values = np.atleast_2d(values)
    names = names or [f"s{k}" for k in range(values.shape[0])]
    lines = [",".join([first, *names])]
    for i, w in enumerate(wl):
        lines.append(",".join([repr(float(w))] + [repr(float(v)) for v in values[:, i]]))
    return "\n".join(lines) + "\n"


def _err(tmp_path, text, name="spectra.csv"):
    p = _write(tmp_path, text, name)
    with pytest.raises(ValueError) as info:
        read_spectra_csv(p)
    msg = str(info.value)
    assert "\n" not in msg
    # The message names the file as it was passed; shown below by its base name.
    assert msg.startswith(f"{p}: ")
    return name + msg[len(str(p)) :]


# ---------------------------------------------------------------- round trips


def test_5nm_unchanged_exactly(tmp_path):
    rng = np.random.default_rng(0)
    vals = rng.random((3, 81))
    labels, out = read_spectra_csv(_write(tmp_path, _csv(WAVELENGTHS, vals, ["a", "b", "c"])))
    assert labels == ["a", "b", "c"]
    assert out.dtype == np.float64 and out.shape == (3, 81)
    np.testing.assert_array_equal(out, vals)


def test_5nm_wider_range_and_whitespace(tmp_path):
    # 360..830 at 5 nm, spaces around cells, CRLF, blank trailing lines: nodes taken as-is.
    wl = np.arange(360.0, 831.0, 5.0)
    vals = np.sin(wl / 37.0)[None, :]
    lines = [" nm , patch 1 "] + [f" {w:g} ,  {v!r} " for w, v in zip(wl, vals[0], strict=True)]
    labels, out = read_spectra_csv(_write(tmp_path, "\r\n".join(lines) + "\r\n\r\n"))
    assert labels == ["patch 1"]
    np.testing.assert_array_equal(out[0], vals[0, (wl >= 380) & (wl <= 780)])


def test_1nm_box_average(tmp_path):
    wl = np.arange(370.0, 791.0, 1.0)
    vals = np.stack([wl**2 / 1e5, np.cos(wl / 11.0)])
    _, out = read_spectra_csv(_write(tmp_path, _csv(wl, vals)))
    # Hand computation: node λ averages the samples λ-2, λ-1, λ, λ+1, λ+2.
    expect = np.array(
        [
            [vals[k, (wl >= lam - 2.5) & (wl < lam + 2.5)].mean() for lam in WAVELENGTHS]
            for k in (0, 1)
        ]
    )
    np.testing.assert_allclose(out, expect, rtol=0, atol=1e-15)
    # One node by hand: 400 nm averages 398..402 of wl**2/1e5.
    assert out[0, 4] == pytest.approx((398**2 + 399**2 + 400**2 + 401**2 + 402**2) / 5 / 1e5)


def test_1nm_end_cells_use_only_samples_present(tmp_path):
    # Starts at 380, ends at 780: the end cells hold 380..382 and 778..780 only.
    wl = np.arange(380.0, 781.0, 1.0)
    vals = wl[None, :] / 1000.0
    _, out = read_spectra_csv(_write(tmp_path, _csv(wl, vals)))
    assert out[0, 0] == pytest.approx((380 + 381 + 382) / 3 / 1000)
    assert out[0, -1] == pytest.approx((778 + 779 + 780) / 3 / 1000)


def test_half_nm_cell_is_half_open(tmp_path):
    # 2.5 nm data: cell [λ-2.5, λ+2.5) holds λ-2.5 and λ, not λ+2.5.
    wl = np.arange(375.0, 785.1, 2.5)
    vals = np.sqrt(wl)[None, :]
    _, out = read_spectra_csv(_write(tmp_path, _csv(wl, vals)))
    expect = [(np.sqrt(lam - 2.5) + np.sqrt(lam)) / 2 for lam in WAVELENGTHS]
    np.testing.assert_allclose(out[0], expect, rtol=1e-15)


def test_fine_data_with_empty_cell_falls_back_to_interp(tmp_path):
    # 1 nm data with a gap 493..507: cells 495, 500, 505 are empty -> np.interp there;
    # cells 490 (488..492) and 510 (508..512) are still box averages.
    wl = np.arange(375.0, 786.0, 1.0)
    wl = wl[(wl < 493) | (wl > 507)]
    vals = (wl / 100.0) ** 3
    _, out = read_spectra_csv(_write(tmp_path, _csv(wl, vals)))
    for lam in (495.0, 500.0, 505.0):
        n = int(np.flatnonzero(WAVELENGTHS == lam)[0])
        assert out[0, n] == pytest.approx(np.interp(lam, wl, vals), rel=1e-14)
    for lam in (490.0, 510.0):
        n = int(np.flatnonzero(WAVELENGTHS == lam)[0])
        assert out[0, n] == pytest.approx(vals[np.abs(wl - lam) <= 2].mean(), rel=1e-14)


def test_10nm_linear_interpolation(tmp_path):
    wl = np.arange(380.0, 781.0, 10.0)
    vals = np.stack([np.exp(-(((wl - 550) / 60) ** 2)), wl / 780])
    _, out = read_spectra_csv(_write(tmp_path, _csv(wl, vals)))
    for k in range(2):
        np.testing.assert_array_equal(out[k], np.interp(WAVELENGTHS, wl, vals[k]))


def test_irregular_grid(tmp_path):
    rng = np.random.default_rng(1)
    # Coarse irregular steps (median > 5 nm), off the nodes: np.interp.
    wl = np.concatenate([[375.0], np.sort(rng.uniform(381, 779, 50)), [783.0]])
    vals = rng.random(wl.size)
    _, out = read_spectra_csv(_write(tmp_path, _csv(wl, vals)))
    np.testing.assert_allclose(out[0], np.interp(WAVELENGTHS, wl, vals), rtol=0, atol=1e-15)
    # Fine irregular steps (median < 5 nm): box average per cell.
    wl = np.concatenate([[376.0], np.sort(rng.uniform(378, 782, 400)), [784.0]])
    vals = rng.random(wl.size)
    _, out = read_spectra_csv(_write(tmp_path, _csv(wl, vals), "fine.csv"))
    for n, lam in enumerate(WAVELENGTHS):
        cell = (wl >= lam - 2.5) & (wl < lam + 2.5)
        expect = vals[cell].mean() if cell.any() else np.interp(lam, wl, vals)
        assert out[0, n] == pytest.approx(expect, rel=1e-14)


def test_gzip(tmp_path):
    vals = np.linspace(0, 1, 81)[None, :]
    p = tmp_path / "spectra.csv.gz"
    p.write_bytes(gzip.compress(_csv(WAVELENGTHS, vals, ["x"]).encode()))
    labels, out = read_spectra_csv(p)
    assert labels == ["x"]
    np.testing.assert_array_equal(out, vals)
    # str path works too
    assert read_spectra_csv(str(p))[0] == ["x"]


def test_quoted_names(tmp_path):
    text = _csv(WAVELENGTHS, np.ones((2, 81)), ['"a, b"', '"c"'])
    labels, _ = read_spectra_csv(_write(tmp_path, text))
    assert labels == ["a, b", "c"]


# ---------------------------------------------------------------- errors


def test_error_empty_file(tmp_path):
    assert "empty" in _err(tmp_path, "")
    assert "empty" in _err(tmp_path, "\n  \n", "blank.csv")


def test_error_header_only(tmp_path):
    msg = _err(tmp_path, "nm,a,b\n")
    assert "no data rows" in msg


def test_error_cell_count(tmp_path):
    text = _csv(WAVELENGTHS, np.ones((2, 81))).splitlines()
    text[5] = text[5] + ",0.5"  # line 6
    msg = _err(tmp_path, "\n".join(text))
    assert msg.startswith("spectra.csv: row 6:")
    assert "4 cells" in msg and "3 columns" in msg


def test_error_non_numeric(tmp_path):
    text = _csv(WAVELENGTHS, np.ones((2, 81)), ["patch 1", "patch 2"]).splitlines()
    cells = text[6].split(",")
    cells[2] = " abc "
    text[6] = ",".join(cells)  # line 7, column 3
    msg = _err(tmp_path, "\n".join(text))
    assert msg == "spectra.csv: row 7, column 3 ('patch 2'): non-numeric value 'abc'"


def test_error_empty_cell(tmp_path):
    text = _csv(WAVELENGTHS, np.ones((2, 81))).splitlines()
    text[3] = text[3].split(",")[0] + ",,1.0"  # line 4, column 2 empty
    msg = _err(tmp_path, "\n".join(text))
    assert "row 4, column 2 ('s0')" in msg and "non-numeric value ''" in msg


@pytest.mark.parametrize("bad", ["nan", "NaN", "inf", "-Infinity"])
def test_error_non_finite(tmp_path, bad):
    text = _csv(WAVELENGTHS, np.ones((2, 81))).splitlines()
    cells = text[10].split(",")
    cells[1] = bad
    text[10] = ",".join(cells)  # line 11, column 2
    msg = _err(tmp_path, "\n".join(text))
    assert msg == f"spectra.csv: row 11, column 2 ('s0'): non-finite value {bad!r}"


def test_error_not_increasing(tmp_path):
    wl = WAVELENGTHS.copy()
    wl[20] = wl[19]  # data row 21 -> line 22
    msg = _err(tmp_path, _csv(wl, np.ones(81)))
    assert "row 22" in msg and "strictly increasing" in msg
    assert "column 1 ('wavelength_nm')" in msg and "475.0" in msg
    wl = WAVELENGTHS.copy()[::-1]
    assert "row 3" in _err(tmp_path, _csv(wl, np.ones(81)), "reversed.csv")


def test_error_range(tmp_path):
    wl = np.arange(400.0, 701.0, 5.0)
    msg = _err(tmp_path, _csv(wl, np.ones(wl.size)))
    assert "400–700 nm" in msg and "380–780" in msg
    wl = np.arange(380.0, 776.0, 5.0)
    assert "380–775 nm" in _err(tmp_path, _csv(wl, np.ones(wl.size)), "short.csv")


def test_range_shift_below_node_tolerance(tmp_path):
    """Ends within 1e-6 nm of 380/780 are those nodes; a larger shift is refused with the
    digits that show it (was "380–780 nm does not cover 380–780 nm")."""
    values = np.linspace(0.1, 0.9, 81)
    for shift in (1e-7, -1e-7):
        wl = WAVELENGTHS + shift
        _, got = read_spectra_csv(_write(tmp_path, _csv(wl, values), f"s{shift}.csv"))
        np.testing.assert_array_equal(got[0], values)
    msg = _err(tmp_path, _csv(WAVELENGTHS + 1e-5, values), "shifted.csv")
    assert "span 380.00001–780.00001 nm" in msg and "to within 1e-06 nm" in msg, msg
    msg = _err(tmp_path, _csv(WAVELENGTHS - 1e-5, values), "shifted.csv")
    assert "379.99999–779.99999 nm" in msg, msg


def test_error_nul_byte(tmp_path):
    """A NUL in a name would be written into results.csv and the report: refused at load,
    with the row; other characters of a name are kept."""
    text = _csv(WAVELENGTHS, np.ones((2, 81)), ["a\x00b", "c"])
    assert "spectra.csv: row 1: contains a NUL byte" in _err(tmp_path, text)
    text = _csv(WAVELENGTHS, np.ones((2, 81)), ["a", "b"]).replace("\n385", "\n\x00385", 1)
    assert "spectra.csv: row 3: contains a NUL byte" in _err(tmp_path, text)
    labels, _ = read_spectra_csv(
        _write(tmp_path, _csv(WAVELENGTHS, np.ones((2, 81)), ["tab\tname", "é\x1b"]))
    )
    assert labels == ["tab\tname", "é\x1b"]


def test_error_duplicate_names(tmp_path):
    msg = _err(tmp_path, _csv(WAVELENGTHS, np.ones((3, 81)), ["a", "b", "a"]))
    assert "duplicate spectrum name 'a'" in msg
    assert re.search(r"columns 2 and 4", msg)


def test_error_empty_name(tmp_path):
    msg = _err(tmp_path, _csv(WAVELENGTHS, np.ones((2, 81)), ["a", " "]))
    assert "column 3" in msg and "empty spectrum name" in msg


def test_error_too_few_columns(tmp_path):
    text = "nm\n" + "\n".join(f"{w:g}" for w in WAVELENGTHS) + "\n"
    msg = _err(tmp_path, text)
    assert "row 1" in msg and "1 column" in msg


def test_error_missing_header(tmp_path):
    text = "\n".join(_csv(WAVELENGTHS, np.ones(81)).splitlines()[1:])
    msg = _err(tmp_path, text)
    assert "row 1" in msg and "header" in msg


def test_error_missing_file(tmp_path):
    with pytest.raises(ValueError, match="nope.csv"):
        read_spectra_csv(tmp_path / "nope.csv")


# ---------------------------------------------------------------- colour-science

colour = pytest.importorskip("colour")
SHAPE = colour.SpectralShape(380, 780, 5)


def test_colour_sd_uneven_source():
    sd = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]["dark skin"]
    # A 10 nm, 400-700 copy exercises interpolation and extrapolation.
    src = sd.copy().align(colour.SpectralShape(400, 700, 10))
    with pytest.warns(SpectrumExtendedWarning, match=r"'dark skin' measured over 400–700 nm"):
        labels, out = spectra_from_colour(src)
    assert labels == ["dark skin"]
    assert out.shape == (1, 81) and out.dtype == np.float64
    np.testing.assert_array_equal(out[0], src.copy().align(SHAPE).values)
    assert src.shape == colour.SpectralShape(400, 700, 10)  # input untouched


def test_colour_mapping_and_list():
    sds = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
    labels, out = spectra_from_colour(sds)
    assert len(labels) == 24 and labels[0] == "dark skin"
    expect = np.stack([sd.copy().align(SHAPE).values for sd in sds.values()])
    np.testing.assert_array_equal(out, expect)
    labels2, out2 = spectra_from_colour(list(sds.values()))
    assert labels2 == labels
    np.testing.assert_array_equal(out2, out)
    labels3, out3 = spectra_from_colour(dict(sds))
    assert labels3 == labels
    np.testing.assert_array_equal(out3, out)


def test_colour_msds():
    from colour.quality.datasets import SDS_VS

    sds = SDS_VS["NIST CQS 9.0"]
    msds = colour.colorimetry.sds_and_msds_to_msds(list(sds.values()))
    msds = msds.copy().align(colour.SpectralShape(360, 830, 1))  # 1 nm source
    labels, out = spectra_from_colour(msds)
    assert labels == list(msds.labels) and out.shape == (15, 81)
    np.testing.assert_array_equal(out, msds.copy().align(SHAPE).values.T)


@pytest.mark.parametrize("bad", [np.ones(81), "dark skin", 3, [], {}, [np.ones(81)]])
def test_colour_bad_input(bad):
    with pytest.raises(ValueError, match="spectra_from_colour"):
        spectra_from_colour(bad)


def test_colour_short_range_warns_once_and_full_range_is_silent():
    import warnings

    babel = colour.SDS_COLOURCHECKERS["BabelColor Average"]  # 380–730 nm
    with pytest.warns(SpectrumExtendedWarning) as record:
        _, out = spectra_from_colour(list(babel.values()))
    assert len(record) == 1
    assert "'dark skin' and 23 more of 24 measured over 380–730 nm" in str(record[0].message)
    # constant extrapolation: the 730 nm value repeated up to 780 nm
    np.testing.assert_array_equal(out[:, -10:], np.repeat(out[:, 70:71], 10, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spectra_from_colour(colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"])


def test_colour_duplicate_labels():
    sd = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]["dark skin"]
    with pytest.raises(ValueError, match="duplicate label 'dark skin'"):
        spectra_from_colour([sd, sd])
