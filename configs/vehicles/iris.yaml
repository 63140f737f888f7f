# 3DR Iris quadrotor (X) as modelled in the PX4 SITL Gazebo iris model. Schema: see firefly.yaml.
# Rotor order and spins follow that model and PX4's quad-X mixer: 0 front-right CCW,
# 1 rear-left CCW, 2 front-left CW, 3 rear-right CW (diagonal pairs co-rotate). The arms are
# not symmetric: 0.22 m to the side in front, 0.20 m behind.
name: iris
mass_kg: 1.535
inertia_kgm2: [0.029125, 0.029125, 0.055225]

rotors:
  - {x_m: 0.13, y_m: -0.22, spin: ccw}
  - {x_m: -0.13, y_m: 0.20, spin: ccw}
  - {x_m: 0.13, y_m: 0.22, spin: cw}
  - {x_m: -0.13, y_m: -0.20, spin: cw}

thrust_constant_N_s2_per_rad2: 5.84e-6
moment_constant_m: 0.06
rotor_speed_max_rad_s: 1100          # f_max = 5.84e-6 x 1100^2 = 7.066 N per rotor
body_rate_max_deg_s: 2000            # assumed: a typical 2000 deg/s MEMS gyro range
motor_tau_up_s: 0.0125
motor_tau_down_s: 0.025
rotor_drag_coefficient_N_s2_per_rad_m: 1.75e-4   # the SITL model's rotorDragCoefficient
