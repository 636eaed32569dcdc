kind: ExperienceClass
name: spin_experience
learning_tasks: [face_heading]
feature_language: spin_features
parameters: spin_parameters
distribution: spins
abstractions:
  - name: by_turn
    inputs: [turned]
    outputs: [cmd_turn]
    keep: [duration, drift]
  - name: mirrored
    inputs: [turned]
    outputs: [cmd_turn]
    keep: [duration]
    reflect: {when: "turned < 0 rad", negate: [turned, cmd_turn]}
detect:
  parameters: [home_x, home_y, home_heading, run_time]
  start: "hypot(px - home_x, py - home_y) < 3 cm"
  end: "t - t_start >= run_time"
  failures:
    - {name: slipped, when: "hypot(px - home_x, py - home_y) > 50 cm", handler: abort}
collect:
  plan:
    seq:
      - go_to: {pose: {px: home_x, py: home_y, heading: home_heading}, tolerance: 2 cm}
      - drive: {cmd_speed: 0 cm/s, cmd_turn: spin}
      - wait: run_time + 1 s
---
kind: DistributionParameters
name: spin_parameters
parameters:
  home_x: {constant: 0, unit: cm}
  home_y: {constant: 0, unit: cm}
  home_heading: {constant: 0.5, unit: rad}
  spin: {range: [-2.5, 2.5], unit: rad/s}
  run_time: {range: [0.5, 3.0], unit: s}
---
# 30 random spin rates x 3 durations = 90 experiences.
kind: Distribution
name: spins
of: spin_parameters
values:
  spin: {random: {n: 30, seed: 11}}
  run_time: {systematic: {range: [1.0, 2.0], step: 0.5}}
---
# Spin rate and duration vary together: 5 experiences.
kind: Distribution
name: paired_spins
of: spin_parameters
values:
  spin: {list: [-2.0, -1.0, 0.5, 1.5, 2.5]}
  run_time: {list: [2.0, 2.5, 1.5, 1.0, 0.8]}
joint: [[spin, run_time]]
---
kind: ControlTask
name: face_heading
goal:
  heading_goal: {binds: heading, unit: rad}
percepts: [heading, turn_rate]
controls: [cmd_speed, cmd_turn]
success:
  - {name: facing, when: "abs(angle_diff(heading, heading_goal)) < 0.05 rad"}
failure:
  - {name: too_slow, when: "t - t_start > 10 s"}
routines:
  - {name: learned_turn, learned_from: [spin_problem]}
  # the programmed turn on the spot, as a baseline
  - {name: programmed_turn, programmed: turn, parameters: {tolerance: 0.02 rad}}
evaluation:
  tasks: 50
  seed: 3
  time_limit: 10 s
  initial:
    px: {uniform: [-100 cm, 100 cm]}
    py: {uniform: [-100 cm, 100 cm]}
    heading: {uniform: [-3.14 rad, 3.14 rad]}
    # every test task starts while the robot turns, one way or the other
    turn_rate: {uniform: [-1.5 rad/s, 1.5 rad/s]}
  goal:
    heading_goal: {uniform: [-3.14 rad, 3.14 rad]}
  metrics:
    - {name: heading_error, expr: "abs(angle_diff(heading, heading_goal))", unit: deg}
    - name: time
      expr: t - t_start
      unit: s
      on_failure: time_limit
      # the turn at top rate, helped by the initial turn where it goes the right way
      lower_bound: >-
        min_travel_time(abs(angle_diff(heading_goal, initial(heading))),
        sign(angle_diff(heading_goal, initial(heading))) * initial(turn_rate),
        max_turn_rate, max_turn_accel)
    - {name: drift, expr: "hypot(px - initial(px), py - initial(py))", unit: cm}
---
kind: LearningElement
name: spin_net
system: torch
hidden_units: [8]
cycles: 200
activation: tanh
learning_function: {name: rprop, delta0: 0.05, delta_max: 10.0, alpha: 4.0}
inputs: 1
outputs: 1
---
kind: LearningProblem
name: spin_problem
control_task: face_heading
experiences:
  class: spin_experience
  abstraction: mirrored
  distribution: spins
  selection:
    most_efficient: {by: duration, cells: {turned: 0.05 rad}}
learning_element: spin_net
