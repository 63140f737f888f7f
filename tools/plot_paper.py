#!/usr/bin/env python3
"""Paper-style figures (Kamel et al. 2015, Figs. 5-8) from one `so3nmpc run` log.

    plot_paper.py OUT/log.csv --out docs/figures --prefix flip_recovery_nmpc

writes PREFIX_position.png (position and heading against the reference), PREFIX_path3d.png
(the 3-D path with the body axes drawn along it), PREFIX_thrusts.png (delivered and commanded
rotor thrusts), PREFIX_solver.png (objective and controller compute time) and
PREFIX_attitude.png (tilt and body-rate norm, with the recovery thresholds). The rotor bounds,
scenario and controller come from metrics.json beside the log when it is there.
Needs python3 with matplotlib and numpy (Debian: python3-matplotlib).
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_log(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    if not rows:
        sys.exit(f"plot_paper: {path} has no data rows")
    cols = {}
    for i, name in enumerate(header):
        values = [r[i] for r in rows]
        try:
            cols[name] = np.array([float(v) for v in values])
        except ValueError:
            cols[name] = values  # text columns (status)
    return cols


def need(cols, *names):
    missing = [n for n in names if n not in cols]
    if missing:
        sys.exit("plot_paper: log is missing columns " + ", ".join(missing))


def rotor_count(cols):
    n = 0
    while f"thrust_{n}_N" in cols:
        n += 1
    return n


def wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def figure_position(cols, title, path):
    t = cols["t_s"]
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(7.5, 8.0))
    for ax, k in zip(axes[:3], "xyz"):
        ax.plot(t, cols[f"p_ref_{k}_m"], "k--", lw=1.2, label="reference")
        ax.plot(t, cols[f"p_{k}_m"], "C0", lw=1.5, label="vehicle")
        ax.set_ylabel(f"{k} [m]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    heading = np.arctan2(cols["R_WB_10"], cols["R_WB_00"])
    axes[3].plot(t, np.degrees(wrap(cols["yaw_ref_rad"])), "k--", lw=1.2, label="reference")
    axes[3].plot(t, np.degrees(heading), "C1", lw=1.5, label="vehicle")
    axes[3].set_ylabel("heading [deg]")
    axes[3].set_xlabel("t [s]")
    axes[3].grid(True, alpha=0.3)
    axes[0].set_title(title + ": position and heading")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_path3d(cols, title, path, axes_every_s):
    t = cols["t_s"]
    p = np.stack([cols["p_x_m"], cols["p_y_m"], cols["p_z_m"]], axis=1)
    pr = np.stack([cols["p_ref_x_m"], cols["p_ref_y_m"], cols["p_ref_z_m"]], axis=1)
    fig = plt.figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(111, projection="3d")
    ax.plot(pr[:, 0], pr[:, 1], pr[:, 2], "k--", lw=1.0, label="reference")
    ax.plot(p[:, 0], p[:, 1], p[:, 2], "C0", lw=1.2, label="vehicle")
    extent = max(np.ptp(np.concatenate([p, pr]), axis=0).max(), 0.5)
    length = 0.08 * extent
    colors = ("r", "g", "b")
    next_t = t[0]
    for i in range(len(t)):
        if t[i] + 1e-9 < next_t:
            continue
        next_t = t[i] + axes_every_s
        for axis in range(3):
            d = np.array([cols[f"R_WB_{r}{axis}"][i] for r in range(3)]) * length
            ax.plot([p[i, 0], p[i, 0] + d[0]], [p[i, 1], p[i, 1] + d[1]],
                    [p[i, 2], p[i, 2] + d[2]], colors[axis], lw=1.3)
    # Equal scale on all axes, so the drawn body axes are not distorted.
    centre = 0.5 * (np.concatenate([p, pr]).max(axis=0) + np.concatenate([p, pr]).min(axis=0))
    half = 0.55 * extent
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.plot([], [], "r", label="b1")
    ax.plot([], [], "g", label="b2")
    ax.plot([], [], "b", label="b3")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"{title}: path, body axes every {axes_every_s:g} s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_thrusts(cols, title, path, f_min, f_max):
    t = cols["t_s"]
    n = rotor_count(cols)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for i in range(n):
        ax.plot(t, cols[f"thrust_{i}_N"], color=f"C{i}", lw=1.4, label=f"rotor {i}")
        ax.plot(t, cols[f"thrust_cmd_{i}_N"], color=f"C{i}", lw=0.6, ls=":")
    for bound in (f_min, f_max):
        if bound is not None:
            ax.axhline(bound, color="k", lw=0.8, ls="--")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("thrust [N]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8, ncol=2)
    ax.set_title(f"{title}: rotor thrusts (solid delivered, dotted commanded)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_solver(cols, title, path):
    t = cols["t_s"]
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7.5, 5.5))
    obj = cols["objective"]
    if np.any(obj > 0):
        axes[0].semilogy(t, np.where(obj > 0, obj, np.nan), "C2", lw=1.2)
    else:
        axes[0].plot(t, obj, "C2", lw=1.2)
        axes[0].text(0.5, 0.5, "controller reports no objective", transform=axes[0].transAxes,
                     ha="center", va="center", color="0.4")
    axes[0].set_ylabel("objective")
    axes[0].grid(True, alpha=0.3)
    axes[1].plot(t, cols["compute_time_us"], "C3", lw=0.8)
    axes[1].set_ylabel("compute time [us]")
    axes[1].set_xlabel("t [s]")
    axes[1].grid(True, alpha=0.3)
    med = float(np.median(cols["compute_time_us"]))
    axes[1].axhline(med, color="k", lw=0.8, ls="--", label=f"median {med:.0f} us")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[0].set_title(f"{title}: objective and solve time")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_attitude(cols, title, path):
    t = cols["t_s"]
    tilt = np.degrees(np.arccos(np.clip(cols["R_WB_22"], -1.0, 1.0)))
    rate = np.sqrt(cols["omega_x_rad_s"] ** 2 + cols["omega_y_rad_s"] ** 2 +
                   cols["omega_z_rad_s"] ** 2)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7.5, 5.0))
    axes[0].plot(t, tilt, "C0", lw=1.4)
    axes[0].axhline(10.0, color="k", lw=0.8, ls="--", label="10 deg (recovered)")
    axes[0].set_ylabel("tilt [deg]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].grid(True, alpha=0.3)
    axes[1].plot(t, rate, "C1", lw=1.2)
    axes[1].axhline(0.5, color="k", lw=0.8, ls="--", label="0.5 rad/s (recovered)")
    axes[1].set_ylabel("|omega| [rad/s]")
    axes[1].set_xlabel("t [s]")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[1].grid(True, alpha=0.3)
    axes[0].set_title(f"{title}: tilt and body rate")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("log", help="log.csv written by `so3nmpc run`")
    ap.add_argument("--out", required=True, help="directory for the PNG files")
    ap.add_argument("--prefix", default=None, help="file name prefix (default: SCENARIO_CONTROLLER)")
    ap.add_argument("--axes-every", type=float, default=None,
                    help="seconds between body-axis triads in the 3-D plot (default: duration/25)")
    a = ap.parse_args()

    cols = read_log(a.log)
    need(cols, "t_s", "p_x_m", "p_ref_x_m", "R_WB_00", "yaw_ref_rad", "objective",
         "compute_time_us", "thrust_0_N", "thrust_cmd_0_N")
    meta = {}
    metrics_path = os.path.join(os.path.dirname(os.path.abspath(a.log)), "metrics.json")
    if os.path.exists(metrics_path):
        with open(metrics_path) as f:
            meta = json.load(f)
    scenario = meta.get("scenario", "run")
    controller = meta.get("controller", "")
    title = f"{scenario} / {controller}" if controller else scenario
    if meta.get("noise") or meta.get("delay_ms"):
        title += " (noise, %g ms delay)" % meta.get("delay_ms", 0.0)
    prefix = a.prefix or (f"{scenario}_{controller}" if controller else scenario)
    os.makedirs(a.out, exist_ok=True)
    duration = float(cols["t_s"][-1] - cols["t_s"][0])
    every = a.axes_every if a.axes_every else max(duration / 25.0, 0.02)

    out = lambda kind: os.path.join(a.out, f"{prefix}_{kind}.png")  # noqa: E731
    figure_position(cols, title, out("position"))
    figure_path3d(cols, title, out("path3d"), every)
    figure_thrusts(cols, title, out("thrusts"), meta.get("f_min_N"), meta.get("f_max_N"))
    figure_solver(cols, title, out("solver"))
    figure_attitude(cols, title, out("attitude"))
    print(f"plot_paper: {prefix}_{{position,path3d,thrusts,solver,attitude}}.png -> {a.out}")


if __name__ == "__main__":
    main()
