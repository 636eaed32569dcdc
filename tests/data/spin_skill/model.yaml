# A second, different skill: turning in place to face a heading, in cm and rad.
kind: StateVariables
name: turtle_state
variables:
  - {name: px, meaning: position(robot), dim: x, unit: cm, observable: true}
  - {name: py, meaning: position(robot), dim: y, unit: cm, observable: true}
  - {name: heading, meaning: orientation(robot), unit: rad, observable: true}
  - {name: speed, meaning: velocity(robot), dim: translational, unit: cm/s, observable: true}
  - {name: turn_rate, meaning: velocity(robot), dim: rotational, unit: rad/s, observable: true}
  - {name: cmd_speed, meaning: command(robot), dim: translational, unit: cm/s, controllable: true}
  - {name: cmd_turn, meaning: command(robot), dim: rotational, unit: rad/s, controllable: true}
percept_vector: [px, py, heading, speed, turn_rate]
control_vector: [cmd_speed, cmd_turn]
---
kind: FeatureLanguage
name: spin_features
features:
  - {name: turned, expr: "angle_diff(heading, initial(heading))", unit: rad}
  - {name: drift, expr: "hypot(px - initial(px), py - initial(py))", unit: cm}
  - {name: duration, expr: "t - t_start", unit: ms}
---
kind: Robot
name: small_diff_drive
control_cycle: 50 ms
wheel_base: 25 cm
max_wheel_speed: 80 cm/s
command_latency: 50 ms
---
kind: World
name: lab_floor
x_range: [-300 cm, 300 cm]
y_range: [-200 cm, 200 cm]
