# A third skill, unlike navigation: reach a requested speed, starting while moving.
# Speeds in km/h, a faster robot than the Pioneer, a large hall.
kind: StateVariables
name: cart_state
variables:
  - {name: pos_x, meaning: position(robot), dim: x, unit: m, observable: true}
  - {name: pos_y, meaning: position(robot), dim: y, unit: m, observable: true}
  - {name: yaw, meaning: orientation(robot), unit: deg, observable: true}
  - {name: speed, meaning: velocity(robot), dim: translational, unit: km/h, observable: true}
  - {name: yaw_rate, meaning: velocity(robot), dim: rotational, unit: deg/s, observable: true}
  - {name: cmd_speed, meaning: command(robot), dim: translational, unit: km/h, controllable: true, bounds: [-7, 7]}
  - {name: cmd_yaw, meaning: command(robot), dim: rotational, unit: deg/s, controllable: true}
percept_vector: [pos_x, pos_y, yaw, speed, yaw_rate]
control_vector: [cmd_speed, cmd_yaw]
---
kind: Robot
name: cart
control_cycle: 50 ms
wheel_base: 0.5 m
max_wheel_speed: 2 m/s
max_trans_accel: 0.8 m/s**2
max_rot_accel: 4 rad/s**2
command_latency: 100 ms
---
kind: World
name: hall
x_range: [-60 m, 60 m]
y_range: [-60 m, 60 m]
