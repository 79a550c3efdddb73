# The learned prefilter and what generalises (issue 24): every knob of PS16 and PS8 tuned
# on the training lights × aces190, the free-form prefilter's smoothness and stopping
# iteration chosen on the validation lights, everything scored on held-out test lights ×
# cie2017 and × the Munsell matte atlas (UEF, 1269 chips, research use only: read from
# ../shared when present, never shipped; skipped when absent). The issue's default split.
# Run: spectral-jax run configs/learned_prefilter.yaml --out runs/learned_prefilter
# (docs/learned_prefilter.md: python experiments/generalise_knobs.py runs/learned_prefilter)
name: learned_prefilter
learned:
  samples: [16, 8]
  train:
    illuminants: [FL1, FL2, FL4, FL5, FL6, FL7, FL8, FL10, FL11, A, D65, LED-B1, LED-B4]
    reflectances: aces190
  validation:
    illuminants: [FL3, FL9, LED-B3, B]
    reflectances: aces190
  test:
    illuminants: [FL12, FL3.15, FL3.8, LED-B5, LED-V1, HP1, C]
    reflectances: [cie2017, ../../shared/datasets/munsell_matte_uef_1nm.csv.gz]
    missing: skip
  knobs: [mitchell, lanczos, separate_mitchell, learned_wavelengths, free, separate_free,
          free_learned_wavelengths]
  starts: 6
  free:
    smoothness: [0, 0.1, 1, 10, 100]
    rows: null
    bandwidth: null
    max_steps: 1500
    validate_every: 20
    patience: 15
    late_factor: 3
