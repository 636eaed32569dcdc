# A lane-change ("sidestep") skill of a differential-drive robot, in mm, km/h, deg and ms.
kind: StateVariables
name: sidestep_state
variables:
  - {name: px, meaning: position(robot), dim: x, unit: mm, observable: true}
  - {name: py, meaning: position(robot), dim: y, unit: mm, observable: true}
  - {name: yaw, meaning: orientation(robot), unit: deg, observable: true}
  - {name: vel, meaning: velocity(robot), dim: translational, unit: km/h, observable: true}
  - {name: yaw_rate, meaning: velocity(robot), dim: rotational, unit: deg/s, observable: true}
  - {name: cmd_v, meaning: command(robot), dim: translational, unit: km/h, controllable: true, bounds: [-4.3, 4.3]}
  - {name: cmd_w, meaning: command(robot), dim: rotational, unit: deg/s, controllable: true, bounds: [-120, 120]}
percept_vector: [px, py, yaw, vel, yaw_rate]
control_vector: [cmd_v, cmd_w]
---
kind: Robot
name: sidestepper
control_cycle: 100 ms
wheel_base: 330 mm
max_wheel_speed: 4.32 km/h
max_trans_accel: 1500 mm/s**2
max_rot_accel: 300 deg/s**2
command_latency: 100 ms
---
kind: World
name: hall
x_range: [-6000 mm, 6000 mm]
y_range: [-4000 mm, 4000 mm]
