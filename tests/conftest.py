"""Test-wide JAX settings.

- float64: reference comparisons run in float64 (SPEC: numerics); the library itself must
  work in float32 too (tests that check float32 ask for it explicitly).
- ``jax_numpy_rank_promotion="raise"``: an operation between arrays of different ranks is
  an error, not a silent broadcast, so library code states its broadcasting
  (``x[:, None]``, ``jnp.expand_dims``) and a shape bug cannot hide behind promotion.
"""

import jax

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")
