# expect: 4:30 it must be positive
blocksim: 1
name: rtol_not_positive
solver: {method: rk45, rtol: 0, t_end: 1.0}
blocks:
  a: {type: constant}
