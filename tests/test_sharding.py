"""Sharded sweeps: Evaluator.batch and grid search split the parameter axis over forced host
devices (XLA_FLAGS=--xla_force_host_platform_device_count, set before JAX is imported, so
in a subprocess) and give exactly the single-device result."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

#: One subprocess with 4 forced host devices checks 2- and 4-way sharding (``Evaluator(devices=…)``)
#: against a one-device run: each device runs the same single-device program, so one
#: process (one import, one compile) covers both device counts.
DEVICE_COUNTS = (2, 4)
SCRIPT = textwrap.dedent(
    """
    import json, os, sys
    n = int(sys.argv[1])
    # optimisation level 0: compile time halves, and every device runs the same program
    os.environ["XLA_FLAGS"] = (f"--xla_force_host_platform_device_count={n} "
                               "--xla_backend_optimization_level=0")
    import jax
    jax.config.update("jax_enable_x64", True)
    import numpy as np
    import spectral_jax as sj
    from spectral_jax.solvers import Objective, grid_search

    assert jax.local_device_count() == n, jax.local_devices()
    _, refl = sj.datasets.reflectances("ohta24")
    _, ill = sj.evaluation.resolve_illuminants(["FL2", "FL11"])
    rep = sj.representation("PS", 8, filter="mitchell")
    p = 37  # ragged: padded to a multiple of devices * chunk
    params = {"radius": np.linspace(1.2, 3.5, p), "b": np.linspace(-2, 2, p),
              "c": np.linspace(1, -1, p)}
    grids = {"b": (-2, 2, 0.5), "c": (-2, 2, 0.5)}

    def run(devices):
        ev = sj.Evaluator(rep, ill, refl, devices=devices)
        obj = Objective(ev, free=("b", "c"), bounds={"b": (-2, 2), "c": (-2, 2)},
                        fixed={"radius": 2.5})
        r = grid_search(obj, grid=grids, chunk=4, block=32)
        used = ev.batch({k: v[:32] for k, v in params.items()}, chunk=4).sharding.device_set
        return (np.asarray(ev.batch(params, chunk=4)),
                np.asarray(ev.batch(params, chunk=4, reduce=None)),
                [r.mean, r.objective, r.params["b"], r.params["c"]], len(used))

    m1, d1, g1, _ = run(1)
    out = {}
    for devices in map(int, sys.argv[2:]):
        mn, dn, gn, used = run(devices)
        out[devices] = {"means_equal": bool(np.array_equal(m1, mn)),
                        "pairs_equal": bool(np.array_equal(d1, dn)),
                        "devices_used": used, "shape": list(np.shape(dn)),
                        "grid": [g1, gn]}
    print(json.dumps(out))
    """
)


# a subprocess with four forced host devices compiles every program again: slow
@pytest.mark.slow
def test_sharded_batch_and_grid_search_equal_single_device():
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    n = max(DEVICE_COUNTS)
    p = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(n), *map(str, DEVICE_COUNTS)],
        capture_output=True,
        text=True,
        env=env,
        timeout=1200,  # generous: the shared 2-core machine can be heavily loaded
    )
    assert p.returncode == 0, p.stderr[-3000:]
    results = json.loads(p.stdout.strip().splitlines()[-1])
    assert sorted(map(int, results)) == sorted(DEVICE_COUNTS)
    for devices, out in results.items():
        assert out["devices_used"] == int(devices), devices
        assert out["shape"] == [37, 2, 24]
        assert out["means_equal"] and out["pairs_equal"], devices
        single, sharded = out["grid"]
        assert single == sharded, devices  # exactly: same best point, same mean ΔE
