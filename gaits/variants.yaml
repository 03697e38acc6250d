# Registered gait variants: parameter overrides over gaits/default.yaml (SPEC section 5).
# `quadsim run/report/compare --variant NAME` picks one. A variants file passed to `quadsim compare`
# has the same shape and may also define grids (see quadsim/variants.py).
variants:
  thesis:
    description: the thesis' WalkScript as written (no body shift, 45 deg per turn cycle, RB RF LF LB)
    params: {}
