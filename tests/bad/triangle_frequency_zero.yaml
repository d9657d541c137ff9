# expect: 5:43 `frequency` must be a positive number
blocksim: 1
name: triangle_frequency_zero
blocks:
  s: {type: triangle, params: {frequency: 0}}
  x: {type: integrator}
connections: [s.out -> x.in]
