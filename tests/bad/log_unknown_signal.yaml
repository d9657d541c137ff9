# expect: 8:14 unknown signal `g.oot`; did you mean `g.out`?
blocksim: 1
name: log_unknown_signal
blocks:
  a: {type: constant}
  g: {type: gain}
connections: [a.out -> g.in]
log: [g.out, g.oot]
