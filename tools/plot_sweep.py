#!/usr/bin/env python3
"""Figures of an attitude sweep from the sweep.csv of `so3nmpc sweep` / `run attitude_sweep`.

    plot_sweep.py OUT/sweep.csv --out docs/figures --prefix attitude_sweep_nmpc

writes PREFIX_recovery.png: recovery time and altitude loss against the initial tilt, one dot
per case (failures marked), and the histogram of recovery times.
Needs python3 with matplotlib and numpy (Debian: python3-matplotlib).
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def number(text):
    return float(text) if text != "" else np.nan


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv", help="sweep.csv")
    ap.add_argument("--out", required=True)
    ap.add_argument("--prefix", default="attitude_sweep")
    ap.add_argument("--title", default="attitude sweep")
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot_sweep: {a.csv} has no cases")
    tilt = np.array([number(r["tilt_deg"]) for r in rows])
    rate = np.array([np.linalg.norm([number(r[f"omega_{k}_rad_s"]) for k in "xyz"]) for r in rows])
    rec = np.array([number(r["recovery_time_s"]) for r in rows])
    loss = np.array([number(r["altitude_loss_m"]) for r in rows])
    ok = np.array([r["success"] == "1" for r in rows])

    fig, axes = plt.subplots(1, 3, figsize=(13.0, 4.2))
    sc = axes[0].scatter(tilt[ok], rec[ok], c=rate[ok], s=8, cmap="viridis")
    # Failed cases have no (meaningful) recovery time: show them in a row above the rest.
    finite_rec = rec[np.isfinite(rec)]
    top = 1.1 * (finite_rec.max() if finite_rec.size else 1.0)
    axes[0].scatter(tilt[~ok], np.full(int((~ok).sum()), top), marker="x", c="r", s=30,
                    label=f"failed ({int((~ok).sum())}), drawn at the top")
    axes[0].set_xlabel("initial tilt [deg]")
    axes[0].set_ylabel("recovery time [s]")
    axes[0].grid(True, alpha=0.3)
    fig.colorbar(sc, ax=axes[0], label="initial |omega| [rad/s]")
    if (~ok).any():
        axes[0].legend(fontsize=8)
    axes[1].scatter(tilt[ok], loss[ok], c=rate[ok], s=8, cmap="viridis")
    axes[1].scatter(tilt[~ok], loss[~ok], marker="x", c="r", s=30)
    axes[1].set_xlabel("initial tilt [deg]")
    axes[1].set_ylabel("altitude loss [m]")
    axes[1].grid(True, alpha=0.3)
    finite = rec[np.isfinite(rec)]
    axes[2].hist(finite, bins=40, color="C0")
    axes[2].set_xlabel("recovery time [s]")
    axes[2].set_ylabel("cases")
    axes[2].grid(True, alpha=0.3)
    fig.suptitle(f"{a.title}: {int(ok.sum())}/{len(rows)} back to level hover")
    fig.tight_layout()
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, f"{a.prefix}_recovery.png")
    fig.savefig(path, dpi=110)
    print(f"plot_sweep: {path}")


if __name__ == "__main__":
    main()
