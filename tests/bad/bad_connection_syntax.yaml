# expect: 8:5 is not a connection
blocksim: 1
name: bad_connection_syntax
blocks:
  a: {type: constant}
  t: {type: terminator}
connections:
  - a.out t.in
