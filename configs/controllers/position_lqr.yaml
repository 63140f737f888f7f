# The paper's outer loop (Kamel et al. 2015, eqs. 4-6): per-axis LQR on a double integrator with
# an integral state, x = [int e_p dt, e_p, e_v], e_p = p - p_ref, e_v = v - v_ref, and
#   a_cmd = a_ref - K x,   T_d = m (a_cmd + g e3)   (tilt and thrust limited),
# R_d from T_d and the reference heading, omega_d from the reference jerk by differential
# flatness. Equals so3nmpc::PositionLqrSettings{} (include/so3nmpc/control/position_lqr.hpp);
# docs/outer_loop.md derives the gains and explains each choice.
#
# ---------------------------------------------------------------------------- the schema
#   key                        unit              range              default
#   xy, z                      -                 one block each, the same keys:
#     q_int                    1/(m^2 s^2)       > 0                4 (xy), 9 (z)
#     q_pos                    1/m^2             >= 0               49 (xy), 100 (z)
#     q_vel                    s^2/m^2           >= 0               9 (xy), 25 (z)
#     r                        s^4/m^2           > 0                1
#                              (cost: int q_int xi^2 + q_pos e_p^2 + q_vel e_v^2 + r u^2 dt,
#                               u = a_cmd - a_ref [m/s^2], xi = int e_p dt [m s])
#   max_tilt_deg               deg               (0, 90)            45
#   thrust_margin              -                 [0, 0.9]           0.05
#   min_thrust_fraction        -                 [0, 1)             0.25
#   max_integral_accel_m_s2    m/s^2             >= 0               2.0
#   integral_band_m            m                 > 0 (.inf: always) 0.5
#   max_dt_s                   s                 > 0                0.05
#   max_position_error_m       m                 > 0 (.inf: none)   1.0
#   max_feedback_tilt_deg      deg               > 0 (>= 90: none)  12
#   max_braking_tilt_deg       deg               (0, 90)            45
#   return_speed_m_s           m/s               >= 0               4.0
#   return_gain_per_s          1/s               > 0                3.0
#   return_jerk_m_s3           m/s^3             >= 0 (0: off)      3.0
#   rotor_drag_feedforward     bool                                 true
#   far_return_start_m         m                 >= 0 (.inf: off)   5
#   far_return_full_m          m                 > start            10
#   far_return_tilt_deg        deg               (0, 90)            30
#   far_return_speed_m_s       m/s               > 0                10
#   braking_thrust_floor       -                 [0, 1]             0.6
# ----------------------------------------------------------------------------------------

# Gains K = [K_int, K_pos, K_vel] from the continuous Riccati equation of each axis
# (K_int = sqrt(q_int / r) exactly):
#   xy: K = [2.00, 8.32, 5.06]   closed-loop poles -0.29, -2.39 +- 1.12i rad/s
#   z:  K = [3.00, 11.91, 6.99]  closed-loop poles -0.30, -2.21, -4.48 rad/s
# Why these weights: the position loop's fast poles stay near 2-4.5 rad/s, well below the
# attitude loop's bandwidth (>= 10 rad/s for both attitude controllers), so the cascade keeps its
# separation of time scales; the oscillatory xy pair is damped at zeta = 0.9. The altitude loop
# is stiffer (altitude is what a flip recovery or a rotor failure costs first) and has real
# poles so a recovery does not overshoot in z. The integral poles (~0.3 rad/s) are slow on
# purpose: they remove steady offsets (mass and thrust-constant errors, wind, the drag of a
# spinning hexacopter after a rotor failure) without fighting the feed-forward; with the
# reference acceleration fed forward, tracking does not rely on them.
xy:
  q_int: 4.0
  q_pos: 49.0
  q_vel: 9.0
  r: 1.0
z:
  q_int: 9.0
  q_pos: 100.0
  q_vel: 25.0
  r: 1.0

# 45 deg: a horizontal acceleration of up to g while holding altitude; the spiral needs 10 deg
# and the square under 6 deg, so this only binds in recoveries, where levelling first is right.
max_tilt_deg: 45.0
# Fraction of n f_max (all usable rotors) kept for attitude control: |T_d| <= (1 - margin) n f_max.
# Firefly: 6 x 6.13 x 0.95 = 34.9 N (2.3 g); after a rotor failure 4 x 6.13 x 0.95 = 23.3 N
# (1.5 g). Small, because stopping the fall after a flip needs the thrust (2.74 m lost at 0.05
# against 3.1 m at 0.2) and the NMPC trades collective for moments itself (Q_T against Q_R).
thrust_margin: 0.05
# Lowest vertical thrust, as a fraction of the weight: keeps the thrust axis defined and the
# rotors spinning when the reference falls faster than ~0.75 g.
min_thrust_fraction: 0.25
# The integral's share of a_cmd is clamped to 2 m/s^2 per axis (0.2 g: far more than any
# plausible model error), and it does not integrate while the command is limited (per axis:
# xy by the tilt or norm limit, z by the vertical limits) or while |e_p| > integral_band_m.
max_integral_accel_m_s2: 2.0
integral_band_m: 0.5
# Steps longer than this (restarts, gaps) are not integrated.
max_dt_s: 0.05
# Far from the reference (a flip recovery, a knock, a far waypoint) the loop flies back instead
# of leaping: the position error it sees is clipped to 1 m, so it returns at K_pos/K_vel x 1 m =
# 1.6 m/s (xy) and 1.7 m/s (z) rather than building a speed it cannot brake (a climb can only be
# braked at 0.75 g), and the horizontal feedback may tilt the thrust by at most 12 deg (on top of
# the reference's own acceleration, which is fed forward unbounded): after a flip the vehicle
# flies back level; the shaped way back (below) accelerates at 3/4 of this bound, 9 deg of tilt,
# inside the 10 deg that counts as recovered. At 8 deg, 6 of the 103-case sweep's cases thrown
# 13-16 m were still flying home when the 10 s window closed (89 -> 95 of 103; flip recovery
# 1.11 -> 1.13 s, with noise and 5 ms delay 1.44 -> 1.48 s).
max_position_error_m: 1.0
max_feedback_tilt_deg: 12.0
# ... except while braking a speed above that return speed: the bound then rises towards 45 deg
# (fully at twice the return speed). A spinning sweep case can throw the vehicle at 10 m/s; at
# 8 deg of feedback tilt it slid 20-30 m before it could turn back, at 30 deg 6-20 m, at 45 deg
# (the tilt limit: the envelope keeps the vertical thrust first) 6-18 m, and the one case then
# still out when its 10 s window closed (937, thrown 20 m at 16.8 rad/s of yaw) is home.
max_braking_tilt_deg: 45.0
# Beyond the clip radius the flight back cruises: it tracks a speed toward the reference that
# rises from the 1.6 m/s return speed by what half the feedback tilt's acceleration can brake
# before the clip radius, up to 4 m/s, with a velocity gain of 3/s (blended into the LQR's over
# the first metre) so the thrust turns slowly enough for a recovery to stay 'at rest'. A sweep
# case thrown 15-24 m off no longer crawls home at 1.6 m/s (103-case sweep: 72 -> 77 home within
# 10 s). return_speed_m_s at or below 1.6 with return_jerk_m_s3 0: the plain clipped law.
return_speed_m_s: 4.0
return_gain_per_s: 3.0
# The way back is shaped (control/return_shaper.hpp): beyond the clip radius, or handed back off
# the reference by a recovery of the attitude loop, the loop tracks a reference of its own,
# seeded at the vehicle, that flies home at return_speed_m_s, accelerates at 3/4 of
# max_feedback_tilt_deg's acceleration (raised toward max_braking_tilt_deg's to stop a speed the
# way back does not want) and turns with at most this jerk (more while braking hard); cruising,
# the tilt then turns at about jerk / g (0.3 rad/s), so a recovery stays recovered on the way
# home. Measured on flip_recovery: level 1.08 s after the flip (1.14 s before, only by timing;
# with noise and a 5 ms delay 1.23 s instead of 3.84 s). 0: the cruise law above (which then
# is the only place return_speed_m_s at or below 1.6 means the plain clipped law).
return_jerk_m_s3: 3.0
# The rotors' blade-flapping drag (c = sum c_rotor w_hover, linear in the airspeed in the rotor
# plane) on the reference velocity is fed forward: without it the 1.9 m/s spiral trails the
# reference by 4 cm (0.37 m/s^2 of drag left to the slow integral).
rotor_drag_feedforward: true
# Thrown far out (a spinning sweep case lands 10-30 m off), the way back at 12 deg and 4 m/s
# takes most of the 10 s window: beyond far_return_start_m from the reference the feedback tilt
# bound, the cruise speed and the shaped way back's acceleration (3/4 of the tilt's) are
# blended toward far_return_tilt_deg and far_return_speed_m_s, fully at far_return_full_m; the
# shaped reference's braking profile integrates the blended acceleration, and once it has been
# far out it may brake with the far acceleration all the way in (else it overshot). The flip's
# way back (2-3.5 m) is inside 5 m and stays as it was. Measured with the governor's full
# collective under the spin target (configs/controllers/nmpc.yaml) and the braking floor below,
# 1003-case sweep: 905 home instead of 900 (161, 324, 557, 625, 905 gained, none lost); with
# noise and a 5 ms delay 901 instead of 894; seed 2 912 instead of 906. At 25 deg and 8 m/s: 901
# (88, 419, 529, 937 still flying home when the window closes); at 35 deg and 12 m/s 905, the
# same cases. The collective without the far way back: 879 (session 15). flip_recovery, spiral
# and the squares unchanged.
far_return_start_m: 5.0
far_return_full_m: 10.0
far_return_tilt_deg: 30.0
far_return_speed_m_s: 10.0
# Braking a speed above the return speed needs a thrust to tilt: above the reference and climbing
# (a fall arrested at full thrust) the vertical loop asks for the least, and the tilt bound on
# that alone left sweep case 529, thrown at 12 m/s, coasting outward for a second (3.8 N). So
# the bound is taken on at least excess x this x g of vertical acceleration, and the vertical
# thrust raised up to that to carry the horizontal within max_tilt_deg (and the z integral
# frozen meanwhile). Without it 904 (529 1.09 m out); at 1.0 cases 88 and 937 slide farther.
braking_thrust_floor: 0.6
