#!/usr/bin/env python3
"""Reference solutions for the ODE-solver tests -> tests/reference/solvers.json.

Rerun (needs numpy and scipy; about 20 s on one core):
    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install scipy numpy
    /tmp/venv/bin/python bench/solvers/reference.py

For each problem of problems.py the reference is one tight solve_ivp run (REF below). Every stored
state is a step end point: the run is restarted at each listed time from the state reached there,
so no dense-output interpolation error enters (Radau's is only of order 3). Its accuracy is
estimated by redoing the same chain with rtol and atol 10x looser ("err_est" = |ref - loose| per
component, which bounds the reference's own error if the error scales with the tolerance) and
cross-checked against a second method ("diff_second").
"""

import json
import os
import platform
import sys
import time

sys.dont_write_bytecode = True  # keep __pycache__ out of the work tree
import numpy as np
import scipy
from scipy.integrate import solve_ivp

from problems import PROBLEMS

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "..", "tests", "reference", "solvers.json")

# (method, rtol, atol) of the reference, of the second-method check; the 10x looser run is derived.
REF = {
    # non-stiff: DOP853 (order 8) at rtol 1e-13, the tightest scipy allows comfortably (floor 2.2e-14)
    # (3e-14 does not close the orbit better: round-off floor). Radau is slow here but independent.
    "arenstorf": (("DOP853", 1e-13, 1e-15), ("Radau", 1e-13, 1e-15)),
    # y2 is ~1e-3 on the slow branches: atol = 1e-3 * rtol (atol = rtol in the scaled variables)
    "vanderpol": (("Radau", 1e-12, 1e-15), ("LSODA", 1e-12, 1e-15)),
    # y2 falls to ~2e-13 and y1 to ~5e-8 at 4e10: atol 1e-24 keeps every component relatively
    # controlled (rtol * y2 = 2e-25 there). LSODA fails or stalls at these tolerances; BDF does not.
    "robertson": (("Radau", 1e-12, 1e-24), ("BDF", 1e-12, 1e-24)),
}

# Test set for IVP solvers (Mazzia & Magherini), problem ROBER at t = 1e11, computed with RADAU in
# extended precision (uround 1e-19, rtol = atol = 1.1e-18). Used as an external check below.
ROBER_TESTSET_1E11 = [0.2083340149701255e-07, 0.8333360770334713e-13, 0.9999999791665050e+00]
# Same test set, VDPOL (scaled, eps = 1e-6) at t = 2: the unscaled mu = 1000 problem at t = 2000,
# with y2_scaled = mu * y2_unscaled.
VDPOL_TESTSET_T2 = [0.1706167732170483e+01, -0.8928097010247975e+00]


def chain(f, jac, y0, t0, times, method, rtol, atol):
    """Integrate t0 -> times[0] -> times[1] -> ..., restarting at each time; states and counts."""
    y, t = np.array(y0, dtype=float), t0
    states, st = [], dict(nfev=0, njev=0, nlu=0, nsteps=0)
    kw = {"jac": jac} if jac is not None and method != "DOP853" else {}
    start = time.perf_counter()
    for tk in times:
        s = solve_ivp(f, (t, tk), y, method=method, rtol=rtol, atol=atol, **kw)
        if not s.success:
            raise RuntimeError(f"{method} rtol={rtol} failed at t={s.t[-1]}: {s.message}")
        y, t = s.y[:, -1].copy(), tk
        states.append(y)
        for k in ("nfev", "njev", "nlu"):
            st[k] += int(getattr(s, k))
        st["nsteps"] += len(s.t) - 1
    st["wall_s"] = round(time.perf_counter() - start, 3)
    return np.array(states), st


def run_info(method, rtol, atol, st):
    return dict(method=method, rtol=rtol, atol=atol, **st)


def main():
    out = dict(
        generator="bench/solvers/reference.py",
        python=platform.python_version(), numpy=np.__version__, scipy=scipy.__version__,
        notes="Each state is a step end point of a chain of solve_ivp runs restarted at every listed "
              "time. err_est = |ref - same method at 10x looser rtol and atol| per component "
              "(a conservative estimate of the reference's error); diff_second = |ref - second "
              "method|. Floats are written with repr (round-trip exact).",
        problems={},
    )
    for name, prob in PROBLEMS.items():
        (m, rtol, atol), (m2, rtol2, atol2) = REF[name]
        f, jac = prob["make"](prob["params"])
        t0, times = prob["t_span"][0], prob["times"]
        print(f"{name}: {m} rtol={rtol:g} atol={atol:g} ...", flush=True)
        ys, st = chain(f, jac, prob["y0"], t0, times, m, rtol, atol)
        ys_l, st_l = chain(f, jac, prob["y0"], t0, times, m, 10 * rtol, 10 * atol)
        ys_2, st_2 = chain(f, jac, prob["y0"], t0, times, m2, rtol2, atol2)
        est, d2 = np.abs(ys - ys_l), np.abs(ys - ys_2)
        states = [dict(t=t, y=y.tolist(), err_est=e.tolist(), diff_second=d.tolist())
                  for t, y, e, d in zip(times, ys, est, d2)]
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(ys != 0, est / np.abs(ys), np.nan)
        entry = dict(
            equations=prob["equations"], params=prob["params"], y0=prob["y0"],
            t_span=prob["t_span"], times=times,
            reference=run_info(m, rtol, atol, st),
            accuracy=dict(
                loose=run_info(m, 10 * rtol, 10 * atol, st_l),
                second=run_info(m2, rtol2, atol2, st_2),
                max_err_est_abs=float(est.max()),
                max_err_est_rel=float(np.nanmax(rel)),  # component-wise, over all states
                max_diff_second_abs=float(d2.max()),
            ),
            states=states,
            final=states[-1],
        )
        extra_checks(name, prob, f, jac, ys, entry)
        out["problems"][name] = entry
        print(f"  final y = {ys[-1].tolist()}\n  nfev={st['nfev']} steps={st['nsteps']} "
              f"wall={st['wall_s']}s err_est max abs={est.max():.2e} "
              f"diff_second max abs={d2.max():.2e}", flush=True)

    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as fh:
        json.dump(out, fh, indent=1)
        fh.write("\n")
    print("wrote", os.path.normpath(OUT))


def extra_checks(name, prob, f, jac, ys, entry):
    """Problem-specific sanity checks, stored with the reference and asserted."""
    chk = {}
    if name == "arenstorf":
        # the orbit closes: y(T) = y0 exactly for the true solution; at T/2 it crosses the
        # y1 axis at a right angle: y2(T/2) = y1'(T/2) = 0
        closure = ys[-1] - np.array(prob["y0"])
        entry["final"]["y_exact"] = prob["y0"]
        chk["half_period_y2_and_y1dot"] = ys[1][[1, 2]].tolist()
        chk["closure_y_T_minus_y0"] = closure.tolist()
        chk["closure_max_abs"] = float(np.abs(closure).max())
        assert chk["closure_max_abs"] < 1e-8, chk
    elif name == "vanderpol":
        # the relaxation jumps (|y2| largest) should be far from every reference time
        sol = solve_ivp(f, prob["t_span"], prob["y0"], method="Radau", rtol=1e-8, atol=1e-11,
                        jac=jac, dense_output=False)
        t, y1 = sol.t, sol.y[0]
        jumps = t[1:][np.sign(y1[1:]) != np.sign(y1[:-1])]  # zero crossings of y1
        chk["jump_times_approx"] = [round(float(x), 3) for x in jumps]
        chk["min_distance_to_jump"] = float(min(abs(a - b) for a in prob["times"] for b in jumps))
        assert chk["min_distance_to_jump"] > 10, chk
        mu, ours = prob["params"]["mu"], ys[prob["times"].index(2000.0)]
        ours = np.array([ours[0], mu * ours[1]])
        chk["testset_vdpol_t2"] = dict(
            source="Test Set for IVP Solvers (Mazzia, Magherini), VDPOL solut(), scaled t = 2 "
                   "(= unscaled t = 2000; y2 compared as mu * y2)",
            testset=VDPOL_TESTSET_T2, ours_scaled=ours.tolist(),
            rel_diff=(np.abs(ours - VDPOL_TESTSET_T2) / np.abs(VDPOL_TESTSET_T2)).tolist())
    elif name == "robertson":
        defect = 1.0 - ys.sum(axis=1)
        chk["mass_defect_1_minus_sum"] = defect.tolist()
        chk["mass_defect_max_abs"] = float(np.abs(defect).max())
        assert chk["mass_defect_max_abs"] < 1e-10, chk
        # external check: continue the reference run from 4e10 to 1e11, compare with the test set
        m, rtol, atol = REF[name][0]
        y11, _ = chain(f, jac, ys[-1], prob["t_span"][1], [1e11], m, rtol, atol)
        ts = np.array(ROBER_TESTSET_1E11)
        chk["testset_t1e11"] = dict(
            source="Test Set for IVP Solvers (Mazzia, Magherini), ROBER solut(), t = 1e11",
            testset=ROBER_TESTSET_1E11, ours=y11[0].tolist(),
            rel_diff=(np.abs(y11[0] - ts) / ts).tolist())
    entry["checks"] = chk


if __name__ == "__main__":
    main()
