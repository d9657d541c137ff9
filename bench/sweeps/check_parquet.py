"""Reads a sweep's signals.parquet and sweep.parquet with pyarrow and checks every value
against the same sweep written as CSV (one signals.csv per case, sweep.csv)."""

import csv
import glob
import os
import sys

import numpy as np
import pyarrow.parquet as pq


def main(csv_dir: str, parquet_dir: str) -> None:
    signals = pq.read_table(os.path.join(parquet_dir, "signals.parquet"))
    cases = signals.column("case").to_numpy()
    checked = 0
    for folder in sorted(glob.glob(os.path.join(csv_dir, "[0-9]*"))):
        case = int(os.path.basename(folder).split("_")[0])
        with open(os.path.join(folder, "signals.csv")) as f:
            reader = csv.reader(f)
            header = next(reader)
            rows = np.array([[float(x) for x in row] for row in reader])
        mine = cases == case
        for j, name in enumerate(header):
            column = signals.column(name).to_numpy(zero_copy_only=False)[mine]
            if not np.array_equal(column, rows[:, j]):
                sys.exit(f"case {case}, {name}: the Parquet values differ from the CSV")
            checked += len(column)
    table = pq.read_table(os.path.join(parquet_dir, "sweep.parquet")).to_pylist()
    with open(os.path.join(csv_dir, "sweep.csv")) as f:
        expected = list(csv.DictReader(f))
    for row, want in zip(table, expected):
        for name, value in want.items():
            if name == "wall_s" or value == "":
                continue
            got = row[name]
            same = (str(got).lower() == value.lower()) if isinstance(got, (bool, str)) else float(got) == float(value)
            if not same:
                sys.exit(f"sweep.parquet case {row['case']}, {name}: {got!r} against {value!r}")
    print(f"pyarrow read {checked} values of {len(table)} cases, all equal to the CSV files; the table's {len(table[0])} columns typed {sorted({type(v).__name__ for v in table[0].values()})}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
