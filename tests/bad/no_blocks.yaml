# expect: 1:1 the diagram has no blocks
blocksim: 1
name: no_blocks
