# expect: 5:39 mismatched bracket
blocksim: 1
name: yaml_syntax
blocks:
  a: {type: constant, params: {value: [1, 2}}
