# expect: 5:38 not_a_number.csv: row 3, column `a` (2): `oops` is not a finite number
blocksim: 1
name: from_csv_not_a_number
blocks:
  d: {type: from_csv, params: {file: not_a_number.csv}}
  x: {type: integrator}
connections: [d.out -> x.in]
