# expect: 4:14 `dt` must be number or expression, found a list
blocksim: 1
name: wrong_type
solver: {dt: [0.01], t_end: 1.0}
blocks:
  a: {type: constant}
  t: {type: terminator}
connections: [a.out -> t.in]
