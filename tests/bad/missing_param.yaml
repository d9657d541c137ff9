# expect: 6:6 needs parameter `coeffs`
blocksim: 1
name: missing_param
blocks:
  a: {type: constant}
  p: {type: polynomial}
connections: [a.out -> p.in]
