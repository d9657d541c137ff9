# expect: 4:30 it must be zero or positive
blocksim: 1
name: atol_negative
solver: {method: rk45, atol: -1e-6, t_end: 1.0}
blocks:
  a: {type: constant}
