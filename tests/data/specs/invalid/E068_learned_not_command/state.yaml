# yaml-language-server: $schema=../../../../../schemas/rpllearn.schema.json
# Docking: a Pioneer in acceleration command mode comes to rest at a docking point with a
# given heading. Lengths in mm, angles in deg, accelerations in mm/s**2 and deg/s**2.
kind: StateVariables
name: dock_state
variables:
  - {name: x, meaning: position(robot), dim: x, unit: mm, observable: true}
  - {name: y, meaning: position(robot), dim: y, unit: mm, observable: true}
  - {name: heading, meaning: orientation(robot), unit: deg, observable: true}
  - {name: speed, meaning: velocity(robot), dim: translational, unit: mm/s, observable: true}
  - {name: turn_rate, meaning: velocity(robot), dim: rotational, unit: deg/s, observable: true}
  - {name: acc, meaning: command(robot), dim: translational, unit: mm/s**2, controllable: true, bounds: [-1200, 1200]}
  - {name: ang_acc, meaning: command(robot), dim: rotational, unit: deg/s**2, controllable: true, bounds: [-300, 300]}
composites:
  - {name: pose, meaning: pose(robot), of: [x, y, heading]}
percept_vector: [x, y, heading, speed, turn_rate]
control_vector: [acc, ang_acc]
---
kind: Robot
name: docking_pioneer
control_cycle: 100 ms
trans_command: acceleration
rot_command: acceleration
max_trans_accel: 1200 mm/s**2
max_rot_accel: 300 deg/s**2
# a well calibrated drive
actuation_noise: 0.002
---
kind: World
name: lab
x_range: [-4000 mm, 4000 mm]
y_range: [-3000 mm, 3000 mm]
