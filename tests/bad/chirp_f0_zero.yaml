# expect: 5:33 `f0` must be a positive number
blocksim: 1
name: chirp_f0_zero
blocks:
  c: {type: chirp, params: {f0: 0}}
  x: {type: integrator}
connections: [c.out -> x.in]
