# expect: 5:12 input `g` is named like block `g`: a top-level input becomes a block of its name
blocksim: 1
name: input_named_like_block
inputs:
  - {name: g, to: g.in}
blocks:
  g: {type: gain, params: {k: 2}}
