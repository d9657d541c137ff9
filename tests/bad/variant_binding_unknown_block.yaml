# expect: 5:39 lists `bx`, which is not a variant block
blocksim: 1
name: variant_binding_unknown_block
variants:
  gains: {default: one, blocks: [box, bx]}
blocks:
  a: {type: constant}
  box:
    variant: one
    choices:
      one: {use: sub/gain_box.yaml}
      three: {use: sub/gain_box.yaml, params: {k: 3.0}}
connections:
  - a.out -> box.u
