# expect: 6:34 `u_min` (5) must not exceed `u_max` (1)
blocksim: 1
name: pid_limits_reversed
blocks:
  r: {type: constant}
  c: {type: pid, params: {u_min: 5, u_max: 1}}
  y: {type: constant}
connections: [r.out -> c.r, y.out -> c.y]
