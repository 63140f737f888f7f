# The Firefly as modelled in the RotorS simulator (firefly.xacro): a slightly heavier body and
# RotorS's motor constants, used as the "plant" vehicle when testing against model mismatch.
# Schema: see firefly.yaml.
name: rotors_firefly
mass_kg: 1.56779
inertia_kgm2: [0.0347563, 0.0458929, 0.0977]

arm_length_m: 0.215
rotors:                              # RotorS motor numbers 0..5: front-left first, CCW
  - {angle_deg: 30, spin: ccw}
  - {angle_deg: 90, spin: cw}
  - {angle_deg: 150, spin: ccw}
  - {angle_deg: -150, spin: cw}
  - {angle_deg: -90, spin: ccw}
  - {angle_deg: -30, spin: cw}

thrust_constant_N_s2_per_rad2: 8.54858e-6   # RotorS motor_constant
moment_constant_m: 0.016
rotor_speed_max_rad_s: 838           # f_max = 8.54858e-6 x 838^2 = 6.0032 N per rotor
body_rate_max_deg_s: 1000            # ADIS16448 gyro range
motor_tau_up_s: 0.0125
motor_tau_down_s: 0.025
rotor_drag_coefficient_N_s2_per_rad_m: 8.06428e-5
