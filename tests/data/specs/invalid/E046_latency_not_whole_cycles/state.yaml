# yaml-language-server: $schema=../../schemas/rpllearn.schema.json
# The dynamic system model of the AGILO Pioneer I robots (paper, section 3.1).
kind: StateVariables
name: pioneer_state
description: Belief state and control signals of a Pioneer I soccer robot.
variables:
  - name: x
    meaning: position(robot)
    dim: x
    unit: m
    observable: true
    bounds: [-6.0, 6.0]
  - name: y
    meaning: position(robot)
    dim: y
    unit: m
    observable: true
    bounds: [-4.0, 4.0]
  - name: theta
    meaning: orientation(robot)
    unit: deg
    observable: true
  - name: v_trans
    meaning: velocity(robot)
    dim: translational
    unit: m/s
    observable: true
  - name: v_rot
    meaning: velocity(robot)
    dim: rotational
    unit: deg/s
    observable: true
  - name: c_trans
    meaning: command(robot)
    dim: translational
    unit: m/s
    controllable: true
    bounds: [-1.2, 1.2]
  - name: c_rot
    meaning: command(robot)
    dim: rotational
    unit: deg/s
    controllable: true
    bounds: [-400.0, 400.0]
composites:
  - name: pos
    meaning: position(robot)
    of: [x, y]
  - name: pose
    meaning: pose(robot)
    of: [x, y, theta]
percept_vector: [x, y, theta, v_trans, v_rot]
control_vector: [c_trans, c_rot]
