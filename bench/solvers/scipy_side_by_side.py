#!/usr/bin/env python3
"""scipy's solve_ivp on the ODE-solver test problems, to set beside blocksim's own solver numbers.

Rerun (the full sweep takes ~10 s on one core, --quick ~1 s):
    /tmp/venv/bin/python bench/solvers/scipy_side_by_side.py [--quick] [--fd-jac] [--out FILE]

Reads tests/reference/solvers.json (made by reference.py: problem definitions and reference
states) and writes bench/solvers/scipy_results.json. For each run: method, rtol, atol, the error
of the final state against the reference, nfev, njev, nlu, steps and the wall time (median of 3
runs, 1 with --quick). Error measures at the final time, err = y - y_ref:
    err_scaled = max_i |err_i| / (atol + rtol |y_ref,i|)   (run's own rtol/atol; 1 = at tolerance)
    err_abs    = max_i |err_i|
    err_rel    = max_i |err_i| / |y_ref,i| over components that are not zero within the
                 reference's own error (Arenstorf's y2 and y1' at T are exactly 0)
For Arenstorf the exact final state y(T) = y0 is used as y_ref. Analytic Jacobians are passed to
the implicit methods unless --fd-jac (then scipy differences f; nfev counts those calls for LSODA
only). Wall times depend on machine load: the 1-minute load average is recorded.
"""

import argparse
import json
import os
import platform
import statistics
import sys
import time

sys.dont_write_bytecode = True
import numpy as np
import scipy
from scipy.integrate import solve_ivp

from problems import PROBLEMS

HERE = os.path.dirname(os.path.abspath(__file__))
REF = os.path.join(HERE, "..", "..", "tests", "reference", "solvers.json")


def decades(a, b):  # 1e-a .. 1e-b
    return [float(f"1e-{k}") for k in range(a, b + 1)]


# which methods over which rtols; atol as a function of rtol (see problems.py for the scales)
SWEEP = {
    "arenstorf": dict(methods=["RK45"], rtols=decades(3, 10),
                      atol=lambda r: r),  # all components O(1)
    "vanderpol": dict(methods=["Radau", "BDF", "LSODA"], rtols=decades(3, 8),
                      atol=lambda r: 1e-3 * r),  # y2 ~ 1e-3 on the slow branches
    "robertson": dict(methods=["Radau", "BDF", "LSODA"], rtols=decades(3, 8),
                      atol=lambda r: 1e-12 * r),  # y2 down to 2e-13, y1 to 5e-8 at t = 4e10
}
QUICK_RTOLS = {"arenstorf": [1e-4, 1e-7, 1e-10], "vanderpol": [1e-3, 1e-6], "robertson": [1e-3, 1e-6]}


def errors(y, final, rtol, atol):
    ref = np.array(final.get("y_exact", final["y"]))
    zero = np.abs(ref) <= 10 * np.array(final["err_est"])  # indistinguishable from 0
    e = np.abs(y - ref)
    return dict(err_scaled=float(np.max(e / (atol + rtol * np.abs(ref)))),
                err_abs=float(e.max()),
                err_rel=float(np.max(e[~zero] / np.abs(ref[~zero]))))


def run(f, jac, p, method, rtol, atol, repeats):
    kw = {"jac": jac} if jac is not None else {}
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        s = solve_ivp(f, p["t_span"], p["y0"], method=method, rtol=rtol, atol=atol, **kw)
        walls.append(time.perf_counter() - t0)
    res = dict(method=method, rtol=rtol, atol=atol, success=bool(s.success),
               nfev=int(s.nfev), njev=int(s.njev), nlu=int(s.nlu), nsteps=len(s.t) - 1,
               wall_s=statistics.median(walls))
    if s.success:
        res.update(errors(s.y[:, -1], p["final"], rtol, atol))
    else:
        res["message"] = s.message
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rtols, one repeat")
    ap.add_argument("--fd-jac", action="store_true", help="no analytic Jacobians")
    ap.add_argument("--out", default=os.path.join(HERE, "scipy_results.json"))
    args = ap.parse_args()
    with open(REF) as fh:
        ref = json.load(fh)
    repeats = 1 if args.quick else 3
    out = dict(generator="bench/solvers/scipy_side_by_side.py" + " --quick" * args.quick
               + " --fd-jac" * args.fd_jac, python=platform.python_version(),
               numpy=np.__version__, scipy=scipy.__version__, machine=platform.machine(),
               loadavg_1min_at_start=os.getloadavg()[0], repeats=repeats,
               analytic_jacobian=not args.fd_jac, problems={})
    print(f"{'problem':10} {'method':6} {'rtol':>7} {'atol':>7} {'err_scaled':>10} {'err_abs':>9} "
          f"{'err_rel':>9} {'nfev':>8} {'njev':>6} {'nlu':>6} {'wall_s':>8}")
    for name, sw in SWEEP.items():
        p = ref["problems"][name]
        f, jac = PROBLEMS[name]["make"](p["params"])  # constants from the JSON
        if args.fd_jac:
            jac = None
        rows = []
        for method in sw["methods"]:
            for rtol in (QUICK_RTOLS[name] if args.quick else sw["rtols"]):
                r = run(f, jac, p, method, rtol, sw["atol"](rtol), repeats)
                rows.append(r)
                if r["success"]:
                    err = f"{r['err_scaled']:10.3g} {r['err_abs']:9.2e} {r['err_rel']:9.2e}"
                else:
                    err = f"{'FAILED':>30}"
                print(f"{name:10} {method:6} {rtol:7.0e} {r['atol']:7.0e} {err} {r['nfev']:8d} "
                      f"{r['njev']:6d} {r['nlu']:6d} {r['wall_s']:8.4f}", flush=True)
        out["problems"][name] = dict(t_final=p["final"]["t"], runs=rows)
    with open(args.out, "w") as fh:
        json.dump(out, fh, indent=1)
        fh.write("\n")
    print("wrote", os.path.normpath(args.out))


if __name__ == "__main__":
    main()
