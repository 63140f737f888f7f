#!/usr/bin/env python3
"""Turns one `so3nmpc run` log into PNG figures.

    plot_log.py OUT/log.csv --out DIR [--prefix NAME] [--axes-every SECONDS]

writes into DIR:
  position.png      x, y, z against the reference
  attitude.png      tilt and heading (with the desired tilt and the reference heading)
  rates.png         body rates against the desired rate R^T R_d omega_d
  thrusts.png       commanded and delivered rotor thrusts with the bounds f_min, f_max
  compute_time.png  controller compute time (and QP iterations / objective when reported)
  path3d.png        the 3-D path with the body axes b1 (red), b2 (green), b3 (blue) drawn at
                    intervals, like Figs. 5-8 of Kamel et al. (2015)
The rotor bounds and the run's name come from metrics.json beside the log when it is there
(--f-min/--f-max override). Needs python3 with matplotlib (Debian: python3-matplotlib).
"""
import argparse
import csv
import json
import math
import os
import sys

try:
    import matplotlib
except ImportError:
    # Debian's python3-matplotlib lives with /usr/bin/python3; a python3 earlier on PATH
    # (pyenv, a venv) may not see it. Retry there once before giving up.
    debian = "/usr/bin/python3"
    if os.path.exists(debian) and os.path.realpath(sys.executable) != os.path.realpath(debian) \
            and not os.environ.get("PLOT_LOG_REEXEC"):
        os.environ["PLOT_LOG_REEXEC"] = "1"
        os.execv(debian, [debian] + sys.argv)
    sys.stderr.write("plot_log: needs matplotlib (Debian: apt-get install python3-matplotlib)\n")
    sys.exit(1)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def fail(message):
    sys.stderr.write("plot_log: " + message + "\n")
    sys.exit(1)


def read_log(path):
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            rows = list(reader)
    except OSError as e:
        fail(f"cannot read '{path}': {e.strerror}")
    if not header or not rows:
        fail(f"'{path}' has no header or no data rows")
    cols = {}
    for i, name in enumerate(header):
        values = [r[i] if i < len(r) else "nan" for r in rows]
        try:
            cols[name] = np.array([float(v) for v in values])
        except ValueError:
            cols[name] = np.array(values)  # text columns such as status
    return cols


def require(cols, names, path):
    missing = [n for n in names if n not in cols]
    if missing:
        fail(f"'{path}' is not a so3nmpc log: missing column(s) " + ", ".join(missing))


def matrices(cols, prefix):
    """N x 3 x 3 array from the row-major columns PREFIX00 .. PREFIX22."""
    n = len(cols["t_s"])
    m = np.empty((n, 3, 3))
    for r in range(3):
        for c in range(3):
            m[:, r, c] = cols[f"{prefix}{r}{c}"]
    return m


def rotor_count(cols):
    n = 0
    while f"thrust_{n}_N" in cols:
        n += 1
    return n


def wrap_deg(a):
    return (a + 180.0) % 360.0 - 180.0


def save(fig, out_dir, prefix, name):
    path = os.path.join(out_dir, f"{prefix}{name}.png")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_position(cols, title):
    t = cols["t_s"]
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6.5))
    for ax, a in zip(axes, "xyz"):
        ax.plot(t, cols[f"p_{a}_m"], label=f"{a}")
        ax.plot(t, cols[f"p_ref_{a}_m"], "--", label=f"{a} reference")
        ax.set_ylabel(f"{a} [m]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[0].set_title(f"{title}: position")
    axes[-1].set_xlabel("t [s]")
    return fig


def plot_attitude(cols, title):
    t = cols["t_s"]
    R = matrices(cols, "R_WB_")
    Rd = matrices(cols, "R_d_")
    tilt = np.degrees(np.arccos(np.clip(R[:, 2, 2], -1.0, 1.0)))
    tilt_d = np.degrees(np.arccos(np.clip(Rd[:, 2, 2], -1.0, 1.0)))
    heading = np.degrees(np.arctan2(R[:, 1, 0], R[:, 0, 0]))
    yaw_ref = wrap_deg(np.degrees(cols["yaw_ref_rad"]))
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
    axes[0].plot(t, tilt, label="tilt")
    axes[0].plot(t, tilt_d, "--", label="desired tilt")
    axes[0].set_ylabel("tilt [deg]")
    axes[0].set_title(f"{title}: attitude")
    axes[1].plot(t, heading, label="heading")
    axes[1].plot(t, yaw_ref, "--", label="reference heading")
    axes[1].set_ylabel("heading [deg]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    return fig


def plot_rates(cols, title):
    t = cols["t_s"]
    R = matrices(cols, "R_WB_")
    Rd = matrices(cols, "R_d_")
    w_d = np.stack([cols[f"omega_d_{a}_rad_s"] for a in "xyz"], axis=1)
    # omega_d is in the desired frame; in the body frame it is R^T R_d omega_d.
    w_d_B = np.einsum("nji,njk,nk->ni", R, Rd, w_d)
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6.5))
    for i, (ax, a) in enumerate(zip(axes, "xyz")):
        ax.plot(t, cols[f"omega_{a}_rad_s"], label=f"omega_{a}")
        ax.plot(t, w_d_B[:, i], "--", label="desired")
        ax.set_ylabel(f"omega_{a} [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[0].set_title(f"{title}: body rates")
    axes[-1].set_xlabel("t [s]")
    return fig


def plot_thrusts(cols, title, f_min, f_max):
    t = cols["t_s"]
    n = rotor_count(cols)
    rows = math.ceil(n / 2)
    fig, axes = plt.subplots(rows, 2, sharex=True, sharey=True, figsize=(9, 1.9 * rows + 1))
    axes = np.atleast_2d(axes)
    for i in range(rows * 2):
        ax = axes[i // 2, i % 2]
        if i >= n:
            ax.axis("off")
            continue
        ax.plot(t, cols[f"thrust_{i}_N"], label="delivered")
        ax.plot(t, cols[f"thrust_cmd_{i}_N"], "--", linewidth=0.9, label="commanded")
        for bound in (f_min, f_max):
            if bound is not None:
                ax.axhline(bound, color="k", linestyle=":", linewidth=0.8)
        ax.set_ylabel(f"rotor {i} [N]")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[0, 0].set_title(f"{title}: rotor thrusts")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    return fig


def plot_compute(cols, title):
    t = cols["t_s"]
    extra = [c for c in ("qp_iterations", "objective") if c in cols and np.any(cols[c] != 0)]
    fig, axes = plt.subplots(1 + len(extra), 1, sharex=True, figsize=(8, 2.6 * (1 + len(extra))))
    axes = np.atleast_1d(axes)
    us = cols["compute_time_us"]
    axes[0].plot(t, us, linewidth=0.8)
    axes[0].axhline(np.median(us), color="k", linestyle="--", linewidth=0.8,
                    label=f"median {np.median(us):.1f} us")
    axes[0].set_ylabel("compute [us]")
    axes[0].set_title(f"{title}: controller compute time")
    axes[0].legend(loc="best", fontsize=8)
    for ax, name in zip(axes[1:], extra):
        ax.plot(t, cols[name], linewidth=0.8)
        ax.set_ylabel(name)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    return fig


def plot_path(cols, title, axes_every_s):
    t = cols["t_s"]
    p = np.stack([cols[f"p_{a}_m"] for a in "xyz"], axis=1)
    ref = np.stack([cols[f"p_ref_{a}_m"] for a in "xyz"], axis=1)
    R = matrices(cols, "R_WB_")
    fig = plt.figure(figsize=(7.5, 7))
    ax = fig.add_subplot(111, projection="3d")
    ax.plot(ref[:, 0], ref[:, 1], ref[:, 2], "k--", linewidth=0.8, label="reference")
    ax.plot(p[:, 0], p[:, 1], p[:, 2], linewidth=1.2, label="path")
    finite = np.all(np.isfinite(p), axis=1)
    extent = np.ptp(np.vstack([p[finite], ref[finite]]), axis=0).max() if finite.any() else 1.0
    length = 0.08 * max(extent, 0.5)
    duration = t[-1] - t[0]
    every = axes_every_s if axes_every_s else max(duration / 25.0, 1e-9)
    next_t = t[0]
    for k in range(len(t)):
        if t[k] + 1e-9 < next_t or not finite[k]:
            continue
        next_t = t[k] + every
        for axis, colour in zip(range(3), ("r", "g", "b")):
            d = R[k, :, axis] * length
            ax.plot([p[k, 0], p[k, 0] + d[0]], [p[k, 1], p[k, 1] + d[1]],
                    [p[k, 2], p[k, 2] + d[2]], colour, linewidth=1.0)
    # Equal scales, so the body axes look orthogonal.
    pts = p[finite] if finite.any() else np.zeros((1, 3))
    centre = 0.5 * (pts.max(axis=0) + pts.min(axis=0))
    half = 0.5 * max(np.ptp(pts, axis=0).max(), 2 * length) + length
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"{title}: path, body axes every {every:.2g} s")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def main():
    ap = argparse.ArgumentParser(description="Plot a so3nmpc log.csv as PNG figures.")
    ap.add_argument("log", help="log.csv written by `so3nmpc run`")
    ap.add_argument("--out", required=True, help="directory for the PNG files")
    ap.add_argument("--prefix", default="", help="prefix for the file names")
    ap.add_argument("--axes-every", type=float, default=0.0,
                    help="seconds between body-axis triads in path3d.png (default: 25 triads)")
    ap.add_argument("--f-min", type=float, default=None, help="rotor thrust lower bound [N]")
    ap.add_argument("--f-max", type=float, default=None, help="rotor thrust upper bound [N]")
    args = ap.parse_args()

    cols = read_log(args.log)
    require(cols, ["t_s", "p_x_m", "p_ref_x_m", "R_WB_00", "R_d_00", "omega_x_rad_s",
                   "omega_d_x_rad_s", "yaw_ref_rad", "thrust_0_N", "thrust_cmd_0_N",
                   "compute_time_us"], args.log)
    title = os.path.basename(os.path.dirname(os.path.abspath(args.log)))
    f_min, f_max = args.f_min, args.f_max
    metrics_path = os.path.join(os.path.dirname(os.path.abspath(args.log)), "metrics.json")
    if os.path.exists(metrics_path):
        try:
            with open(metrics_path) as f:
                m = json.load(f)
            title = f"{m.get('scenario', '?')} / {m.get('controller', '?')}"
            f_min = m.get("f_min_N") if f_min is None else f_min
            f_max = m.get("f_max_N") if f_max is None else f_max
        except (OSError, ValueError) as e:
            sys.stderr.write(f"plot_log: ignoring unreadable '{metrics_path}': {e}\n")
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as e:
        fail(f"cannot create '{args.out}': {e.strerror}")

    written = [
        save(plot_position(cols, title), args.out, args.prefix, "position"),
        save(plot_attitude(cols, title), args.out, args.prefix, "attitude"),
        save(plot_rates(cols, title), args.out, args.prefix, "rates"),
        save(plot_thrusts(cols, title, f_min, f_max), args.out, args.prefix, "thrusts"),
        save(plot_compute(cols, title), args.out, args.prefix, "compute_time"),
        save(plot_path(cols, title, args.axes_every), args.out, args.prefix, "path3d"),
    ]
    print("plot_log: wrote " + ", ".join(written))


if __name__ == "__main__":
    main()
