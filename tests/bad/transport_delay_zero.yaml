# expect: 5:46 `delay` must be a positive number
blocksim: 1
name: transport_delay_zero
blocks:
  d: {type: transport_delay, params: {delay: 0}}
  u: {type: constant}
connections: [u.out -> d.in]
