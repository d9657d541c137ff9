# expect: 5:48 `inputs`
blocksim: 1
name: multiport_switch_one_input
blocks:
  s: {type: multiport_switch, params: {inputs: 1}}
  u: {type: constant}
connections: [u.out -> s.control]
