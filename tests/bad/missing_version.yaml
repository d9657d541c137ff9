# expect: 1:1 missing `blocksim:` format version
name: missing_version
blocks:
  a: {type: constant}
