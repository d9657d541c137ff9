# expect: 7:14 has no choice `tree`
blocksim: 1
name: unknown_variant_choice
blocks:
  a: {type: constant}
  box:
    variant: tree
    choices:
      one: {use: sub/gain_box.yaml}
      three: {use: sub/gain_box.yaml, params: {k: 3.0}}
connections:
  - a.out -> box.u
