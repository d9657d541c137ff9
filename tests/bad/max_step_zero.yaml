# expect: 4:34 it must be positive
blocksim: 1
name: max_step_zero
solver: {method: rk45, max_step: 0, t_end: 1.0}
blocks:
  a: {type: constant}
