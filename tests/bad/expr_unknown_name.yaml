# expect: 8:31 unknown name `mas`; did you mean `mass`?
blocksim: 1
name: expr_unknown_name
parameters:
  mass: 2.0
blocks:
  a: {type: constant}
  g: {type: gain, params: {k: "1/mas"}}
connections: [a.out -> g.in]
