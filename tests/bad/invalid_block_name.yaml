# expect: 5:15 is not a valid block name
blocksim: 1
name: invalid_block_name
blocks:
  "my block": {type: constant}
