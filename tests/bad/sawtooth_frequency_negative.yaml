# expect: 5:43 `frequency` must be a positive number
blocksim: 1
name: sawtooth_frequency_negative
blocks:
  s: {type: sawtooth, params: {frequency: -1}}
  x: {type: integrator}
connections: [s.out -> x.in]
