# The NMPC attitude loop (Kamel et al. 2015): the OCP, the real-time-iteration solver and the
# reference governor. Equals so3nmpc::nmpc::NmpcControllerSettings{}
# (include/so3nmpc/nmpc/nmpc_attitude_controller.hpp); docs/formulation.md gives the reason for
# every value. Read by so3nmpc::loadNmpcConfig (include/so3nmpc/io/nmpc_config.hpp). Every key is
# optional (missing = the default below); unknown keys are errors.
#
# ---------------------------------------------------------------------------- the schema
#   key                              unit          range                  default
#   ocp:
#     num_intervals                  -             [1, 400]               10
#     horizon_s                      s             > 0                    0.05
#     weights:                                     all >= 0 (R_U > 0)
#       Q_R                          -             3 numbers              [2000, 2000, 2000]
#       Q_omega                      s^2/rad^2     3 numbers              [10, 10, 10]
#       Q_T                          1/N^2         number                 20
#       R_U                          1/N^2         number > 0             1
#       Q_R_terminal                 -             3 numbers              [40000, 40000, 250000]
#       Q_omega_terminal             s^2/rad^2     3 numbers              [60, 60, 2700]
#     omega_max_deg_s                deg/s         3 numbers >= 0         [0, 0, 0] (0 = vehicle's)
#     rate_constraints               bool                                 true
#     rate_penalty: {l1, l2}         -             l1 > 0, l2 >= 0        {1000, 100}
#     terminal_cone                  bool                                 true
#     cone_angle_deg                 deg           (0, 180]               60
#     cone_penalty: {l1, l2}         -             l1 > 0, l2 >= 0        {10000, 10000}
#     integrator:
#       type                         crouch_grossman3 | rk4               crouch_grossman3
#       exp                          rodrigues | truncated_series         rodrigues
#       substeps                     -             >= 1                   1
#     state_space                    euclidean | tangent                  euclidean
#   rti:
#     iterations_per_step            -             >= 1                   1
#     run_to_convergence             bool                                 false
#     max_iterations                 -             >= 1                   100
#     step_tolerance                 -             > 0                    1.0e-9
#     qp_solver                      condensing | riccati                 condensing
#     feedback_budget_s              s             >= 0 (0 = none)        0
#     orthonormality_tolerance       -             > 0                    1.0e-9
#     projection_tolerance           -             >= orthonormality_tol  1.0e-2
#     rate_sanity_factor             -             >= 1                   10
#     relaxed_tolerance              -             > 0                    1.0e-6
#     clip_tolerance                 N             > 0                    1.0e-6
#   governor:
#     enabled                        bool                                 true
#     engage_angle_deg               deg           (0, 180)               30
#     release_angle_deg              deg           (0, engage]            10
#     release_rate_rad_s             rad/s         > 0                    1.5
#     braking_lead_s                 s             >= 0                   0.03
#     tilt_acceleration_fraction     -             (0, 2]                 1.1
#     tilt_deceleration_fraction     -             (0, 2]                 0.8
#     yaw_acceleration_fraction      -             (0, 2]                 0.6
#     yaw_deceleration_fraction      -             (0, 2]                 0.4
#     heading_after_tilt_deg         deg           >= 0                   10
#     rate_fraction                  -             (0, 1]                 0.9
#     sticky_band_deg                deg           [0, 90)                15
#     turning_thrust_fraction        -             >= 0                   1.0
#     inverted_thrust_fraction       -             >= 0                   1.0
#     yaw_free_while_tilting         bool                                 false
#     altitude_saving_collective     bool                                 true
#     saving_acceleration_fraction   -             (0, 2]                 0.6
#     saving_deceleration_fraction   -             (0, 2]                 0.5
#     saving_reversal_fraction       -             (0, 2]                 1.0
#     saving_boost_fraction          -             (0, 2]                 1.0
#     saving_boost_band_deg          deg           [0, 180]               10
#     cone_margin                    -             >= 0                   0.1
#     overshoot_cross_braking_fraction -           [0, 2] (0 = off)       0.5
#     long_way                       bool                                 true
#     coast_start_angle_deg          deg           [0, 90) (0 = off)      10
#     coast_end_angle_deg            deg           [start, 90)            30
#     coast_rate_rad_s               rad/s         > 0                    4
#     coast_repeat_rate_rad_s        rad/s         >= 0 (0 = off)         0.5
#     coast_thrust_fraction          -             (0, 1]                 0.9
#     input_weight_factor            -             > 0                    1
#     half_turn:
#       enabled                      bool                                 true
#       tilt_band_deg                deg           [0, 90)                15
#       max_rate_rad_s               rad/s         >= 0                   2
#       axis_band_deg                deg           [0, 45]                15
#       acceleration_fraction        -             (0, 2]                 0.52
#       deceleration_fraction        -             (0, 2]                 0.4
#       boost_fraction               -             (0, 2]                 1.5
#       boost_band_deg               deg           [0, 180]               7
#       braking_lead_s               s             >= 0                   0.01
#       collective_lead_s            s             >= 0                   0.02
#       input_weight_factor          -             > 0                    10
#     spin:
#       enabled                      bool                                 true
#       min_rate_rad_s               rad/s         > 0                    3
#       exit_angle_deg               deg           [0, 180)               20
#       step_deg                     deg           (0, 90)                75
#     sink:
#       max_tilt_deg                 deg           [0, 90) (0 = off)      30
#       min_spin_rad_s               rad/s         >= 0                   2
#       max_cross_rate_rad_s         rad/s         >= 0                   3
#       spin_target_max_tilt_deg     deg           [0, 90) (0 = off)      45
#       spin_target_max_cone_deg     deg           [0, 90) (0 = off)      55  (OR-ed with the tilt gate)
#       cone_max_spin_rad_s          rad/s         >= 0 (.inf: any)       11
#       max_cone_deg                 deg           [0, 90) (0 = off)      55  (OR-ed with max_tilt_deg)
#   control_period_s                 s             >= 0 (0 = measured)    0
#   replan_angle_deg                 deg           >= 0 (0 = never)       20
# ----------------------------------------------------------------------------------------

ocp:
  # The paper's horizon and discretisation: 10 intervals of 5 ms, one per 200 Hz control step.
  num_intervals: 10
  horizon_s: 0.05
  weights:
    # Well-damped roll/pitch steps (10-60 deg settle to 2 deg in 0.1-0.3 s on the model).
    Q_R: [2000.0, 2000.0, 2000.0]
    Q_omega: [10.0, 10.0, 10.0]
    # Collective thrust, which the position loop relies on.
    Q_T: 20.0
    # Regularisation and the choice among the thrust sets that give the same wrench.
    R_U: 1.0
    # The terminal weights stand in for the cost-to-go of a horizon that is short against the
    # attitude's time constants; yaw, whose moment costs ~140x more thrust, needs far more.
    Q_R_terminal: [40000.0, 40000.0, 250000.0]
    Q_omega_terminal: [60.0, 60.0, 2700.0]
  # 0 = the vehicle's gyro range (1000 deg/s for the Firefly's ADIS16448).
  omega_max_deg_s: [0.0, 0.0, 0.0]
  rate_constraints: true
  rate_penalty: {l1: 1000.0, l2: 100.0}
  # A guard beyond the position loop's 45 deg tilt limit; the penalty exceeds the multipliers.
  terminal_cone: true
  cone_angle_deg: 60.0
  cone_penalty: {l1: 10000.0, l2: 10000.0}
  integrator: {type: crouch_grossman3, exp: rodrigues, substeps: 1}
  state_space: euclidean

rti:
  # Real-time iteration: one Gauss-Newton step per control step.
  iterations_per_step: 1
  run_to_convergence: false
  max_iterations: 100
  step_tolerance: 1.0e-9
  qp_solver: condensing
  feedback_budget_s: 0.0
  orthonormality_tolerance: 1.0e-9
  projection_tolerance: 1.0e-2
  rate_sanity_factor: 10.0
  relaxed_tolerance: 1.0e-6
  clip_tolerance: 1.0e-6

governor:
  # Large errors get a flyable path instead of R_d (docs/formulation.md, section 5).
  enabled: true
  engage_angle_deg: 30.0
  release_angle_deg: 10.0
  # ... and only once the turn is braked: released at speed, the 50 ms horizon sees the
  # overshoot too late.
  release_rate_rad_s: 1.5
  # Above 1: the yaw-neutral least-norm estimate of the authority is short of what the rotors
  # give (2 l f_max against 1.5 l f_max for the hexacopter's roll). 1.1 / 0.8: flip_recovery
  # loses 2.69 m; 1.2 / 0.8 2.56 m but 4 of 50 attitude-only recoveries then overshoot.
  tilt_acceleration_fraction: 1.1
  # Braking plans with less: gyroscopic moments and the 25 ms spin-down eat into the margin.
  tilt_deceleration_fraction: 0.8
  # Braking starts as if this much later: spin-down lag (25 ms) plus a control step.
  braking_lead_s: 0.03
  yaw_acceleration_fraction: 0.6
  yaw_deceleration_fraction: 0.4
  heading_after_tilt_deg: 10.0
  rate_fraction: 0.9
  sticky_band_deg: 15.0
  # Collective while the thrust points away, as a share of sum (f_min + f_max)/2 (mid-range).
  turning_thrust_fraction: 1.0
  # The same while the thrust points more than 90 deg away (measured: less loses more altitude,
  # the turn gets slower than the push down it saves).
  inverted_thrust_fraction: 1.0
  # No yaw-rate weight while the tilt is being done: 0.35 m less altitude lost in the flip, but
  # diagonal recoveries lose the heading (see the governor's header).
  yaw_free_while_tilting: false
  # The collective schedule of the minimum-altitude-loss flip (tools/flip_floor.py): least
  # collective while the thrust points away from b3_d, most while it points toward it; the tilt
  # profile in shares of the largest moment about the tilt axis (Firefly roll: 2 l f_max).
  # Measured on flip_recovery: 2.01 m lost, against 2.69 m with the mid-range schedule above.
  altitude_saving_collective: true
  saving_acceleration_fraction: 0.6
  saving_deceleration_fraction: 0.5
  # Rotation away from b3_d (a sweep case's initial rate) is stopped with all there is.
  saving_reversal_fraction: 1.0
  # The first 10 deg of a half-turn speed up with all there is too (the optimum does, ~80 ms).
  saving_boost_fraction: 1.0
  saving_boost_band_deg: 10.0
  cone_margin: 0.1
  # Too fast toward level to stop there (a sweep case's initial rate): the path keeps the rate
  # across its tilt axis, braked at this share of the largest tilt moment, so b3 passes beside
  # up instead of through it and out the other side (seed 3 case 92: 5.29 -> 0.22 m lost).
  overshoot_cross_braking_fraction: 0.5
  # Turning away from up so fast that stopping would take b3 below the horizon, go on round
  # along the circle b3 is on (through or beside upside down) when that is back sooner
  # (1003-case sweep: docs/experiments.md).
  long_way: true
  # Coasting through level at full collective near the end of a flip (start angle 0: off).
  # Measured on flip_recovery: at 10 / 30 deg 1.89 m lost instead of 1.94 m, level 1.08 s after
  # the flip, at most 2.2 m off (1.2 m sideways) instead of 3.4 m (the overshoot past level
  # brakes the sideways speed); 100-case sweep: 77 of 103 home either way. (Before the position
  # loop's shaped way back the overshoot left the vehicle where its return flight turned faster
  # than 0.5 rad/s: recovery 1.91 s.) With noise and a 5 ms delay: 2.05 m, recovery 1.23 s.
  coast_start_angle_deg: 10.0
  coast_end_angle_deg: 30.0
  coast_rate_rad_s: 4.0
  # ... and again, at any yaw rate, whenever nearly level, falling and turning slower than this
  # about roll/pitch: not levelling the last degrees with moments the collective pays for
  # (1003-case sweep: 881 -> 883).
  coast_repeat_rate_rad_s: 0.5
  coast_thrust_fraction: 0.9
  # R_U on the governor's nodes is multiplied by this (1: as elsewhere). 10 with the coast and
  # the plan shares 0.5 / 0.4 (boost band 5 deg, lead 15 ms): 1.82 m lost on flip_recovery,
  # recovery 1.0 s, but 63 of the 100-case sweep's 103 home instead of 77 (the shares alone with
  # the coast: 1.85 m, 74 home); hence 1.
  input_weight_factor: 1.0
  # A half-turn from rest (within 15 deg of upside down, |omega| < 2 rad/s when the governor
  # engages: flip_recovery, the sweep's half-turns about x and y) flies the minimum-altitude-loss flip of
  # tools/flip_floor.py instead of the shares above: 0.52 of the largest roll moment is the one
  # long-lever rotor at f_max (0.5) and a little; braking at 0.4 with the others at full
  # collective, asked for 20 ms before the thrust points up (spin-up); R_U x 10 so the NMPC flies
  # that pattern. Ends after the coast. Measured on flip_recovery: 1.79 m lost, recovery 1.11 s
  # (1.89 m / 1.09 s without it); with noise and a 5 ms delay 1.89-1.91 m, recovery 1.21-1.44 s
  # over seeds 1-3 (2.04-2.06 m / 1.23-1.25 s without); the 100-case sweep is unchanged (77 of
  # 103, seed 2: 72). The same shares and weight for every engagement: sweep 56 of 103.
  half_turn:
    enabled: true
    tilt_band_deg: 15.0
    max_rate_rad_s: 2.0
    # ... about an axis within 15 deg of roll or pitch (the optimum is that of a planar turn;
    # about the diagonal the heavy input weight slows the heading: 1.24 s instead of 0.95 s to
    # settle an attitude-only 180 deg turn about (1, 1, 0)).
    axis_band_deg: 15.0
    acceleration_fraction: 0.52
    deceleration_fraction: 0.4
    boost_fraction: 1.5
    boost_band_deg: 7.0
    braking_lead_s: 0.01
    collective_lead_s: 0.02
    input_weight_factor: 10.0
  # Spinning about b3 faster than 3 rad/s with the tilt left above 20 deg (the sweep's fast
  # initial yaw rates), the NMPC is given one target instead of the path: the attitude turned
  # 75 deg along the plan's tilt (or all the way), heading and yaw rate free, the spin about the
  # target's b3 as its rate, the path's collective without its moments. Tilting a spinning body
  # along a straight path takes a moment J_zz |omega_z| v across it that the rotors do not have;
  # the OCP's model, which has the gyroscopic terms, steers the nutation instead. Measured on
  # the 100-case sweep (seeds 1 / 2 / 3): 89 / 86 / 89 of 103 home instead of 77 / 72 / 74;
  # before the hysteresis, step 60 deg: 87 / 85 / 89, 75 deg: 89 / 85 / 89, 90 deg (the bound,
  # where e_R's slope vanishes): 88 / 84 / 89, 120 deg: 81 (seed 1); min rate 2 or 4 rad/s: 87
  # (seed 1, step 60). flip_recovery, spiral and the squares unchanged.
  spin:
    enabled: true
    min_rate_rad_s: 3.0
    exit_angle_deg: 20.0
    step_deg: 75.0
  # Full collective while sinking near level in a yaw spin (SinkCollective in
  # nmpc/reference_governor.hpp): with b3 within max_tilt_deg of up, the position loop asking
  # for (nearly) all the thrust, |omega_z| >= min_spin_rad_s and the roll/pitch rate at most
  # max_cross_rate_rad_s, every node's U_ss is every rotor at f_max, so the NMPC levels the last
  # degrees only as far as pulling rotors off full thrust is worth it, instead of flying the
  # plan's bang-bang moments out of the collective. 1003-case sweep: 894 -> 898 home, none lost,
  # 332 cases lose less altitude (29.8 m in all); noisy 887 -> 891; seed 2 897 -> 903. Without
  # the cross-rate gate (1e9) case 449 swings out to 37 deg and crashes (895: 5 gained, 4 lost);
  # without both gates the low-yaw cases lose more (100-case sweep: case 99 2.85 -> 4.19 m); the
  # spin gate alone is not needed (0: the same 898, 1.7 m less lost in all). flip_recovery,
  # spiral and the squares unchanged.
  # Under the spin target too, with b3 within spin_target_max_tilt_deg of up (the other gates
  # as above): the spin target's collective, the path's without its moments, leaves a vehicle
  # nearly level, falling and still spinning short of full thrust. With the position loop's far
  # way back and braking floor (configs/controllers/position_lqr.yaml), 1003-case sweep: 905
  # instead of 900 (161, 324, 557, 625, 905 gained, none lost, 31.8 m less altitude lost in
  # all); noisy 901 instead of 894, seed 2 912 instead of 906. Without the far way back 879: the
  # vehicle lands 19-30 m out and is not home in time (session 15, docs/formulation.md).
  # Or, under the spin target, while the top of b3's nutation cone (the angle of the angular
  # momentum from up plus the cone's half-angle atan(|J_xy w_xy| / |J_z w_z|)) is within
  # spin_target_max_cone_deg of up, whatever the roll/pitch rate, spinning at most
  # cone_max_spin_rad_s: the cross rate swings b3 round h, so b3's tilt now is a poor gate.
  # 1003-case sweep: 907 instead of 905 (638, 913 gained, none lost, 19.2 m less lost in all);
  # from a 30 m hover 913 loses 4.54 m (5.10 before), 638 4.88 (5.22), 674 5.22 (5.43). Without
  # the spin bound (.inf) also 905: 161, 817, 88, 937, spinning at 14-17 rad/s, are thrown
  # 31-35 m and not home in the 10 s (their h turns up slowly); at 50 deg 638 is lost, 60 deg
  # is no better than 55 (session 18). max_cone_deg: the same cone gate without the spin target
  # (past its 20 deg exit, OR-ed with max_tilt_deg and the cross-rate gate): 907 -> 908 (136
  # gained, none lost, 120 of 129 changed cases lose less); noisy 903, the same; seed 2 913 ->
  # 915 (443, 902 gained, none lost); at 40 deg 907, at 62 or 68 deg the same 908.
  sink:
    max_tilt_deg: 30.0
    min_spin_rad_s: 2.0
    max_cross_rate_rad_s: 3.0
    spin_target_max_tilt_deg: 45.0
    spin_target_max_cone_deg: 55.0
    cone_max_spin_rad_s: 11.0
    max_cone_deg: 55.0

# The recovery law (include/so3nmpc/nmpc/recovery_law.hpp): when the spin target applies to a
# start inside the gates below (once per governor engagement), 32 simple feedback laws on the
# rigid body (8 of them carrying a turn away from up on the long way, past its lowest point)
# are rolled out on the model; the one that loses the least altitude is flown
# instead of the NMPC if its rollout levels (tilt under exit_tilt_deg, sinking under 5 cm/s)
# within rollout_s having lost at most max_predicted_loss_m. Below exit_tilt_deg the NMPC and
# its governor take over again, as they do if the flight loses 1 m more than that or is not
# level 0.5 s after the predicted time. Tilted beyond 90 deg and
# spinning at 3-6 rad/s about b3 the NMPC's 50 ms horizon brakes the roll/pitch turn the best
# recoveries keep (sweep case 206: 5.60 m lost from a 30 m hover, 2.20 m with the law; case
# 573, turning away: 6.18 m, 2.64 m the long way); on most spins the NMPC is better, hence the
# rollout's guard.
recovery_law:
  enabled: true
  # The rollout flies the law until level and no longer sinking, the controller hands back at
  # exit_tilt_deg to the NMPC, which arrests the sink at full collective: flown, the law loses
  # less than predicted (cases 388 and 743: 6.07 and 5.62 m predicted, 3.92 and 4.65 m lost
  # from 5 m; case 206 0.6 m less). 4.5 until session 14; 6.5 brings 388 and 743 home
  # (1003-case sweep 898 -> 900, noisy 891 -> 894, seed 2 903 -> 906, none lost) at the cost of
  # a worse law flown on a few cases the NMPC did better (+1.7 m in all over 14 cases, 319:
  # 3.06 -> 4.05 m).
  max_predicted_loss_m: 6.5
  # Faster spins keep the spin target: the law levels them with the collective the sink asks
  # for while b3 is still far from up, and throws the vehicle 18-29 m sideways.
  max_spin_rad_s: 6.0
  # Only with b3 well below the horizon, where the thrust pushes the vehicle down: chosen above
  # it the law lost 25 m more altitude than the NMPC over 119 sweep cases, chosen at 90-100 deg
  # 15.5 m more over 87, beyond 100 deg 11.6 m less over 101.
  min_tilt_deg: 100.0
  exit_tilt_deg: 20.0
  rollout_s: 2.0
  rollout_step_s: 0.005
  # Rollouts per control step while choosing: 32 laws (24 the short way, 8 the long way over
  # the bottom) in 6 steps, the best so far rolled out again each step from where the vehicle
  # is and flown meanwhile.
  laws_per_step: 6

# 0: measured from the state estimates' time stamps.
control_period_s: 0.0
# A measured attitude this far from the prepared prediction is re-planned before the feedback
# (one more preparation in that step). flip_recovery (coast off): 2.01 -> 1.94 m lost, recovery
# 1.14 s; the 100-case sweep unchanged (77 / 103).
replan_angle_deg: 20.0
