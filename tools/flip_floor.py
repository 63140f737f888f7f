#!/usr/bin/env python3
"""The least altitude a vehicle can lose righting itself from upside down: a reference figure.

    flip_floor.py [configs/vehicles/firefly.yaml] [--no-lag] [--iterations 500]

Planar roll model of the vehicle file: a half-turn about body x from rest, inverted at hover
thrust, to level, at rest and not sinking. Each rotor's thrust command is piecewise constant over
20 ms, inside [f_min, f_max]; the delivered thrust follows the file's first-order lag (tau up /
tau down, exact exponential per 1 ms substep, as the simulator's motors); the pitch moment is
held at zero; yaw, drag and the horizontal motion are ignored. SLSQP (SciPy) maximises the
lowest altitude reached, with the Jacobians by batched forward differences. Prints the loss and
the optimal schedule (collective T, roll moment M, thrust per rotor). It is a local optimum from a
bang-bang start, so an upper bound on the floor; it only serves as the yardstick of
docs/experiments.md. Needs python3 with numpy, scipy and yaml (Debian: python3-scipy,
python3-yaml).
"""
import argparse
import math
import sys

import numpy as np
from scipy.optimize import minimize

from vehicle_yaml import load_vehicle

G = 9.81


def load(path):
    v = load_vehicle(path)
    return dict(m=v["m"], J=v["J"][0, 0], x=v["x"], y=v["y"], fmin=v["fmin"], fmax=v["fmax"],
                tu=v["tu"], td=v["td"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("vehicle", nargs="?", default="configs/vehicles/firefly.yaml")
    ap.add_argument("--no-lag", action="store_true", help="ideal rotors")
    ap.add_argument("--iterations", type=int, default=500)
    ap.add_argument("--duration", type=float, default=1.0, help="[s]")
    a = ap.parse_args()
    p = load(a.vehicle)
    m, J, x, y = p["m"], p["J"], p["x"], p["y"]
    n = len(x)
    tu, td = (0.0, 0.0) if a.no_lag else (p["tu"], p["td"])
    dt, sub = 0.02, 20
    h = dt / sub
    N = int(round(a.duration / dt))
    nv = n * N

    def sim(U):  # U: (B, N, n) commands; returns z per interval end (B, N) and final states
        B = U.shape[0]
        th = np.full(B, math.pi)  # angle of b3 from up
        w = np.zeros(B)
        z = np.zeros(B)
        vz = np.zeros(B)
        f = np.full((B, n), m * G / n)
        zs = np.zeros((B, N))
        for k in range(N):
            cmd = U[:, k, :]
            for _ in range(sub):
                if tu > 0.0 or td > 0.0:
                    tau = np.where(cmd > f, tu, td)
                    f = cmd + (f - cmd) * np.exp(-h / np.maximum(tau, 1e-12))
                else:
                    f = cmd
                w += h * (f @ y) / J
                th -= h * w
                vz += h * (f.sum(axis=1) * np.cos(th) / m - G)
                z += h * vz
            zs[:, k] = z
        return zs, th, w, vz

    eps = 1e-6
    memo = {}

    def evaluate(v):
        key = v.tobytes()
        if key not in memo:
            P = np.tile(v[:nv], (nv + 1, 1))
            P[1:] += eps * np.eye(nv)
            zs, th, w, vz = sim(P.reshape(nv + 1, N, n))
            fin = np.vstack([th, w, vz])
            memo.clear()
            memo[key] = (zs[0], fin[:, 0], (zs[1:] - zs[0]).T / eps,
                         (fin[:, 1:] - fin[:, :1]) / eps)
        return memo[key]

    def c_low(v):
        return evaluate(v)[0] - v[-1]

    def c_low_j(v):
        return np.hstack([evaluate(v)[2], -np.ones((N, 1))])

    def c_end(v):
        return evaluate(v)[1]

    def c_end_j(v):
        return np.hstack([evaluate(v)[3], np.zeros((3, 1))])

    pitch = np.zeros((N, nv + 1))  # sum x_i f_i = 0 per interval
    for k in range(N):
        pitch[k, k * n:(k + 1) * n] = x
    # Start: bang-bang half-turn with the +y rotors, then full thrust.
    alpha = p["fmax"] * y[y > 0].sum() / J
    t_half = math.sqrt(math.pi / alpha)
    U0 = np.zeros((N, n))
    for k in range(N):
        t = k * dt
        U0[k] = np.where(y > 0, p["fmax"], p["fmin"]) if t < t_half else (
            np.where(y < 0, p["fmax"], p["fmin"]) if t < 2 * t_half else 0.9 * p["fmax"])
    v0 = np.concatenate([U0.ravel(), [-3.0]])
    res = minimize(lambda v: -v[-1], v0, jac=lambda v: np.eye(1, nv + 1, nv).ravel() * -1.0,
                   method="SLSQP", bounds=[(p["fmin"], p["fmax"])] * nv + [(-20.0, 0.0)],
                   constraints=[{"type": "ineq", "fun": c_low, "jac": c_low_j},
                                {"type": "eq", "fun": c_end, "jac": c_end_j},
                                {"type": "eq", "fun": lambda v: pitch @ v, "jac": lambda v: pitch}],
                   options={"maxiter": a.iterations, "ftol": 1e-9})
    U = res.x[:nv].reshape(N, n)
    zs, th, w, vz = sim(U[None])
    lag = "no lag" if a.no_lag else f"lag {tu * 1e3:.1f} / {td * 1e3:.1f} ms"
    print(f"{a.vehicle} ({lag}): altitude loss {-zs.min():.3f} m "
          f"[{res.message}, {res.nit} iterations; end: angle {math.degrees(th[0]):.2f} deg, "
          f"rate {w[0]:.3f} rad/s, vz {vz[0]:.3f} m/s]")
    print(" t [s]   z [m]   T [N]  M [N m]  thrusts [N]")
    for k in range(N):
        print(f"{k * dt:5.2f} {zs[0, k]:7.3f} {U[k].sum():7.2f} {U[k] @ y:7.3f}  "
              + " ".join(f"{u:4.2f}" for u in U[k]))
    return 0 if res.success or res.status == 9 else 1


if __name__ == "__main__":
    sys.exit(main())
