# expect: 5:46 `not` takes exactly one input
blocksim: 1
name: logic_not_two_inputs
blocks:
  l: {type: logic, params: {op: not, inputs: 2}}
  u: {type: constant}
connections: [u.out -> l.in1]
