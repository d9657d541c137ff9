# expect: 5:49 `max_delay` must be a positive number
blocksim: 1
name: variable_delay_max_zero
blocks:
  d: {type: variable_delay, params: {max_delay: 0}}
  u: {type: constant}
connections: [u.out -> d.in, u.out -> d.delay]
