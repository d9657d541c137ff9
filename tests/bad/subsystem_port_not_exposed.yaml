# expect: 10:5 exposes no output `out`
blocksim: 1
name: subsystem_port_not_exposed
blocks:
  a: {type: constant}
  box: {use: sub/gain_box.yaml}
  t: {type: terminator}
connections:
  - a.out -> box.u
  - box.out -> t.in
