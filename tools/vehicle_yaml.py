"""The parts of a vehicle file (configs/vehicles/*.yaml) the floor tools need, read once.

Rotor positions from angle_deg and arm_length_m or from x_m / y_m; f_max / f_min from the file
or from the thrust constant and the rotor speed limits; the inertia as a 3 x 3 matrix. Keys as in
configs/vehicles/firefly.yaml; the C++ reader (src/io/vehicle_config.cpp) is the one that
validates a file.
"""
import math

import numpy as np
import yaml


def load_vehicle(path):
    with open(path) as f:
        v = yaml.safe_load(f)
    J = np.array(v["inertia_kgm2"], dtype=float)
    if J.ndim == 1:
        J = np.diag(J)
    arm = v.get("arm_length_m", 0.0)
    xs, ys, spin = [], [], []
    for r in v["rotors"]:
        if "angle_deg" in r:
            a = math.radians(r["angle_deg"])
            xs.append(arm * math.cos(a))
            ys.append(arm * math.sin(a))
        else:
            xs.append(r["x_m"])
            ys.append(r["y_m"])
        spin.append(1.0 if r["spin"] == "ccw" else -1.0)
    kn = v.get("thrust_constant_N_s2_per_rad2", 0.0)
    fmax = v["f_max_N"] if "f_max_N" in v else kn * v["rotor_speed_max_rad_s"] ** 2
    fmin = v["f_min_N"] if "f_min_N" in v else kn * v.get("rotor_speed_min_rad_s", 0.0) ** 2
    return dict(m=v["mass_kg"], J=J, x=np.array(xs), y=np.array(ys), spin=np.array(spin),
                km=v["moment_constant_m"], fmin=fmin, fmax=fmax,
                tu=v.get("motor_tau_up_s", 0.0), td=v.get("motor_tau_down_s", 0.0))
