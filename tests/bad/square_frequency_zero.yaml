# expect: 5:41 `frequency` must be a positive number
blocksim: 1
name: square_frequency_zero
blocks:
  s: {type: square, params: {frequency: 0}}
  x: {type: integrator}
connections: [s.out -> x.in]
