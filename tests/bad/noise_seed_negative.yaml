# expect: 5:35 `seed` must be a whole number from 0 to 2⁵³
blocksim: 1
name: noise_seed_negative
blocks:
  w: {type: noise, params: {seed: -3, sample_time: 0.1}}
  x: {type: integrator}
connections: [w.out -> x.in]
