#!/usr/bin/env python3
"""Re-simulate a so3nmpc_floor schedule (--save CSV) with tools/recovery_floor.py's own code.

    check_schedule.py SCHEDULE.csv --sweep-csv SWEEP.csv --case N [--duration 2.5] [--yaw-free-end]
        [--vehicle configs/vehicles/firefly.yaml]

The nested step1 / init1 / sim_one of recovery_floor.main are lifted out of its source (ast) and
run unchanged, with the same setup lines, on the C++ tool's commands: an independent check that
the C++ model is the Python tool's. Prints the loss and the end-constraint violation.
"""
import argparse
import ast
import csv
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
import recovery_floor as rf  # noqa: E402


def nested(name_list):
    src = open(rf.__file__).read()
    tree = ast.parse(src)
    main = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "main")
    defs = [n for n in main.body if isinstance(n, ast.FunctionDef) and n.name in name_list]
    return ast.Module(body=defs, type_ignores=[])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("schedule")
    ap.add_argument("--vehicle", default=os.path.join(HERE, "..", "..", "configs/vehicles/firefly.yaml"))
    ap.add_argument("--sweep-csv", required=True)
    ap.add_argument("--case", type=int, required=True)
    ap.add_argument("--duration", type=float, default=2.5)
    ap.add_argument("--dt", type=float, default=0.02)
    ap.add_argument("--yaw-free-end", action="store_true")
    a = ap.parse_args()
    q, w0, _ = rf.sweep_case(a.sweep_csv, a.case)
    p = rf.load(a.vehicle)
    # the setup lines of recovery_floor.main, verbatim in substance
    m, J, A = p["m"], p["J"], p["A"]
    Jinv = np.linalg.inv(J)
    Am = A[1:].T
    n = A.shape[1]
    tu, td = p["tu"], p["td"]
    dt = a.dt
    sub = max(1, int(round(dt / 0.001)))
    h = dt / sub
    N = int(round(a.duration / dt))
    W = slice(1, 3) if a.yaw_free_end else slice(1, 4)
    eu = math.exp(-h / tu) if tu > 0.0 else 0.0
    ed = math.exp(-h / td) if td > 0.0 else 0.0
    s0 = rf.quat_to_R(q)[2].copy()
    w0 = np.array(w0, dtype=float)
    Jl, Jil, Aml = J.tolist(), Jinv.tolist(), Am.tolist()
    ns = dict(np=np, math=math, G=rf.G, n=n, sub=sub, h=h, eu=eu, ed=ed, m=m, Jl=Jl, Jil=Jil,
              Aml=Aml, N=N, dt=dt, s0=s0, w0=w0)
    exec(compile(nested({"step1", "init1", "sim_one"}), rf.__file__, "exec"), ns)
    with open(a.schedule) as f:
        rows = list(csv.DictReader(f))
    U = np.array([[float(r[f"cmd_{i}_N"]) for i in range(n)] for r in rows])
    assert U.shape == (N, n), U.shape
    zs, fin, hist = ns["sim_one"](U, record=True)
    sz, w, vz = fin[0], fin[W], fin[4]
    viol = max(0.0, rf.LEVEL - sz, w @ w - rf.RATE ** 2, -vz)
    print(f"case {a.case}: Python model loss {-min(0.0, zs.min()):.4f} m (substeps "
          f"{-min(0.0, min(r[6] for r in hist)):.4f}), end tilt "
          f"{math.degrees(math.acos(max(-1, min(1, sz)))):.2f} deg, |w| {np.linalg.norm(w):.3f}, "
          f"vz {vz:.3f}, violation {viol:.2e}")
    return 0 if viol < 1e-4 else 1


if __name__ == "__main__":
    sys.exit(main())
