# Renderer in the loop (issue #11): Mitsuba 3 renders the 24 ColorChecker patches dense and
# through each representation; render.csv compares the rendered ΔE00 with sj.evaluate's
# prediction for both products (Mitsuba computes `interpolants`). Needs the `render` extra
# (mitsuba==3.9.1, installed by `make`). Its wall time: docs/timings.md.
name: render_checker
description: >-
  ColorChecker (ohta24) rendered in Mitsuba 3 under FL2, FL7, FL11 and A: dense, PS16
  unfiltered, PS16 with the BFGS-tuned Mitchell filter (README: r = 3.298, b = -1.923,
  c = -0.699, tuned for PS16 under F on builtin), and RS16, RE16, CS7 through their dense
  reconstructions.
illuminants:
  F: [FL2, FL7, FL11]
  NF: [A]
render:
  reflectances: ohta24
  illuminants: [FL11, FL2, FL7, A]
  products: [interpolants, samples]
  spp: 4096
  seeds: [0, 1]
  representations:
    - {name: PS16, method: PS, samples: 16}
    - name: PS16 tuned Mitchell
      method: PS
      samples: 16
      filter: {kind: mitchell, radius: 3.298, b: -1.923, c: -0.699}
    - {name: RS16, method: RS, samples: 16}
    - {name: RE16, method: RE, samples: 16}
    - {name: CS7, method: CS, samples: 7}
  figure: [PS16, PS16 tuned Mitchell]
