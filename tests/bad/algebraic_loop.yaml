# expect: 8:11 algebraic loop: `gain_b` → `add` → `gain_a` → `gain_b`
blocksim: 1
name: algebraic_loop
blocks:
  src: {type: constant}
  add: {type: sum, params: {signs: "+-"}}
  gain_a: {type: gain, params: {k: 2}}
  gain_b: {type: gain, params: {k: 0.5}}
connections:
  - src.out -> add.in1
  - add.out -> gain_a.in
  - gain_a.out -> gain_b.in
  - gain_b.out -> add.in2
