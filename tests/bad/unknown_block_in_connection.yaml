# expect: 8:5 unknown block `trem`; did you mean `term`?
blocksim: 1
name: unknown_block_in_connection
blocks:
  a: {type: constant}
  term: {type: terminator}
connections:
  - a.out -> trem.in
