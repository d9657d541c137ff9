# expect: 5:13 unknown block type `integrater`; did you mean `integrator`?
blocksim: 1
name: unknown_block_type
blocks:
  x: {type: integrater}
