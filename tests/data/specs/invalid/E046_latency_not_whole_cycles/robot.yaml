# yaml-language-server: $schema=../../schemas/rpllearn.schema.json
# The simulated Pioneer I (dynamics in the spirit of those learned from the real robots).
kind: Robot
name: pioneer1
control_cycle: 0.1 s
command_latency: 0.15 s
wheel_base: 0.33 m
max_wheel_speed: 1.2 m/s
max_trans_accel: 1.5 m/s**2
max_rot_accel: 6 rad/s**2
actuation_noise: 0.02
perception_noise_xy: 0.005 m
perception_noise_theta: 0.1 deg
perception_noise_v: 0.005 m/s
perception_noise_omega: 0.3 deg/s
---
kind: World
name: robocup_field
x_range: [-6 m, 6 m]
y_range: [-4 m, 4 m]
