"""Sharded sweeps: Evaluator.batch and grid search split the parameter axis over forced host
devices (XLA_FLAGS=--xla_force_host_platform_device_count, set before JAX is imported, so
in a subprocess) and give exactly the single-device result."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent(
    """
    import json, os, sys
    n = int(sys.argv[1])
    os.environ["XLA_FLAGS"] = f"--xla_force_host_platform_device_count={n}"
    import jax
    jax.config.update("jax_enable_x64", True)
    import numpy as np
    import spectral_jax as sj
    from spectral_jax.solvers import Objective, grid_search

    assert jax.local_device_count() == n, jax.local_devices()
    _, refl = sj.datasets.reflectances("ohta24")
    _, ill = sj.evaluation.resolve_illuminants(["FL2", "FL11"])
    rep = sj.representation("PS", 8, filter="mitchell")
    one, many = sj.Evaluator(rep, ill, refl), sj.Evaluator(rep, ill, refl)
    one.devices = 1
    p = 37  # ragged: padded to 64 = a multiple of n * chunk
    params = {"radius": np.linspace(1.2, 3.5, p), "b": np.linspace(-2, 2, p),
              "c": np.linspace(1, -1, p)}
    m1, mn = one.batch(params, chunk=4), many.batch(params, chunk=4)
    d1 = one.batch(params, chunk=4, reduce=None)
    dn = many.batch(params, chunk=4, reduce=None)
    grids = {"b": (-2, 2, 0.5), "c": (-2, 2, 0.5)}
    results = []
    for ev in (one, many):
        obj = Objective(ev, free=("b", "c"), bounds={"b": (-2, 2), "c": (-2, 2)},
                        fixed={"radius": 2.5})
        r = grid_search(obj, grid=grids, chunk=4, block=32)
        results.append([r.mean, r.objective, r.params["b"], r.params["c"]])
    print(json.dumps({
        "means_equal": bool(np.array_equal(np.asarray(m1), np.asarray(mn))),
        "pairs_equal": bool(np.array_equal(np.asarray(d1), np.asarray(dn))),
        "devices_used": len(many.batch({k: v[:32] for k, v in params.items()},
                                        chunk=4).sharding.device_set),
        "shape": list(np.shape(dn)),
        "grid": results,
    }))
    """
)


@pytest.mark.parametrize("n", [2, 4])
def test_sharded_batch_and_grid_search_equal_single_device(n):
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    p = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(n)],
        capture_output=True,
        text=True,
        env=env,
        timeout=1200,  # generous: the shared 2-core machine can be heavily loaded
    )
    assert p.returncode == 0, p.stderr[-3000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["devices_used"] == n
    assert out["shape"] == [37, 2, 24]
    assert out["means_equal"] and out["pairs_equal"]
    single, sharded = out["grid"]
    assert single == sharded  # exactly: same best point, same mean ΔE
