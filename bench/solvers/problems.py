"""The three ODE test problems shared by reference.py and scipy_side_by_side.py.

Each entry of PROBLEMS gives the definition that goes into tests/reference/solvers.json and
make(params) -> (f, jac): the right-hand side f(t, y) and its analytic Jacobian (None for the
non-stiff problem). Both read their constants from params, so the side-by-side script can build
them from the JSON it reads back.
"""

# Arenstorf: T and y0[3] to 30 digits as printed in Hairer-Norsett-Wanner I, eq. (0.1)-(0.2).
ARENSTORF_T = 17.0652165601579625588917206249


def arenstorf(p):
    mu = p["mu"]
    nu = 1.0 - mu  # mu' in HNW

    def f(t, y):
        y1, y2, v1, v2 = y.tolist()  # plain floats are faster than numpy scalars
        d1 = ((y1 + mu) ** 2 + y2 ** 2) ** 1.5
        d2 = ((y1 - nu) ** 2 + y2 ** 2) ** 1.5
        return [v1, v2,
                y1 + 2.0 * v2 - nu * (y1 + mu) / d1 - mu * (y1 - nu) / d2,
                y2 - 2.0 * v1 - nu * y2 / d1 - mu * y2 / d2]

    return f, None


def vanderpol(p):
    mu = p["mu"]

    def f(t, y):
        y1, y2 = y.tolist()
        return [y2, mu * ((1.0 - y1 * y1) * y2) - y1]

    def jac(t, y):
        y1, y2 = y.tolist()
        return [[0.0, 1.0], [-2.0 * mu * y1 * y2 - 1.0, mu * (1.0 - y1 * y1)]]

    return f, jac


def robertson(p):
    k1, k2, k3 = p["k1"], p["k2"], p["k3"]

    def f(t, y):
        y1, y2, y3 = y.tolist()
        r1, r2, r3 = k1 * y1, k2 * y2 * y3, k3 * y2 * y2
        return [-r1 + r2, r1 - r2 - r3, r3]

    def jac(t, y):
        y1, y2, y3 = y.tolist()
        return [[-k1, k2 * y3, k2 * y2],
                [k1, -k2 * y3 - 2.0 * k3 * y2, -k2 * y2],
                [0.0, 2.0 * k3 * y2, 0.0]]

    return f, jac


PROBLEMS = {
    "arenstorf": dict(
        make=arenstorf,
        equations="restricted three-body problem (HNW I, II.0, eq. 0.1), state [y1, y2, y1', y2']: "
                  "y1'' = y1 + 2 y2' - mu' (y1 + mu)/D1 - mu (y1 - mu')/D2; "
                  "y2'' = y2 - 2 y1' - mu' y2/D1 - mu y2/D2; "
                  "D1 = ((y1 + mu)^2 + y2^2)^(3/2), D2 = ((y1 - mu')^2 + y2^2)^(3/2), mu' = 1 - mu. "
                  "Periodic with period T: y(T) = y0 exactly.",
        params=dict(mu=0.012277471),
        y0=[0.994, 0.0, 0.0, -2.00158510637908252240537862224],
        t_span=[0.0, ARENSTORF_T],
        times=[ARENSTORF_T / 4, ARENSTORF_T / 2, 3 * ARENSTORF_T / 4, ARENSTORF_T],
    ),
    "vanderpol": dict(
        make=vanderpol,
        equations="unscaled Van der Pol: y1' = y2; y2' = mu ((1 - y1^2) y2) - y1. "
                  "(Hairer's test set uses the scaled form with eps = 1/mu^2 = 1e-6 and time t/mu; "
                  "this is NOT that form: here y2_unscaled = y2_scaled/mu, t_unscaled = mu t_scaled.)",
        params=dict(mu=1000.0),
        y0=[2.0, 0.0],
        t_span=[0.0, 3000.0],
        # all on slow branches, far (> 70 time units) from the relaxation jumps (t ~ 807, 1614, 2421)
        times=[1.0, 10.0, 100.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0],
    ),
    "robertson": dict(
        make=robertson,
        equations="Robertson chemical kinetics: y1' = -k1 y1 + k2 y2 y3; "
                  "y2' = k1 y1 - k2 y2 y3 - k3 y2^2; y3' = k3 y2^2. "
                  "Invariant: y1 + y2 + y3 = 1.",
        params=dict(k1=0.04, k2=1e4, k3=3e7),
        y0=[1.0, 0.0, 0.0],
        t_span=[0.0, 4e10],
        times=[float(f"4e{k}") for k in range(-1, 11)],  # 0.4, 4, 40, ..., 4e10
    ),
}
