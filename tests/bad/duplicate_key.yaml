# expect: 6:3 duplicate mapping key: a
blocksim: 1
name: duplicate_key
blocks:
  a: {type: constant}
  a: {type: constant}
