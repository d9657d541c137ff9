# expect: 6:50 `den` needs a nonzero first coefficient
blocksim: 1
name: discrete_tf_zero_den
blocks:
  u: {type: constant}
  f: {type: discrete_tf, params: {num: [1], den: [0, 1], sample_time: 0.1}}
connections: [u.out -> f.in]
