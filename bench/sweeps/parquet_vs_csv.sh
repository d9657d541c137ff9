#!/usr/bin/env bash
# A 100-case sweep of the lane change with every signal logged, written as CSV and as Parquet:
# bytes on disk and wall time side by side, then pyarrow reads the Parquet files back and checks
# every value against the CSV files (check_parquet.py).
# Usage: bench/sweeps/parquet_vs_csv.sh [CASES]   (default 100; one worker, so the two timings
# compare like with like). Makes bench/sweeps/.venv (git-ignored) with pyarrow if missing.
# BLOCKSIM=/path/to/blocksim uses that binary and skips the build.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="$here/.venv"
cases="${1:-100}"
pins=(pyarrow==22.0.0 numpy==2.4.6)

if [[ ! -x "$venv/bin/python" ]]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
if [[ "$(cat "$venv/.pins" 2>/dev/null)" != "${pins[*]}" ]]; then
    "$venv/bin/pip" install --quiet --disable-pip-version-check "${pins[@]}"
    echo "${pins[*]}" > "$venv/.pins"
fi
if [[ -z "${BLOCKSIM:-}" ]]; then
    (cd "$root" && cargo build --release --quiet)
    BLOCKSIM="$root/target/release/blocksim"
fi

speeds=$(python3 -c "print(','.join(f'{30 + 40 * i / ($cases - 1):.4f}' for i in range($cases)))")
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$root"
for format in csv parquet; do
    start=$(date +%s.%N)
    "$BLOCKSIM" sweep diagrams/dlc.yaml --set "speed_kmh=$speeds" --log all --format "$format" \
        --jobs 1 --no-progress --out "$work/$format" >/dev/null
    end=$(date +%s.%N)
    if [[ "$format" == csv ]]; then
        bytes=$(find "$work/csv" -name signals.csv -printf '%s\n' | awk '{s += $1} END {print s}')
    else
        bytes=$(stat -c %s "$work/parquet/signals.parquet")
    fi
    sim=$(python3 -c "import csv; print(sum(float(r['wall_s']) for r in csv.DictReader(open('$work/$format/sweep.csv'))))")
    python3 -c "print(f'$format: {$bytes / 1e6:.1f} MB of signals, sweep {$end - $start:.2f} s, of which simulating {$sim:.2f} s, outside {$end - $start - $sim:.2f} s')"
done
"$venv/bin/python" "$here/check_parquet.py" "$work/csv" "$work/parquet"
