# expect: 4:14 it must be a positive number of seconds
blocksim: 1
name: dt_zero
solver: {dt: 0, t_end: 1.0}
blocks:
  a: {type: constant}
