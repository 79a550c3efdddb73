"""The BFGS path is recorded inside the run; the written-out loop — objective on the host
(default) or compiled in (``inline``) — gives optimistix.minimise's answer and counts."""

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

import spectral_jax as sj
from spectral_jax.evaluation import Evaluator, resolve_illuminants
from spectral_jax.representations import PointSampling
from spectral_jax.solvers import Objective, tune
from spectral_jax.solvers._objective import objective_value
from spectral_jax.solvers._optimistix import to_theta, to_u

STEPS = 15  # as in test_solvers, so the compiled program is shared


def test_recorded_path_equals_replay_and_minimise():
    _, r = sj.datasets.reflectances("builtin")
    _, s = resolve_illuminants(["FL2"])
    ev = Evaluator(PointSampling(8, "mitchell"), s, np.asarray(r)[::11][:30])
    obj = Objective(ev, ("radius", "b", "c"), {"radius": (0.5, 10.5), "b": (-3, 3), "c": (-3, 3)})
    res = tune(obj, "optimistix-bfgs", starts=3, max_steps=STEPS, radius_levels=False)
    best = int(np.argmin([p["objective"] for p in res.per_start]))
    u0 = jnp.asarray(to_u(obj, res.starts[best]))
    np.testing.assert_allclose(res.path[0], res.starts[best], rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.path[-1], res.per_start[best]["theta"], rtol=0, atol=1e-12)
    # the objective compiled into a vmapped loop: the same iterates and counts, to rounding
    inline = tune(
        obj, "optimistix-bfgs", starts=3, max_steps=STEPS, radius_levels=False, inline=True
    )
    assert len(inline.path) == len(res.path) >= 2
    np.testing.assert_allclose(inline.path, res.path, rtol=0, atol=1e-9)
    assert [p["evaluations"] for p in inline.per_start] == [p["evaluations"] for p in res.per_start]

    def fn(u, data):
        return objective_value(obj.static, to_theta(u, data), data)

    sol = optx.minimise(
        fn, optx.BFGS(rtol=1e-6, atol=1e-8), u0, args=obj.data, max_steps=STEPS, throw=False
    )
    theta = np.asarray(to_theta(sol.value, obj.data))
    np.testing.assert_allclose(res.per_start[best]["theta"], theta, rtol=0, atol=1e-9)
    assert res.per_start[best]["evaluations"] == int(sol.stats["num_steps"])
    assert res.per_start[best]["gradient_evaluations"] == int(sol.state.num_accepted_steps)
    assert jax.numpy.isfinite(sol.state.f_info.f)
    # another objective of the same static key and shapes (other reflectances, other
    # bounds) shares the compiled loop, whose callback gets each objective's own arrays:
    # its answer is optimistix.minimise's on its own data, not the first objective's
    _, r2 = sj.datasets.reflectances("builtin")
    ev2 = Evaluator(PointSampling(8, "mitchell"), s, np.asarray(r2)[5::11][:30])
    obj2 = Objective(ev2, ("radius", "b", "c"), {"radius": (0.5, 6.0), "b": (-2, 3), "c": (-3, 2)})
    assert obj2.static == obj.static
    res2 = tune(obj2, "optimistix-bfgs", starts=3, max_steps=STEPS, radius_levels=False)
    assert res2.compile_s == 0.0  # loop and value-and-gradient programs shared
    best2 = int(np.argmin([p["objective"] for p in res2.per_start]))
    u2 = jnp.asarray(to_u(obj2, res2.starts[best2]))
    sol2 = optx.minimise(
        fn, optx.BFGS(rtol=1e-6, atol=1e-8), u2, args=obj2.data, max_steps=STEPS, throw=False
    )
    np.testing.assert_allclose(
        res2.per_start[best2]["theta"], to_theta(sol2.value, obj2.data), rtol=0, atol=1e-9
    )
    assert res2.per_start[best2]["evaluations"] == int(sol2.stats["num_steps"])
    assert res2.per_start[best2]["gradient_evaluations"] == int(sol2.state.num_accepted_steps)
    # the value at the final point (another program computes it there: equal to rounding)
    np.testing.assert_allclose(res2.per_start[best2]["objective"], sol2.state.f_info.f, rtol=1e-12)
