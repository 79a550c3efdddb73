"""The cheapest representation within a ΔE budget for a scene's own spectra."""

import numpy as np
import pytest

import spectral_jax as sj
from spectral_jax.evaluation import rank_representations, resolve_illuminants

CANDIDATES = (("PS", (8, 16)), ("RS", (8,)))


@pytest.fixture(scope="module")
def ranked():
    _, s = resolve_illuminants(["A"])
    _, r = sj.datasets.reflectances("ohta24")
    return s, r, rank_representations(s, r, CANDIDATES)


def test_ranked_by_cost_and_matches_evaluate(ranked):
    s, r, out = ranked
    assert [c.label for c in out] == ["PS8", "RS8", "PS16"]  # equal cost: fewer ops first
    ps16 = sj.evaluate("PS", 16, ["A"], reflectances="ohta24")
    assert out[2].stats["mean"] == pytest.approx(float(np.mean(ps16)), rel=1e-12)


def test_cheapest_within_budget(ranked):
    s, r, out = ranked
    by = {c.label: c.stats["mean"] for c in out}
    budget = (by["PS16"] + max(by["PS8"], by["RS8"])) / 2  # only PS16 fits
    assert by["PS16"] < budget < min(by["PS8"], by["RS8"])
    best, _ = sj.cheapest_representation(s, r, budget, candidates=CANDIDATES)
    assert best.label == "PS16"
    none, _ = sj.cheapest_representation(s, r, 1e-9, candidates=CANDIDATES)
    assert none is None


def test_bad_arguments():
    with pytest.raises(ValueError, match="unknown statistic"):
        sj.cheapest_representation(np.ones(81), np.ones((1, 81)), 1.0, statistic="p99")
    with pytest.raises(ValueError, match="budget"):
        sj.cheapest_representation(np.ones(81), np.ones((1, 81)), 0.0)


def test_cli_choose(capsys):
    from spectral_jax.cli import main

    argv = ["choose", "--illuminants", "A", "--reflectances", "ohta24", "--candidates"]
    assert main([*argv, "PS8,RS8,PS16", "--budget", "100"]) == 0
    out = capsys.readouterr().out
    assert "cheapest within mean ≤ 100.0: PS8" in out
    # the header says over which spectra "stored values" are averaged, and a legend
    # explains ops/multiply
    assert (
        "mean over all 25 spectra of the scene (illuminants and reflectances together, 1 + 24"
        in out
    )
    assert "| over illuminants | over reflectances | ops/multiply |" in out
    assert "ops/multiply: multiplications to multiply two stored spectra" in out
    assert "Dropped" not in out
    # candidates left out are listed with the reason, not dropped silently
    assert main([*argv, "PS8,PS8,LIN30", "--budget", "100"]) == 0
    out = capsys.readouterr().out
    assert "- dropped PS8: listed twice" in out
    assert "- dropped LIN30: needs at least 30 spectra to fit, the scene has 25" in out
    assert out.count("| PS8 ← |") == 1
    assert main([*argv, "PS8", "--budget", "1e-9"]) == 1
    assert main([*argv, "XX8", "--budget", "1"]) == 2
    assert "unknown method" in capsys.readouterr().err
