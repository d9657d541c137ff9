#!/usr/bin/env bash
# Quarter car in blocksim, bdsim and pathsim (fixed-step RK4, h = 0.01 s, 20 s): agreement and time.
# Usage: bench/peers/run.sh [--repeats N] [--json FILE]
# Makes bench/peers/.venv (git-ignored) if missing, installs the pinned peers into it from PyPI,
# builds blocksim (release), then runs quarter_car_peers.py.
# BLOCKSIM=/path/to/blocksim uses that binary and skips the build. PYTHON picks the interpreter
# that makes the venv (default python3).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="$here/.venv"
python="${PYTHON:-python3}"

pins=(bdsim==1.4.0 pathsim==0.27.1 numpy==2.4.6 scipy==1.17.1)

if [[ ! -x "$venv/bin/python" ]]; then
    echo "creating $venv" >&2
    "$python" -m venv "$venv"
fi
# reinstall only when the pins change
if [[ "$(cat "$venv/.pins" 2>/dev/null)" != "${pins[*]}" ]]; then
    "$venv/bin/pip" install --quiet --disable-pip-version-check "${pins[@]}"
    echo "${pins[*]}" > "$venv/.pins"
fi

if [[ -z "${BLOCKSIM:-}" ]]; then
    (cd "$root" && cargo build --release --quiet)
    BLOCKSIM="$root/target/release/blocksim"
fi

export MPLBACKEND=Agg   # bdsim imports matplotlib; no display here
export PYTHONDONTWRITEBYTECODE=1   # no __pycache__ beside the script
exec "$venv/bin/python" "$here/quarter_car_peers.py" --blocksim "$BLOCKSIM" "$@"
