# expect: - --set speed=fast: `fast` is not a number
# args: --set speed=fast
blocksim: 1
name: set_not_a_number
parameters:
  speed: 10.0
blocks:
  a: {type: constant, params: {value: speed}}
