# expect: 10:12 expose different ports
blocksim: 1
name: variant_different_ports
blocks:
  a: {type: constant}
  box:
    variant: one
    choices:
      one: {use: sub/gain_box.yaml}
      two: {use: sub/two_inputs.yaml}
connections:
  - a.out -> box.u
