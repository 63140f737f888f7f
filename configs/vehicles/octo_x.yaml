# A plausible 2.6 kg octocopter in X layout (no real airframe): eight Firefly-class rotors on
# 0.33 m arms, thrust-to-weight 1.9. Schema: see firefly.yaml.
# Rotor 0 front-left at 22.5 deg, numbered counter-clockwise, spins alternating; opposite
# rotors i and i+4 co-rotate.
name: octo_x
mass_kg: 2.6
inertia_kgm2: [0.065, 0.065, 0.12]

arm_length_m: 0.33
rotors:
  - {angle_deg: 22.5, spin: ccw}
  - {angle_deg: 67.5, spin: cw}
  - {angle_deg: 112.5, spin: ccw}
  - {angle_deg: 157.5, spin: cw}
  - {angle_deg: -157.5, spin: ccw}
  - {angle_deg: -112.5, spin: cw}
  - {angle_deg: -67.5, spin: ccw}
  - {angle_deg: -22.5, spin: cw}

thrust_constant_N_s2_per_rad2: 8.54858e-6
moment_constant_m: 0.016
rotor_speed_max_rad_s: 838           # 6.0 N per rotor, 48 N in all against m g = 25.5 N
rotor_speed_min_rad_s: 100           # idle: 0.085 N, rotors never stop in flight
body_rate_max_deg_s: [800, 800, 400]
motor_tau_up_s: 0.02
motor_tau_down_s: 0.04
rotor_drag_coefficient_N_s2_per_rad_m: 8.06428e-5
