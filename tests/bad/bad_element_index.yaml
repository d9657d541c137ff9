# expect: 8:5 element index out of range
blocksim: 1
name: bad_element_index
blocks:
  v: {type: constant, params: {value: [1, 2, 3]}}
  t: {type: terminator}
connections:
  - v.out[5] -> t.in
