# expect: 2:11 format version 2 is not supported
blocksim: 2
name: future_version
