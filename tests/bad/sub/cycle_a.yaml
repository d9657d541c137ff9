blocksim: 1
name: cycle_a
blocks:
  inner: {use: cycle_b.yaml}
