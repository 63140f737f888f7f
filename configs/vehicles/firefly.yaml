# AscTec Firefly hexacopter as identified in Kamel, Alexis, Achtelik & Siegwart (2015), the
# paper's vehicle. Equals so3nmpc::fireflyParams() (a test checks it).
#
# ---------------------------------------------------------------------------- the schema
# Every vehicle file has these keys; units are in the key names. Frames (docs/conventions.md):
# body B has x forward, y left, z along the rotor thrust; angles are measured from +x towards
# +y. Unknown keys, duplicate keys, quoted numbers, .nan/.inf, and any value outside its range
# are rejected with the file, line, field and value in the message.
#
#   key                                    unit             range                default
#   name                                   -                any text             file stem
#   mass_kg                                kg               > 0                  required
#   inertia_kgm2                           kg m^2           [Jxx, Jyy, Jzz], each > 0, or
#                                                           [[Jxx, Jxy, Jxz], [Jxy, Jyy, Jyz],
#                                                           [Jxz, Jyz, Jzz]] symmetric and
#                                                           positive definite    required
#   arm_length_m                           m                > 0                  required with
#                                                                                angle_deg rotors,
#                                                                                forbidden otherwise
#   rotors                                 -                4 to 8 entries, numbered 0.. in
#                                                           list order, all of one form:
#       {angle_deg: a, spin: s}            deg              any finite; hub at
#                                                           arm_length_m (cos a, sin a, 0)
#       {x_m: x, y_m: y, z_m: z, spin: s}  m                finite; z_m optional (0)
#     spin                                 -                ccw | cw, seen from above
#                                                           (looking down -z); a ccw rotor's
#                                                           drag torque on the body is -k_m f
#   thrust_constant_N_s2_per_rad2          N/(rad/s)^2      > 0: thrust f = k_n w^2 required
#   moment_constant_m                      m                > 0: drag torque = k_m f  required
#   f_max_N                                N                > f_min              one of the
#   rotor_speed_max_rad_s                  rad/s            > 0: f_max = k_n w^2 two, required
#   f_min_N                                N                >= 0                 one of the two,
#   rotor_speed_min_rad_s                  rad/s            >= 0: f_min = k_n w^2  default f_min 0
#   body_rate_max_deg_s                    deg/s            > 0, one value or    one of the
#   body_rate_max_rad_s                    rad/s            [x, y, z]            two, required
#   motor_tau_up_s                         s                >= 0 (0: ideal)      0
#   motor_tau_down_s                       s                >= 0 (0: ideal)      0
#   rotor_drag_coefficient_N_s2_per_rad_m  N/((rad/s)(m/s)) >= 0: in-plane drag  0
#                                                           F = -c w v_perp per rotor
#
# Beyond the per-key ranges the vehicle must lift its weight (n f_max >= m g), have a
# rank-4 allocation matrix (docs/allocation.md), and no two rotors may share a hub.
# ----------------------------------------------------------------------------------------

name: asctec_firefly
mass_kg: 1.54
inertia_kgm2: [0.0348, 0.0459, 0.0978]

arm_length_m: 0.215
rotors:                              # rotor 0 front-left, numbered counter-clockwise (RotorS)
  - {angle_deg: 30, spin: ccw}
  - {angle_deg: 90, spin: cw}
  - {angle_deg: 150, spin: ccw}
  - {angle_deg: -150, spin: cw}
  - {angle_deg: -90, spin: ccw}
  - {angle_deg: -30, spin: cw}

thrust_constant_N_s2_per_rad2: 6.7e-6
moment_constant_m: 0.0365
f_min_N: 0.0
f_max_N: 6.13                        # 6 x 6.13 N = 36.8 N against m g = 15.1 N
body_rate_max_deg_s: 1000            # ADIS16448 gyro range
motor_tau_up_s: 0.0125
motor_tau_down_s: 0.025
rotor_drag_coefficient_N_s2_per_rad_m: 8.06428e-5
