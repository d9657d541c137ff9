# expect: - `spead` is neither a diagram parameter
# args: --set spead=3
blocksim: 1
name: set_unknown_name
parameters:
  speed: 10.0
blocks:
  a: {type: constant, params: {value: speed}}
