#!/usr/bin/env python3
"""The least altitude a vehicle can lose recovering from one sweep case: a 3-D reference figure.

    recovery_floor.py [configs/vehicles/firefly.yaml] --quat W X Y Z [--omega WX WY WZ]
    recovery_floor.py [vehicle] --sweep-csv out/exp/attitude_sweep/nmpc/sweep.csv --case 5
        [--duration 2.0] [--dt 0.02] [--iterations 300] [--max-time 600] [--phase1 60]
        [--no-lag] [--start-altitude 5] [-v]

Rigid-body model of the vehicle file (docs/conventions.md: world z up, b3 along the thrust),
started from hover thrust (m g / n per rotor), zero velocity, the given attitude (quaternion
w x y z, body to world) and body rate [rad/s]. Each rotor's thrust command is piecewise constant
over --dt (20 ms), inside [f_min, f_max]; the delivered thrust follows the file's first-order
lag (tau up / tau down, exact exponential per 1 ms substep, as the simulator's motors); the
moments are r_i x f_i b3 plus the drag torque -k_m f (ccw) / +k_m f (cw) about b3, with
J w_dot = M - w x J w and R <- R exp(w^ h) (Rodrigues) per substep. Only the third row of R
(e3 in body coordinates) is integrated: it is all the altitude sees, and the update is the same
rotation. Yaw is free; rotor drag and the horizontal motion are ignored; g = 9.81. SLSQP (SciPy)
maximises the lowest altitude reached (at the command-interval ends), subject to: at the end of
the horizon b3 within 10 deg of up, |w| <= 0.5 rad/s (--yaw-free-end: |(w_x, w_y)| <= 0.5 rad/s,
the spin about b3 braked later, level) and v_z >= 0; Jacobians by batched forward
differences. The start is the best of a few runs of a simple feedback law (brake the rate, turn
b3 up, then thrust against the sink); if it misses the end conditions (fast spins), a bounded
least-squares phase first drives the end state to level and at rest. Prints the loss, the
end-constraint violation (in cos tilt, (rad/s)^2 and m/s), the solver message and a 0.1 s
history.

The result is a local optimum, hence an upper bound on the true floor: "floor > 5 m" from this
tool is evidence that a case is physically unrecoverable from a 5 m hover, not a proof; a floor
below 5 m is a proof, within this model (the schedule exists). The tool reports the best
trajectory it evaluated that meets the end constraints (violation < 1e-4) and says honestly
whether SLSQP converged or was stopped (--iterations, --max-time). Exit 0 if the reported
trajectory meets the end constraints, 1 otherwise. A large yaw rate needs a longer --duration
or --yaw-free-end: the drag torque alone brakes only ~7 rad/s^2 on the Firefly (the tool prints
the time); a sweep case only has to be level and still by the end of its 10 s window. Needs
python3 with numpy, scipy and yaml (Debian: python3-scipy, python3-yaml).
"""
import argparse
import csv
import itertools
import math
import sys
import time

import numpy as np
from scipy.optimize import least_squares, linprog, minimize

from vehicle_yaml import load_vehicle

G = 9.81
LEVEL = math.cos(math.radians(10.0))  # end: b3.z >= cos 10 deg
RATE = 0.5  # end: |w| <= 0.5 rad/s
TOL = 1e-4  # end-constraint violation accepted as met


def load(path):
    v = load_vehicle(path)
    x, y, sg = v["x"], v["y"], v["spin"]
    # Allocation rows [T; Mx; My; Mz], column i = (1, y_i, -x_i, -sigma_i k_m), sigma = +1 ccw.
    A = np.vstack([np.ones_like(x), y, -x, -sg * v["km"]])
    return dict(m=v["m"], J=v["J"], A=A, fmin=v["fmin"], fmax=v["fmax"], tu=v["tu"], td=v["td"])


def quat_to_R(q):
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def sweep_case(path, index):
    with open(path) as f:
        for row in csv.DictReader(f):
            if int(row["index"]) == index:
                q = [float(row[k]) for k in ("q_w", "q_x", "q_y", "q_z")]
                w = [float(row[k]) for k in ("omega_x_rad_s", "omega_y_rad_s", "omega_z_rad_s")]
                return q, w, row
    raise SystemExit(f"{path}: no row with index {index}")


def box_lsq(A, b, lo, hi):
    """Least squares A f = b with lo <= f <= hi, by fixing violated entries at their bound
    (a small active set, good enough for a starting guess), minimum norm in the rest."""
    n = A.shape[1]
    f = np.full(n, 0.5 * (lo + hi))
    free = np.ones(n, dtype=bool)
    for _ in range(n):
        r = b - A[:, ~free] @ f[~free]
        f[free] = np.linalg.lstsq(A[:, free], r, rcond=None)[0]
        bad = free & ((f < lo) | (f > hi))
        if not bad.any():
            break
        f[bad] = np.clip(f[bad], lo, hi)
        free &= ~bad
    return np.clip(f, lo, hi)


def cross(a, b):
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("vehicle", nargs="?", default="configs/vehicles/firefly.yaml")
    ap.add_argument("--quat", type=float, nargs=4, metavar=("W", "X", "Y", "Z"),
                    help="initial attitude, body to world")
    ap.add_argument("--omega", type=float, nargs=3, metavar=("WX", "WY", "WZ"),
                    help="initial body rate [rad/s] (default 0)")
    ap.add_argument("--sweep-csv", help="take the initial condition from this sweep.csv")
    ap.add_argument("--case", type=int, help="row index in --sweep-csv")
    ap.add_argument("--no-lag", action="store_true", help="ideal rotors")
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--duration", type=float, default=2.0, help="horizon T [s]")
    ap.add_argument("--dt", type=float, default=0.02, help="command interval [s]")
    ap.add_argument("--phase1", type=int, default=60,
                    help="evaluations of the least-squares phase when the start misses the end "
                    "conditions (0: none)")
    ap.add_argument("--max-time", type=float, default=600.0,
                    help="stop SLSQP after this many seconds of run time")
    ap.add_argument("-v", "--verbose", action="store_true", help="progress every 10 iterations")
    ap.add_argument("--start-altitude", type=float, default=5.0, help="hover altitude [m]")
    ap.add_argument("--save", metavar="CSV",
                    help="write the reported schedule here: per command interval the state at "
                    "its start (altitude, world up in body axes, body rate, delivered thrusts) "
                    "and its commands")
    ap.add_argument("--yaw-free-end", action="store_true",
                    help="end condition on the roll/pitch rate only: the spin about b3 is left "
                    "to be braked afterwards, level, at the hover collective (the tool prints "
                    "how long that takes)")
    a = ap.parse_args()
    row = None
    if a.sweep_csv is not None:
        if a.case is None or a.quat is not None or a.omega is not None:
            ap.error("--sweep-csv needs --case and excludes --quat / --omega")
        q, w0, row = sweep_case(a.sweep_csv, a.case)
    elif a.quat is None:
        ap.error("give --quat (and --omega) or --sweep-csv with --case")
    else:
        q, w0 = a.quat, a.omega if a.omega is not None else [0.0, 0.0, 0.0]
    p = load(a.vehicle)
    m, J, A = p["m"], p["J"], p["A"]
    Jinv = np.linalg.inv(J)
    Am = A[1:].T  # (n, 3): moments from thrusts
    n = A.shape[1]
    fmin, fmax = p["fmin"], p["fmax"]
    tu, td = (0.0, 0.0) if a.no_lag else (p["tu"], p["td"])
    dt = a.dt
    sub = max(1, int(round(dt / 0.001)))
    h = dt / sub
    N = int(round(a.duration / dt))
    nv = n * N
    # The body-rate components of the end state (sz, w, vz) the end condition bounds.
    W = slice(1, 3) if a.yaw_free_end else slice(1, 4)
    eu = math.exp(-h / tu) if tu > 0.0 else 0.0
    ed = math.exp(-h / td) if td > 0.0 else 0.0
    R0 = quat_to_R(q)
    s0 = R0[2].copy()  # e3 in body coordinates = third row of R
    w0 = np.array(w0, dtype=float)

    def step(s, w, z, vz, f, cmd, zlow=None):
        """One command interval, in place on (B, .) arrays; zlow: running minimum of z."""
        for _ in range(sub):
            f[:] = cmd + (f - cmd) * np.where(cmd > f, eu, ed)
            Jw = w @ J.T
            w += h * ((f @ Am - cross(w, Jw)) @ Jinv.T)
            phi = h * w  # R <- R exp(phi^)  =>  e3_B <- exp(-phi^) e3_B
            th = np.sqrt((phi * phi).sum(axis=1))
            ok = th > 1e-12
            ths = np.where(ok, th, 1.0)
            ca = np.cos(th)
            sa = np.where(ok, np.sin(ths) / ths, 1.0)
            cb = np.where(ok, (1.0 - ca) / (ths * ths), 0.5)
            s[:] = (s * ca[:, None] - sa[:, None] * cross(phi, s)
                    + (cb * (phi * s).sum(axis=1))[:, None] * phi)
            vz += h * (f.sum(axis=1) * s[:, 2] / m - G)
            z += h * vz
            if zlow is not None:
                np.minimum(zlow, z, out=zlow)

    Jl, Jil, Aml = J.tolist(), Jinv.tolist(), Am.tolist()

    def step1(st, cmd, zlow=None):
        """step() for one trajectory in plain floats (NumPy's per-call cost dominates there);
        st = [s (3), w (3), z, vz, f (n)] as lists, updated in place."""
        s, w, f = st[0], st[1], st[4]
        z, vz = st[2], st[3]
        for _ in range(sub):
            for i in range(n):
                c = cmd[i]
                f[i] = c + (f[i] - c) * (eu if c > f[i] else ed)
            M = [sum(f[i] * Aml[i][j] for i in range(n)) for j in range(3)]
            Jw = [Jl[j][0] * w[0] + Jl[j][1] * w[1] + Jl[j][2] * w[2] for j in range(3)]
            r = [M[0] - (w[1] * Jw[2] - w[2] * Jw[1]), M[1] - (w[2] * Jw[0] - w[0] * Jw[2]),
                 M[2] - (w[0] * Jw[1] - w[1] * Jw[0])]
            for j in range(3):
                w[j] += h * (Jil[j][0] * r[0] + Jil[j][1] * r[1] + Jil[j][2] * r[2])
            p0, p1, p2 = h * w[0], h * w[1], h * w[2]
            th = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
            ca = math.cos(th)
            if th > 1e-12:
                sa, cb = math.sin(th) / th, (1.0 - ca) / (th * th)
            else:
                sa, cb = 1.0, 0.5
            s0_, s1_, s2_ = s
            d = cb * (p0 * s0_ + p1 * s1_ + p2 * s2_)
            s[0] = s0_ * ca - sa * (p1 * s2_ - p2 * s1_) + d * p0
            s[1] = s1_ * ca - sa * (p2 * s0_ - p0 * s2_) + d * p1
            s[2] = s2_ * ca - sa * (p0 * s1_ - p1 * s0_) + d * p2
            vz += h * (sum(f) * s[2] / m - G)
            z += h * vz
            if zlow is not None and z < zlow[0]:
                zlow[0] = z
        st[2], st[3] = z, vz

    def init1():
        return [s0.tolist(), w0.tolist(), 0.0, 0.0, [m * G / n] * n]

    def init(B):
        return (np.tile(s0, (B, 1)), np.tile(w0, (B, 1)), np.zeros(B), np.zeros(B),
                np.full((B, n), m * G / n))

    def sim_one(U, record=False, rows=None):
        """Nominal run of U (N, n): z per interval end and end state (sz, w, vz); rows: a list
        that gets the state at every interval start and the command of that interval."""
        st = init1()
        zs = np.zeros(N)
        hist = [(0.0, 0.0, 0.0, st[0][2], math.hypot(*st[1]), sum(st[4]), 0.0)]
        zlow = [0.0]
        Ul = U.tolist()
        for k in range(N):
            if rows is not None:
                rows.append([k * dt, st[2], st[3], *st[0], *st[1], *st[4], *Ul[k]])
            step1(st, Ul[k], zlow if record else None)
            zs[k] = st[2]
            if record:
                hist.append(((k + 1) * dt, st[2], st[3], st[0][2], math.hypot(*st[1]),
                             sum(Ul[k]), zlow[0]))
        return zs, np.array([st[0][2], *st[1], st[3]]), hist

    def sim_jac(U, eps=1e-6):
        """Nominal plus one forward perturbation per command, all in one batch. The rows of
        interval k's perturbations join the batch at interval k (before, they equal row 0)."""
        B = nv + 1
        s, w, z, vz, f = init(B)
        zs = np.zeros((B, N))
        pert = eps * np.eye(n)
        for k in range(N):
            nb = 1 + n * (k + 1)
            lo = 1 + n * k
            for arr in (s, w, z, vz, f):
                arr[lo:nb] = arr[0]
            cmd = np.tile(U[k], (nb, 1))
            cmd[lo:nb] += pert
            step(s[:nb], w[:nb], z[:nb], vz[:nb], f[:nb], cmd)
            zs[:nb, k] = z[:nb]
            zs[nb:, k] = z[0]
        fin = np.hstack([s[:, 2:3], w, vz[:, None]])  # (B, 5)
        return zs[0], fin[0], (zs[1:] - zs[0]).T / eps, (fin[1:] - fin[0]).T / eps

    def end_con(fin):  # >= 0 when met
        sz, w, vz = fin[0], fin[W], fin[4]
        return np.array([sz - LEVEL, RATE ** 2 - w @ w, vz])

    def end_jac(fin, dfin):  # dfin (5, nv)
        w = fin[W]
        return np.vstack([dfin[0], -2.0 * (w @ dfin[W]), dfin[4]])

    def violation(fin):
        c = end_con(fin)
        return max(0.0, -c[0], -c[1], -c[2])

    # ---------------------------------------------------------------- starting guess
    Jxy = np.diag(J)[:2]
    alpha_max = min(np.maximum(A[1:3], 0).sum(axis=1).min() * fmax / Jxy.max(), 200.0)

    Mmax = np.maximum(A[1:], 0).sum(axis=1) * fmax  # largest moment about each axis

    def feedback(kp, frac, kd, kv, wyaw, gyro, axis0):
        """Brake the rate towards a rate that turns b3 up (bang-bang limited), then hold the
        thrust against the sink; weighted bounded least squares for the rotor commands."""
        st = init1()
        U = np.zeros((N, n))
        for k in range(N):
            u, wk, vzk = st[0], np.array(st[1]), st[3]
            e = np.array([-u[1], u[0], 0.0])
            en = np.linalg.norm(e)
            ang = math.atan2(en, u[2])
            axis = e / en if en > 1e-6 else (axis0 if u[2] < 0 else np.zeros(3))
            # bang-bang limited, and slow enough that turning it with the yaw rate is possible
            wdes = axis * min(kp * ang, math.sqrt(2.0 * frac * alpha_max * ang),
                              frac * alpha_max / max(abs(wk[2]), 1e-3) if gyro else np.inf)
            # wdes turns with the body (d/dt wdes = -w x wdes in body axes): feed it forward
            if gyro:
                M = J @ (kd * (wdes - wk) - np.cross(wk, wdes)) + np.cross(wk, J @ wk)
            else:  # drive the angular momentum (d/dt of R J w is R M: no gyroscopic term)
                M = kd * (J @ (wdes - wk))
            M = np.clip(M, -Mmax, Mmax)
            if u[2] > 0.2:
                T, wT = min(m * (G - kv * vzk) / u[2], n * fmax), 1.0
            else:
                T, wT = 0.0, 0.05
            W = np.array([wT, 20.0, 20.0, wyaw])
            U[k] = box_lsq(W[:, None] * A, W * np.array([T, *M]), fmin, fmax)
            step1(st, U[k].tolist())
        return U

    t0 = time.time()
    best = None
    for kp in (4.0, 8.0):
        for frac in (0.3, 0.6):
            for kd in (15.0, 30.0):
                for kv in (3.0, 8.0):
                    for wyaw, gyro, axis0 in itertools.product(
                            (1.0, 6.0, 30.0), (True, False),
                            (np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))):
                        if abs(s0[2]) < 1.0 - 1e-9 and axis0[1] > 0:
                            continue  # the axis only matters exactly upside down
                        U = feedback(kp, frac, kd, kv, wyaw, gyro, axis0)
                        zs, fin, _ = sim_one(U)
                        viol = violation(fin)
                        key = (viol > 1e-3, viol if viol > 1e-3 else -zs.min())
                        if best is None or key < best[0]:
                            best = (key, U, (kp, frac, kd, kv, wyaw, gyro))
    U0 = best[1]
    zs0, fin0, _ = sim_one(U0)
    print(f"start: feedback law kp {best[2][0]:g}, alpha {best[2][1]:g} x {alpha_max:.0f} "
          f"rad/s^2, kd {best[2][2]:g}, kv {best[2][3]:g}, yaw weight {best[2][4]:g}, "
          f"{'gyroscopic term cancelled' if best[2][5] else 'momentum damping'}: loss {-min(0.0, zs0.min()):.3f} m, "
          f"end violation {violation(fin0):.2e} ({time.time() - t0:.1f} s)")
    sys.stdout.flush()

    memo_v, memo_j = {}, {}
    feas = {"z": -np.inf, "v": None}

    def value(v):
        key = v.tobytes()
        if key not in memo_v:
            zs, fin, _ = sim_one(v[:nv].reshape(N, n))
            memo_v.clear()
            memo_v[key] = (zs, fin)
            if violation(fin) < TOL and min(0.0, zs.min()) > feas["z"]:
                feas["z"], feas["v"] = min(0.0, zs.min()), v.copy()
        return memo_v[key]

    # ---------------------------------------------------------------- phase 1
    # From a start that misses the end conditions (fast spins), SLSQP tends to wander; first
    # drive the end state to level and at rest by bounded least squares (a little weight on
    # the altitude keeps the loss sensible), then maximise the lowest altitude from there.
    def residual(fin, zs):
        return np.concatenate([[4.0 * (1.0 - fin[0])], fin[W], [min(fin[4], 0.0)],
                               0.05 * np.minimum(zs, 0.0)])

    def residual_jac(u):
        zs, fin, dz, dfin = sim_jac(u.reshape(N, n))
        dvz = dfin[4] if fin[4] < 0.0 else np.zeros(nv)
        return np.vstack([-4.0 * dfin[0], dfin[W], dvz,
                          0.05 * np.where((zs < 0.0)[:, None], dz, 0.0)])

    if violation(fin0) > TOL and a.phase1 > 0:
        t1 = time.time()
        ls = least_squares(lambda u: residual(*value(np.append(u, 0.0))[::-1]),
                           U0.ravel(), jac=residual_jac, bounds=(fmin, fmax), method="trf",
                           max_nfev=a.phase1)
        U1 = np.clip(ls.x.reshape(N, n), fmin, fmax)
        zs1, fin1, _ = sim_one(U1)
        print(f"phase 1 (least squares to the end conditions, {ls.nfev} evaluations, "
              f"{time.time() - t1:.0f} s): loss {-min(0.0, zs1.min()):.3f} m, end violation "
              f"{violation(fin1):.2e} (tilt {math.degrees(math.acos(max(-1.0, min(1.0, fin1[0])))):.1f} deg,"
              f" omega {np.round(fin1[1:4], 2)} rad/s, vz {fin1[4]:.2f} m/s)", flush=True)
        if violation(fin1) < violation(fin0):
            U0, zs0, fin0 = U1, zs1, fin1

    # ---------------------------------------------------------------- optimisation
    def jac(v):
        key = v.tobytes()
        if key not in memo_j:
            zs, fin, dz, dfin = sim_jac(v[:nv].reshape(N, n))
            memo_j.clear()
            memo_j[key] = (dz, end_jac(fin, dfin))
        return memo_j[key]

    zero = np.zeros((3, 1))
    cons = [{"type": "ineq", "fun": lambda v: value(v)[0] - v[-1],
             "jac": lambda v: np.hstack([jac(v)[0], -np.ones((N, 1))])},
            {"type": "ineq", "fun": lambda v: end_con(value(v)[1]),
             "jac": lambda v: np.hstack([jac(v)[1], zero])}]
    v0 = np.concatenate([U0.ravel(), [min(0.0, zs0.min()) - 1e-3]])
    value(v0)
    t1 = time.time()
    it = [0]

    class TimeUp(Exception):
        def __init__(self, v):
            self.res = argparse.Namespace(x=v, success=False, status=-1, nit=it[0],
                                          message=f"stopped at the time limit ({a.max_time:g} s)")

    def progress(v):
        it[0] += 1
        if time.time() - t0 > a.max_time:
            raise TimeUp(v.copy())
        if a.verbose and it[0] % 10 == 0:
            zs, fin = value(v)
            print(f"  iteration {it[0]}: loss {-min(0.0, zs.min()):.3f} m, end violation "
                  f"{violation(fin):.2e}, best feasible loss {-feas['z']:.3f} m "
                  f"({time.time() - t1:.0f} s)", flush=True)

    try:
        res = minimize(lambda v: -v[-1], v0, jac=lambda v: -np.eye(1, nv + 1, nv).ravel(),
                       method="SLSQP", bounds=[(fmin, fmax)] * nv + [(-100.0, 0.0)],
                       constraints=cons, callback=progress,
                       options={"maxiter": a.iterations, "ftol": 1e-8})
    except TimeUp as e:
        res = e.res
    t_opt = time.time() - t1
    zs_r, fin_r = value(res.x)
    viol_r = violation(fin_r)
    if viol_r < TOL and min(0.0, zs_r.min()) >= feas["z"]:
        v_rep, src = res.x, "SLSQP's final iterate"
    elif feas["v"] is not None:
        v_rep, src = feas["v"], "best feasible iterate seen (SLSQP's final one is worse)"
    else:
        v_rep, src = res.x, "SLSQP's final iterate, INFEASIBLE"
    U = np.clip(v_rep[:nv].reshape(N, n), fmin, fmax)
    rows = []
    zs, fin, hist = sim_one(U, record=True, rows=rows)
    if a.save:
        with open(a.save, "w", newline="") as fh:
            wr = csv.writer(fh)
            wr.writerow(["t_s", "z_m", "vz_m_s", "up_x", "up_y", "up_z", "omega_x_rad_s",
                         "omega_y_rad_s", "omega_z_rad_s"]
                        + [f"thrust_{i}_N" for i in range(n)] + [f"cmd_{i}_N" for i in range(n)])
            wr.writerows(rows)
    viol = violation(fin)
    loss = -min(0.0, zs.min())
    loss_sub = -min(0.0, min(r[6] for r in hist))

    # ---------------------------------------------------------------- report
    tilt0 = math.degrees(math.acos(max(-1.0, min(1.0, s0[2]))))
    what = f"{a.sweep_csv} case {a.case}" if row is not None else "command line"
    print(f"{a.vehicle}, {what}: q = ({', '.join(f'{c:.4f}' for c in q)}), tilt {tilt0:.1f} deg, "
          f"omega = ({', '.join(f'{c:.3f}' for c in w0)}) rad/s, |omega| "
          f"{np.linalg.norm(w0):.2f} rad/s")
    if row is not None and "altitude_loss_m" in row:
        print(f"  controller in the sweep: success {row.get('success')}, altitude loss "
              f"{row['altitude_loss_m']} m")
    t_yaw = J[2, 2] * abs(w0[2]) / Mmax[2]
    print(f"  the yaw rate alone needs {t_yaw:.2f} s of full drag torque to stop (gyroscopic "
          f"coupling aside)" + (": consider a longer --duration" if t_yaw > 0.6 * N * dt else ""))
    lag = "no lag" if a.no_lag else f"lag {tu * 1e3:.1f} / {td * 1e3:.1f} ms"
    print(f"  model: {lag}, horizon {N * dt:.2f} s, commands every {dt * 1e3:.0f} ms, "
          f"{h * 1e3:.1f} ms substeps")
    print(f"altitude loss {loss:.3f} m (lowest over substeps {loss_sub:.3f} m), from {src}")
    which = "|(w_x, w_y)|" if a.yaw_free_end else "|omega|"
    print(f"  end: tilt {math.degrees(math.acos(max(-1.0, min(1.0, fin[0])))):.2f} deg "
          f"(<= 10), {which} {np.linalg.norm(fin[W]):.3f} rad/s (<= {RATE}), vz "
          f"{fin[4]:.3f} m/s (>= 0); max violation {viol:.2e}")
    if a.yaw_free_end:
        # The largest yaw moment with the hover collective and no roll/pitch moment: what is
        # left to stop the spin once level, without giving up altitude.
        lps = [linprog(-sign * A[3], A_eq=A[:3], b_eq=[m * G, 0.0, 0.0],
                       bounds=[(fmin, fmax)] * n) for sign in (1.0, -1.0)]
        if all(lp.success for lp in lps):
            mz = min(-lp.fun for lp in lps)
            print(f"  then the spin about b3 ({fin[3]:.2f} rad/s) is braked level at the hover "
                  f"collective: {J[2, 2] * abs(fin[3]) / mz:.2f} s at the whole {mz:.3f} N m "
                  f"there is, twice that at half of it")
    print(f"  SLSQP: {res.message} (status {res.status}, {res.nit} iterations, "
          f"{t_opt:.0f} s); its final iterate: loss {-min(0.0, zs_r.min()):.3f} m, "
          f"violation {viol_r:.2e}")
    ok = viol < TOL
    if ok:
        if loss < a.start_altitude:
            verdict = (f"recoverable from {a.start_altitude:g} m ({a.start_altitude - loss:.2f} m "
                       "to spare): this schedule proves it")
        else:
            verdict = (f"this schedule would hit the ground from {a.start_altitude:g} m; a local "
                       "optimum, so evidence (not proof) that the case is unrecoverable")
        print(f"  end constraints met: {verdict}"
              + ("" if res.success else "; SLSQP not converged, the floor may be lower"))
    else:
        print("  end constraints NOT met: no recovery found, the loss above is not a floor")
    print(" t [s]   z [m]  vz [m/s]  tilt [deg]  |w| [rad/s]  T_cmd [N]")
    every = max(1, int(round(0.1 / dt)))
    for k, (t, z, vz, sz, wn, T, _) in enumerate(hist):
        if k % every == 0 or k == len(hist) - 1:
            print(f"{t:5.2f} {z:7.3f} {vz:9.3f} {math.degrees(math.acos(max(-1, min(1, sz)))):11.1f}"
                  f" {wn:12.2f} {T:10.2f}")
    print(f"exit {0 if ok else 1}: end constraints {'met' if ok else 'not met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
