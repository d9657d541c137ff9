# expect: 8:5 unknown port `a.outt`
blocksim: 1
name: unknown_port
blocks:
  a: {type: constant}
  g: {type: gain}
connections:
  - a.outt -> g.in
