# expect: 4:14 at most 100000000 are allowed
blocksim: 1
name: too_many_steps
solver: {dt: 1e-9, t_end: 1000.0}
blocks:
  a: {type: constant}
