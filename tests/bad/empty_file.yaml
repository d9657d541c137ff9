# expect: 1:1 missing `blocksim:` format version
