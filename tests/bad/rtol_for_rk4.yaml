# expect: 4:29 belongs to the variable-step methods
blocksim: 1
name: rtol_for_rk4
solver: {method: rk4, rtol: 1e-6, t_end: 1.0}
blocks:
  a: {type: constant}
