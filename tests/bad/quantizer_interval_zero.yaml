# expect: 5:43 `interval` must be a positive number
blocksim: 1
name: quantizer_interval_zero
blocks:
  q: {type: quantizer, params: {interval: 0}}
  u: {type: constant}
connections: [u.out -> q.in]
