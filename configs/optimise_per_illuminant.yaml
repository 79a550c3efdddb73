# Gradient tuning vs the thesis's grid search, per illuminant and per class.
# Mitchell, Lanczos and Gaussian for PS8 and PS16; tuned jointly per class (NF, F) and for
# each illuminant alone (A, B, C, FL2, FL7, FL11); optimistix BFGS and jaxopt L-BFGS-B next
# to the thesis-resolution grid (extents 3…21, r = 2.5·e/Δ_N). The radius bounds are the
# per-N defaults (optimise.default_radius_bounds: from e = 3 to 10.5 target spacings), which
# contain the whole thesis grid. Run: spectral-jax run configs/optimise_per_illuminant.yaml --out DIR
name: optimise_per_illuminant
reflectances: builtin
illuminants:
  NF: [A, B, C]
  F: [FL2, FL7, FL11]
white: reference
scenarios: []
optimise:
  samples: [8, 16]
  product: samples
  edge: zero
  filters:
    mitchell:
      tune: [radius, b, c]
      bounds: {b: [-3, 3], c: [-3, 3]}   # radius: default_radius_bounds(N)
      start: {radius: 2.5, b: 0.33, c: 0.33}
    lanczos:
      tune: [radius, tau]
      bounds: {tau: [0.05, 5]}
    gaussian:
      tune: [radius, alpha]
      bounds: {alpha: [0.0001, 5]}
  per: [label, illuminant]
  solvers: [optimistix-bfgs, jaxopt-lbfgsb, grid]
  starts: 6                  # 6 starts keep Mitchell PS16 under 2 % of the grid's evaluations
  seed: 0
  max_steps: 200
  tail: null
  grid:
    extent: [3, 21, 2]
    b: [-3, 3, 0.2]
    c: [-3, 3, 0.2]
    tau: [0.05, 5, 0.05]
    alpha: [0.05, 5, 0.05]
  heatmap: {resolution: 41}
