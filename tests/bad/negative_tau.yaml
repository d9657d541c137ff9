# expect: 6:39 `tau` must be a positive number
blocksim: 1
name: negative_tau
blocks:
  a: {type: constant}
  d: {type: derivative, params: {tau: -0.01}}
connections: [a.out -> d.in]
