#!/usr/bin/env bash
# The Python tools tests/fmi.rs compares with: FMPy (validates and simulates FMUs) and
# pythonfmu (builds an FMU of another tool's making), in tests/fmu/.venv. .ci/run runs it.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
if [ ! -x "$here/.venv/bin/python" ]; then
    python3 -m venv "$here/.venv"
fi
"$here/.venv/bin/pip" install --quiet --disable-pip-version-check fmpy==0.3.32 pythonfmu==0.7.0 numpy
"$here/.venv/bin/python" -c "import fmpy, pythonfmu, numpy; print('fmpy', fmpy.__version__, 'pythonfmu', pythonfmu.__version__)"
