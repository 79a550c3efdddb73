# A small optimise study for experiments/kill_resume.py (interrupted and resumed runs must
# equal an uninterrupted one): two filters tuned per illuminant group at PS8 and PS16 by
# BFGS from a few starts and by the grid.
name: kill_resume_optimise
reflectances: ohta24
illuminants:
  F: [FL2, FL7]
  NF: [A]
scenarios: []
optimise:
  samples: [8, 16]
  filters:
    mitchell: {tune: [radius, b, c], start: {radius: 2.5, b: 0.33, c: 0.33}}
    gaussian: {tune: [radius, alpha], bounds: {alpha: [0.0001, 5]}}
  per: [label]
  solvers: [optimistix-bfgs, grid]
  starts: 4
  grid:
    extent: [3, 21, 2]
    b: [-3, 3, 0.5]
    c: [-3, 3, 0.5]
    alpha: [0.05, 5, 0.25]
  heatmap: false
