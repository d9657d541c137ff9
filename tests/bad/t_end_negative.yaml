# expect: 4:27 is before the start time
blocksim: 1
name: t_end_negative
solver: {dt: 0.01, t_end: -1.0}
blocks:
  a: {type: constant}
