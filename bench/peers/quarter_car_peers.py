#!/usr/bin/env python3
"""Quarter car in blocksim, bdsim and pathsim: same diagram, fixed-step RK4, h = 0.01 s, 20 s.

Each peer's diagram is built from the same primitive blocks as diagrams/quarter_car.yaml
(4 integrators, 5 sums, 5 gains, 1 step), so the comparison measures block-diagram overhead,
not a hand-written ODE. Times are the simulation call alone (imports and diagram construction
excluded), best of --repeats; the whole-process time (interpreter start, imports, building,
one run, exit) is measured separately with one child process per tool and repeat.

Run through run.sh, which makes the venv; see README.md for what is measured.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version as pkg_version

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
DIAGRAM = os.path.join(ROOT, "diagrams", "quarter_car.yaml")
DEFAULT_BLOCKSIM = os.path.join(ROOT, "target", "release", "blocksim")

# diagrams/quarter_car.yaml (read back from blocksim's summary.json and checked below)
P = dict(ms=430.0, mu=60.0, ks=30000.0, cs=3200.0, kt=200000.0, step_height=0.05, step_time=0.5)
H = 0.01
T_END = 20.0
N_STEPS = 2000


# --------------------------------------------------------------------------------------
# references: exact solution and two hand-written RK4 loops (one per step rule)
# --------------------------------------------------------------------------------------

def state_space():
    """x = [zs, vs, zu, vu]; x' = A x + B r, r = road height."""
    ms, mu, ks, cs, kt = P["ms"], P["mu"], P["ks"], P["cs"], P["kt"]
    A = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [-ks / ms, -cs / ms, ks / ms, cs / ms],
        [0.0, 0.0, 0.0, 1.0],
        [ks / mu, cs / mu, -(ks + kt) / mu, -cs / mu],
    ])
    B = np.array([0.0, 0.0, 0.0, kt / mu])
    return A, B


def exact(t, t0=None):
    """Exact response to the step r = step_height·1(t ≥ t0), t0 = step_time unless given,
    from rest: for t ≥ t0, x(t) = (I − e^{A(t−t0)}) x_ss with x_ss = −A⁻¹ B r = [r, 0, r, 0]."""
    from scipy.linalg import expm

    A, B = state_space()
    r = P["step_height"]
    t0 = P["step_time"] if t0 is None else t0
    x_ss = -np.linalg.solve(A, B * r)
    out = np.zeros((len(t), 4))
    for i, ti in enumerate(t):
        if ti >= t0 - 1e-12:
            out[i] = x_ss - expm(A * (ti - t0)) @ x_ss
    return out


def rk4_reference(rule):
    """Plain RK4 on x' = A x + B r(·).

    rule = "left-limit": r is held at its value at the start of each step (blocksim, pathsim).
    rule = "stage-time": r is evaluated at each stage time, r = after iff t_stage ≥ step_time
           (bdsim's STEP.output), so the last stage of the step that ends on step_time
           already sees the new value.
    """
    A, B = state_space()
    r_on, t_s = P["step_height"], P["step_time"]
    tol = 1e-9 * H

    def road(t):
        return r_on if t >= t_s - tol else 0.0

    x = np.zeros(4)
    out = np.zeros((N_STEPS + 1, 4))
    for n in range(N_STEPS):
        t = n * H
        if rule == "left-limit":
            r1 = r2 = r3 = r4 = road(t)
        else:
            r1, r2, r3, r4 = road(t), road(t + H / 2), road(t + H / 2), road(t + H)
        k1 = A @ x + B * r1
        k2 = A @ (x + H / 2 * k1) + B * r2
        k3 = A @ (x + H / 2 * k2) + B * r3
        k4 = A @ (x + H * k3) + B * r4
        x = x + H / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[n + 1] = x
    return out


# --------------------------------------------------------------------------------------
# blocksim
# --------------------------------------------------------------------------------------

def run_blocksim(exe, outdir, accelerate=False):
    """One `blocksim run` (with `--accelerate` if asked); returns (wall_s of the step loop,
    process wall time, t, X, summary)."""
    t0 = time.perf_counter()
    extra = ["--accelerate"] if accelerate else []
    subprocess.run([exe, "run", DIAGRAM, "--out", outdir, "--force", *extra], check=True,
                   stdout=subprocess.DEVNULL)
    proc = time.perf_counter() - t0
    with open(os.path.join(outdir, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(outdir, "signals.csv")) as f:
        rows = list(csv.reader(f))
    head = rows[0]
    data = np.array([[float(v) for v in row] for row in rows[1:]])
    cols = [head.index(c) for c in ("zs.out", "vs.out", "zu.out", "vu.out")]
    return summary["wall_s"], proc, data[:, 0], data[:, cols], summary


def blocksim_version(exe):
    out = subprocess.run([exe, "--version"], check=True, capture_output=True, text=True).stdout
    return out.split()[-1]


# --------------------------------------------------------------------------------------
# bdsim
# --------------------------------------------------------------------------------------

def make_rk4_solver():
    """A fixed-step classical RK4 as a scipy.integrate.OdeSolver, for bdsim (which integrates
    only through solve_ivp). The step is h; time is t_start + n·h (never accumulated), and the
    last step is shortened to land exactly on t_bound. bdsim passes max_step (and may pass
    other solve_ivp options); they are ignored."""
    from scipy.integrate import DenseOutput, OdeSolver

    class FixedRK4(OdeSolver):
        def __init__(self, fun, t0, y0, t_bound, vectorized=False, h=0.01, **_ignored):
            super().__init__(fun, t0, y0, t_bound, vectorized)
            self.h = float(h)
            self.t_start = float(t0)
            self.n_done = 0
            span = abs(t_bound - t0)
            n = round(span / self.h)
            # a grid that lands on t_bound (up to rounding) ends exactly on it
            self.n_total = n if abs(n * self.h - span) <= 1e-9 * self.h else None
            self.k = None

        def _step_impl(self):
            t, y, h = self.t, self.y, self.h * self.direction
            if self.n_total is not None:
                t_new = (self.t_bound if self.n_done + 1 >= self.n_total
                         else self.t_start + (self.n_done + 1) * h)
            else:
                t_new = self.t_start + (self.n_done + 1) * h
                if self.direction * (t_new - self.t_bound) > 0:
                    t_new = self.t_bound
            dt = t_new - t
            f = self.fun
            k1 = f(t, y)
            k2 = f(t + dt / 2, y + dt / 2 * k1)
            k3 = f(t + dt / 2, y + dt / 2 * k2)
            k4 = f(t + dt, y + dt * k3)
            self.k = (k1, k2, k3, k4, y, t, dt)
            self.y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            self.t = t_new
            self.n_done += 1
            return True, None

        def _dense_output_impl(self):
            # RK4's cubic continuous extension (used only when solve_ivp is given t_eval,
            # i.e. bdsim's run(dt=...); this script does not ask for it)
            k1, k2, k3, k4, y0, t0, dt = self.k

            class RK4Dense(DenseOutput):
                def _call_impl(self, t):
                    r = (np.atleast_1d(t) - t0) / dt
                    b1 = r - 3 * r**2 / 2 + 2 * r**3 / 3
                    b2 = r**2 - 2 * r**3 / 3
                    b4 = -r**2 / 2 + 2 * r**3 / 3
                    y = (y0[:, None] + dt * (np.outer(k1, b1) + np.outer(k2 + k3, b2)
                                              + np.outer(k4, b4)))
                    return y if np.ndim(t) else y[:, 0]

            return RK4Dense(t0, t0 + dt)

    return FixedRK4


def bdsim_build():
    import bdsim

    sim = bdsim.BDSim(banner=False, sysargs=False, graphics=False, animation=False,
                      progress=False, quiet=True, toolboxes=False)
    bd = sim.blockdiagram()
    ms, mu, ks, cs, kt = P["ms"], P["mu"], P["ks"], P["cs"], P["kt"]

    road = bd.STEP(T=P["step_time"], off=0.0, on=P["step_height"], name="road")
    zs = bd.INTEGRATOR(x0=0.0, name="zs")
    vs = bd.INTEGRATOR(x0=0.0, name="vs")
    zu = bd.INTEGRATOR(x0=0.0, name="zu")
    vu = bd.INTEGRATOR(x0=0.0, name="vu")
    deflection = bd.SUM("+-", name="deflection")
    rate = bd.SUM("+-", name="rate")
    spring = bd.GAIN(ks, name="spring")
    damper = bd.GAIN(cs, name="damper")
    f_susp = bd.SUM("++", name="f_susp")
    tire_defl = bd.SUM("+-", name="tire_defl")
    tire = bd.GAIN(kt, name="tire")
    f_wheel = bd.SUM("+-", name="f_wheel")
    acc_s = bd.GAIN(-1 / ms, name="acc_s")
    acc_u = bd.GAIN(1 / mu, name="acc_u")

    c = bd.connect
    c(zs, deflection[0]); c(zu, deflection[1])
    c(vs, rate[0]); c(vu, rate[1])
    c(deflection, spring); c(rate, damper)
    c(spring, f_susp[0]); c(damper, f_susp[1])
    c(zu, tire_defl[0]); c(road, tire_defl[1])
    c(tire_defl, tire)
    c(f_susp, f_wheel[0]); c(tire, f_wheel[1])
    c(f_susp, acc_s); c(f_wheel, acc_u)
    c(acc_s, vs); c(vs, zs)
    c(acc_u, vu); c(vu, zu)
    bd.compile(report=False, verbose=False)
    return sim, bd


def bdsim_simulate(sim, bd, solver):
    t0 = time.perf_counter()
    out = sim.run(bd, T=T_END, solver_args={"method": solver, "h": H})
    wall = time.perf_counter() - t0
    names = [str(n).split(":")[0] for n in out.xnames]  # 'zs:x_0', ...
    cols = [names.index(b) for b in ("zs", "vs", "zu", "vu")]
    return wall, np.asarray(out.t), np.asarray(out.x)[:, cols], out


# --------------------------------------------------------------------------------------
# pathsim
# --------------------------------------------------------------------------------------

def pathsim_build():
    from pathsim import Connection, Simulation
    from pathsim.blocks import Adder, Amplifier, Integrator, Scope, StepSource
    from pathsim.solvers import RK4

    ms, mu, ks, cs, kt = P["ms"], P["mu"], P["ks"], P["cs"], P["kt"]
    road = StepSource(amplitude=P["step_height"], tau=P["step_time"])
    zs, vs, zu, vu = Integrator(0.0), Integrator(0.0), Integrator(0.0), Integrator(0.0)
    deflection, rate = Adder("+-"), Adder("+-")
    spring, damper = Amplifier(ks), Amplifier(cs)
    f_susp, tire_defl, f_wheel = Adder("++"), Adder("+-"), Adder("+-")
    tire = Amplifier(kt)
    acc_s, acc_u = Amplifier(-1 / ms), Amplifier(1 / mu)
    scope = Scope(labels=["zs", "vs", "zu", "vu"])

    blocks = [road, zs, vs, zu, vu, deflection, rate, spring, damper, f_susp, tire_defl,
              tire, f_wheel, acc_s, acc_u, scope]
    connections = [
        Connection(zs, deflection[0], scope[0]),
        Connection(zu, deflection[1], tire_defl[0], scope[2]),
        Connection(vs, rate[0], zs, scope[1]),
        Connection(vu, rate[1], zu, scope[3]),
        Connection(deflection, spring),
        Connection(rate, damper),
        Connection(spring, f_susp[0]),
        Connection(damper, f_susp[1]),
        Connection(road, tire_defl[1]),
        Connection(tire_defl, tire),
        Connection(f_susp, f_wheel[0], acc_s),
        Connection(tire, f_wheel[1]),
        Connection(f_wheel, acc_u),
        Connection(acc_s, vs),
        Connection(acc_u, vu),
    ]
    sim = Simulation(blocks, connections, dt=H, Solver=RK4, log=False)
    return sim, scope


def pathsim_simulate(sim, scope):
    t0 = time.perf_counter()
    sim.run(T_END, adaptive=False)
    wall = time.perf_counter() - t0
    t, data = scope.read()
    return wall, np.asarray(t), np.asarray(data).T


# --------------------------------------------------------------------------------------
# driver
# --------------------------------------------------------------------------------------

def single(tool):
    """Child process for the whole-process time: import, build, one run, exit."""
    if tool == "bdsim":
        sim, bd = bdsim_build()
        bdsim_simulate(sim, bd, make_rk4_solver())
    elif tool == "pathsim":
        sim, scope = pathsim_build()
        pathsim_simulate(sim, scope)
    else:
        raise SystemExit(f"unknown tool {tool}")


def process_time(argv, repeats):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t0)
    return best


def check_grid(name, t):
    if len(t) != N_STEPS + 1 or np.max(np.abs(t - H * np.arange(N_STEPS + 1))) > 1e-9:
        raise SystemExit(f"{name}: {len(t)} samples, not the {N_STEPS + 1}-point grid 0:{H}:{T_END}")


def dev(a, b):
    """max over the run of |zs − zs'| and |zu − zu'| (columns 0 and 2)."""
    return float(np.max(np.abs(a[:, [0, 2]] - b[:, [0, 2]])))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="repeats per timing (best is kept)")
    ap.add_argument("--blocksim", default=DEFAULT_BLOCKSIM, help="blocksim binary")
    ap.add_argument("--json", help="also write the results here")
    ap.add_argument("--single", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.single:
        single(args.single)
        return

    results = []

    # --- blocksim ---------------------------------------------------------------------
    exe = args.blocksim
    with tempfile.TemporaryDirectory(prefix="qc_peers_") as tmp:
        walls, procs = [], []
        for _ in range(args.repeats):
            w, pr, t_b, X_b, summary = run_blocksim(exe, tmp)
            walls.append(w)
            procs.append(pr)
    for k, v in P.items():
        if summary["parameters"][k] != v:
            raise SystemExit(f"diagram parameter {k} = {summary['parameters'][k]}, script has {v}")
    if (summary["solver"], summary["dt"], summary["t_end"]) != ("rk4", H, T_END):
        raise SystemExit("diagram solver settings differ from rk4, 0.01, 20")
    check_grid("blocksim", t_b)
    t_grid = H * np.arange(N_STEPS + 1)
    X_exact = exact(t_grid)
    bs_wall = min(walls)
    results.append(dict(tool="blocksim", version=blocksim_version(exe), sim_s=bs_wall,
                        process_s=min(procs), dev_blocksim=0.0, dev_exact=dev(X_b, X_exact)))

    # --- blocksim --accelerate (compiled once, then from its cache) --------------------
    with tempfile.TemporaryDirectory(prefix="qc_peers_fast_") as tmp:
        walls, procs = [], []
        for _ in range(args.repeats):
            w, pr, t_a, X_a, fast_summary = run_blocksim(exe, tmp, accelerate=True)
            walls.append(w)
            procs.append(pr)
    if "compiled" not in fast_summary.get("accelerate", {}):
        raise SystemExit(f"blocksim --accelerate ran interpreted: {fast_summary.get('accelerate')}")
    if not np.array_equal(X_a, X_b):
        raise SystemExit("blocksim --accelerate differs from blocksim")
    fast_wall = min(walls)
    results.append(dict(tool="blocksim --accelerate", version=blocksim_version(exe),
                        sim_s=fast_wall, process_s=min(procs), dev_blocksim=dev(X_a, X_b),
                        dev_exact=dev(X_a, X_exact)))

    # --- bdsim ------------------------------------------------------------------------
    solver = make_rk4_solver()
    walls = []
    for _ in range(args.repeats):
        sim, bd = bdsim_build()
        w, t_d, X_d, out = bdsim_simulate(sim, bd, solver)
        walls.append(w)
    check_grid("bdsim", t_d)
    ydot_calls = out[".stats"]["ydot_calls"] if ".stats" in out else None
    results.append(dict(tool="bdsim", version=pkg_version("bdsim"), sim_s=min(walls),
                        process_s=process_time([sys.executable, __file__, "--single", "bdsim"],
                                               args.repeats),
                        dev_blocksim=dev(X_d, X_b), dev_exact=dev(X_d, X_exact),
                        rhs_evaluations=ydot_calls))

    # --- pathsim ----------------------------------------------------------------------
    walls = []
    for _ in range(args.repeats):
        sim, scope = pathsim_build()
        w, t_p, X_p = pathsim_simulate(sim, scope)
        walls.append(w)
    check_grid("pathsim", t_p)
    results.append(dict(tool="pathsim", version=pkg_version("pathsim"), sim_s=min(walls),
                        process_s=process_time([sys.executable, __file__, "--single", "pathsim"],
                                               args.repeats),
                        dev_blocksim=dev(X_p, X_b), dev_exact=dev(X_p, X_exact)))

    # --- references -------------------------------------------------------------------
    X_ll = rk4_reference("left-limit")
    X_st = rk4_reference("stage-time")
    refs = {
        "hand RK4, left-limit step vs blocksim": dev(X_ll, X_b),
        "hand RK4, left-limit step vs pathsim": dev(X_ll, X_p),
        "hand RK4, stage-time step vs bdsim": dev(X_st, X_d),
        "hand RK4, left-limit step vs exact": dev(X_ll, X_exact),
        "hand RK4, stage-time step vs exact": dev(X_st, X_exact),
        # the stage-time rule gives the last pre-step RK4 step k4 (weight 1/6) on the new
        # value: close to a step h/6 early
        "exact with the step at step_time − h/6 vs bdsim":
            dev(exact(t_grid, P["step_time"] - H / 6), X_d),
    }
    i_bd = int(np.argmax(np.max(np.abs(X_d[:, [0, 2]] - X_b[:, [0, 2]]), axis=1)))

    # --- report -----------------------------------------------------------------------
    print(f"quarter car, fixed-step RK4, h = {H} s, {T_END:g} s ({N_STEPS} steps); "
          f"best of {args.repeats}; python {sys.version.split()[0]}, numpy {np.__version__}, "
          f"scipy {pkg_version('scipy')}")
    print()
    hdr = ("tool", "version", "sim wall (s)", "ratio", "process (s)",
           "max dev vs blocksim (m)", "max dev vs exact (m)")
    rows = [(r["tool"], r["version"], f"{r['sim_s']:.4g}", f"{r['sim_s'] / bs_wall:.3g}x"
             if r["tool"] != "blocksim" else "1x", f"{r['process_s']:.3g}",
             f"{r['dev_blocksim']:.2e}", f"{r['dev_exact']:.2e}") for r in results]
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(hdr)]
    print("| " + " | ".join(h.ljust(w) for h, w in zip(hdr, widths)) + " |")
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for row in rows:
        print("| " + " | ".join(c.ljust(w) for c, w in zip(row, widths)) + " |")
    print()
    print("deviation = max over t of |zs − zs'| and |zu − zu'|; ratio = sim wall / blocksim's "
          "wall_s (step loop alone)")
    for k, v in refs.items():
        print(f"  {k}: {v:.2e}")
    print(f"  bdsim's largest deviation from blocksim is at t = {t_grid[i_bd]:.2f} s")
    for r in results:
        if r["tool"] in ("bdsim", "pathsim"):
            print(f"  {r['tool']} / blocksim --accelerate: {r['sim_s'] / fast_wall:.0f}x")
    if ydot_calls is not None:
        print(f"  bdsim right-hand-side evaluations: {ydot_calls} (4 per step = {4 * N_STEPS})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(dict(results=results, references=refs), f, indent=2)


if __name__ == "__main__":
    main()
