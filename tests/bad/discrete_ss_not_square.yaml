# expect: 6:38 `A` is 1×2; it must be square
blocksim: 1
name: discrete_ss_not_square
blocks:
  u: {type: constant}
  s: {type: discrete_ss, params: {A: [[1, 0]], B: [[1]], C: [[1]], sample_time: 0.1}}
connections: [u.out -> s.in]
