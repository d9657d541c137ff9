# expect: 4:1 unknown field `blokcs`
blocksim: 1
name: unknown_top_key
blokcs:
  a: {type: constant}
