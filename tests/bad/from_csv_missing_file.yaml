# expect: 5:38 data file `no_such.csv`
blocksim: 1
name: from_csv_missing_file
blocks:
  d: {type: from_csv, params: {file: no_such.csv}}
  x: {type: integrator}
connections: [d.out -> x.in]
