# expect: - there is no variant slot `suspension`
# args: --variant suspension=mr
blocksim: 1
name: variant_unknown_slot
parameters:
  speed: 10.0
blocks:
  a: {type: constant, params: {value: speed}}
