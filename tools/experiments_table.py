#!/usr/bin/env python3
"""The table of docs/experiments.md from `so3nmpc compare` outputs.

    experiments_table.py out/exp/flip_recovery out/exp/spiral ... > table.md

Each argument is a `compare --out` directory (compare.csv, and compare.json for the scenario's
name); one markdown row per scenario and controller, with the metrics that matter for the paper's experiments. Missing or
undefined values (never recovered, not a sweep) print as "-". Plain python3, no packages.
"""
import csv
import json
import math
import os
import sys

COLUMNS = [
    ("crashed", "crashed"),
    ("success_rate", "success rate"),
    ("altitude_loss_m", "altitude loss [m]"),
    ("recovery_time_s", "recovery [s]"),
    ("rms_position_error_m", "rms pos. [m]"),
    ("max_position_error_m", "max pos. [m]"),
    ("rms_heading_error_rad", "rms heading [rad]"),
    ("detection_time_s", "detected at [s]"),
    ("solve_time_us.median", "solve median [us]"),
    ("solve_time_us.p99", "p99 [us]"),
    ("solve_time_us.max", "max [us]"),
    ("qp_iterations.median", "QP it. median"),
    ("relaxed_steps", "relaxed steps"),
    ("thrust_saturated_fraction", "saturated"),
]


def cell(name, text):
    if text == "":
        return "-"
    v = float(text)
    if not math.isfinite(v):
        return "-"
    if name == "crashed":
        return "yes" if v else "no"
    if name in ("relaxed_steps",):
        return str(int(round(v)))
    if name.startswith("solve_time_us"):
        return f"{v:.0f}" if v >= 10 else f"{v:.1f}"
    if name == "qp_iterations.median":
        return f"{v:g}"
    if v == 0:
        return "0"
    return f"{v:.3f}" if abs(v) >= 0.01 else f"{v:.2g}"


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print("| scenario | controller | " + " | ".join(title for _, title in COLUMNS) + " |")
    print("|---|---|" + "---|" * len(COLUMNS))
    for d in sys.argv[1:]:
        path = os.path.join(d, "compare.csv")
        try:
            with open(path, newline="") as f:
                rows = list(csv.reader(f))
        except OSError as e:
            sys.exit(f"experiments_table: cannot read '{path}': {e.strerror}")
        if not rows or rows[0][0] != "metric":
            sys.exit(f"experiments_table: '{path}' is not a compare.csv")
        controllers = rows[0][1:]
        values = {r[0]: r[1:] for r in rows[1:]}
        scenario = os.path.basename(os.path.normpath(d))
        try:
            with open(os.path.join(d, "compare.json")) as f:
                scenario = json.load(f).get("scenario", scenario)
        except (OSError, ValueError):
            pass  # the directory name stands in
        for i, c in enumerate(controllers):
            cells = [cell(name, values[name][i]) if name in values else "-" for name, _ in COLUMNS]
            print(f"| {scenario} | {c} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
