# expect: 6:32 has no parameter `kk`; did you mean `k`?
blocksim: 1
name: unknown_param
blocks:
  a: {type: constant}
  g: {type: gain, params: {kk: 2.0}}
connections: [a.out -> g.in]
