# expect: 6:34 `signs` may hold only
blocksim: 1
name: bad_signs
blocks:
  a: {type: constant}
  s: {type: sum, params: {signs: "+*"}}
connections: [a.out -> s.in1]
