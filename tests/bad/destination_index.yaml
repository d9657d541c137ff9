# expect: 8:5 a destination takes the whole port
blocksim: 1
name: destination_index
blocks:
  a: {type: constant}
  t: {type: terminator}
connections:
  - a.out -> t.in[0]
