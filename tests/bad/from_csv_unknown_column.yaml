# expect: 5:38 no column `b` in the header (row 1)
blocksim: 1
name: from_csv_unknown_column
blocks:
  d: {type: from_csv, params: {file: not_a_number.csv, columns: [b]}}
  x: {type: integrator}
connections: [d.out -> x.in]
