# expect: 6:46 has no parameter `kk`; did you mean `k`?
blocksim: 1
name: subsystem_unknown_param
blocks:
  a: {type: constant}
  box: {use: sub/gain_box.yaml, params: {kk: 3.0}}
connections:
  - a.out -> box.u
