# expect: 10:5 input `g.in` is driven twice
blocksim: 1
name: double_driven
blocks:
  a: {type: constant}
  b: {type: constant}
  g: {type: gain}
connections:
  - a.out -> g.in
  - b.out -> g.in
