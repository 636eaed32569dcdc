kind: FeatureLanguage
name: speed_features
features:
  - {name: v0, description: the speed when the new command was given, expr: "initial(speed)", unit: km/h}
  - {name: dv, description: the speed gained since, expr: "speed - initial(speed)", unit: km/h}
  - {name: took, description: time since the new command, expr: "t - t_start", unit: s}
---
kind: DistributionParameters
name: speed_parameters
parameters:
  v_start: {range: [0, 6], unit: km/h}
  v_cmd: {range: [0, 6.5], unit: km/h}
  run_up: {constant: 3, unit: s}
---
# 6 start speeds x 27 commands = 162 experiences.
kind: Distribution
name: speed_steps
of: speed_parameters
values:
  v_start: {list: [0.5, 1.5, 2.5, 3.5, 4.5, 5.5]}
  v_cmd: {systematic: {step: 0.25}}
---
kind: ExperienceClass
name: speed_change
learning_tasks: [reach_speed]
feature_language: speed_features
parameters: speed_parameters
distribution: speed_steps
abstractions:
  - name: response
    inputs: [v0, dv]
    outputs: [cmd_speed]
    keep: [took]
detect:
  parameters: [v_cmd, run_up]
  # the new command is given once the run-up is over
  start: "t >= run_up and abs(cmd_speed - v_cmd) < 0.001 km/h"
  end: "t - t_start >= 2 s"
  failures:
    - {name: left_hall, when: "abs(pos_x) > 55 m or abs(pos_y) > 55 m", handler: abort}
collect:
  plan:
    seq:
      - go_to: {pose: {pos_x: 0 m, pos_y: 0 m, yaw: 0 deg}}
      - drive: {cmd_speed: v_start, cmd_yaw: 0 deg/s}
      - wait: run_up
      - drive: {cmd_speed: v_cmd, cmd_yaw: 0 deg/s}
---
kind: ControlTask
name: reach_speed
description: Settle at a requested speed, whatever the speed and turn rate at the start.
goal:
  target: {binds: speed, unit: km/h}
success:
  # at the speed, and commanding it (not just passing through it)
  - {name: settled, when: "abs(speed - target) < 0.1 km/h and abs(cmd_speed - target) < 0.3 km/h"}
failure:
  - {name: left_hall, when: "abs(pos_x) > 55 m or abs(pos_y) > 55 m"}
routines:
  - {name: learned, learned_from: [speed_problem]}
  # a hand-written baseline without Python: command the requested speed, stop turning
  - name: set_point
    outputs: {cmd_speed: target, cmd_yaw: 0 deg/s}
  # and a proportional controller that overshoots its command
  - name: proportional
    outputs: {cmd_speed: "target + gain * (target - speed)", cmd_yaw: 0 deg/s}
    parameters: {gain: 1.5}
evaluation:
  tasks: 60
  seed: 4
  time_limit: 8 s
  initial:
    pos_x: {uniform: [-5 m, 5 m]}
    pos_y: {uniform: [-5 m, 5 m]}
    yaw: {uniform: [-180 deg, 180 deg]}
    # every test task starts while driving, most of them while turning too
    speed: {uniform: [0.5 km/h, 6 km/h]}
    yaw_rate: {normal: [0 deg/s, 15 deg/s]}
  goal:
    target: {choice: [0.5 km/h, 1 km/h, 2 km/h, 3 km/h, 4 km/h, 5 km/h, 6 km/h]}
  require:
    - abs(target - initial(speed)) > 0.5 km/h
  metrics:
    - {name: speed_error, expr: "abs(speed - target)", unit: km/h}
    - name: time
      expr: t - t_start
      unit: s
      on_failure: time_limit
      lower_bound: abs(target - initial(speed)) / max_accel
    - {name: travelled, expr: "hypot(pos_x - initial(pos_x), pos_y - initial(pos_y))", unit: m}
---
kind: LearningElement
name: speed_net
hidden_units: 6
cycles: 150
activation: tanh
learning_function: {name: rprop}
---
kind: LearningProblem
name: speed_problem
control_task: reach_speed
experiences:
  class: speed_change
  abstraction: response
  selection:
    # in the first cycles every command has gained nothing yet
    where: took >= 0.3 s
    most_efficient: {by: took, cells: {v0: 0.25 km/h, dv: 0.1 km/h}}
learning_element: speed_net
