# expect: 5:12 subsystem file `sub/does_not_exist.yaml` not found
blocksim: 1
name: missing_subsystem
blocks:
  s: {use: sub/does_not_exist.yaml}
