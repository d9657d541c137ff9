# expect: 7:6 does not divide
blocksim: 1
name: zoh_misaligned
solver: {dt: 0.01, t_end: 1.0}
blocks:
  s: {type: sine}
  h: {type: zoh, params: {sample_time: 0.025}}
connections:
  - s.out -> h.in
