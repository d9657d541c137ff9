# expect: 5:6 needs exactly one of `type:`, `use:` or `variant:`
blocksim: 1
name: type_and_use
blocks:
  a: {type: constant, use: sub/gain_box.yaml}
