"""Validates an FMU with FMPy and simulates it:
python fmpy_run.py [--no-validate] FMU OUT.csv STOP STEP [NAME=VALUE ...].

Writes every output (and the time) at each communication point, as Python's shortest
round-trip decimals; exits 2 with FMPy's problems when the FMU does not validate (unless
--no-validate: an FMU of another tool's making is only simulated)."""
import csv
import sys

import fmpy
from fmpy.validation import validate_fmu

args = sys.argv[1:]
validate = args[0] != "--no-validate"
if not validate:
    args = args[1:]
fmu, out, stop, step = args[0], args[1], float(args[2]), float(args[3])
start = {k: float(v) for k, v in (a.split("=", 1) for a in args[4:])}
problems = validate_fmu(fmu) if validate else []
if problems:
    print("\n".join(problems))
    sys.exit(2)
md = fmpy.read_model_description(fmu, validate=validate)
outputs = [v.name for v in md.modelVariables if v.causality == "output"]
result = fmpy.simulate_fmu(
    fmu, start_values=start, output=outputs, stop_time=stop, output_interval=step, validate=validate
)
with open(out, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(result.dtype.names)
    for row in result:
        w.writerow([repr(float(x)) for x in row])
