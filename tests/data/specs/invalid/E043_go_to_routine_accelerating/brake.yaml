# Braking to stop at a point, with the translational command an acceleration: a braking
# skill that velocity set-points could not express (every brake there stops alike).
kind: StateVariables
name: brake_state
variables:
  - {name: x, meaning: position(robot), dim: x, unit: m, observable: true}
  - {name: y, meaning: position(robot), dim: y, unit: m, observable: true}
  - {name: heading, meaning: orientation(robot), unit: deg, observable: true}
  - {name: speed, meaning: velocity(robot), dim: translational, unit: m/s, observable: true}
  - {name: accel, meaning: command(robot), dim: translational, unit: m/s**2, controllable: true, bounds: [-1.5, 1.5]}
percept_vector: [x, y, heading, speed]
control_vector: [accel]
---
kind: Robot
name: braking_pioneer
trans_command: acceleration
max_trans_accel: 1.5 m/s**2
---
kind: FeatureLanguage
name: brake_features
features:
  - {name: v0, description: speed when braking began, expr: "initial(speed)", unit: m/s}
  - {name: stop_dist, description: distance to where the robot came to rest, expr: "final(x) - initial(x)", unit: m}
  - {name: took, expr: "t - t_start", unit: s}
  - {name: to_go, description: time left until the robot is at rest, expr: "final(t) - t", unit: s}
---
kind: DistributionParameters
name: brake_parameters
parameters:
  x_s: {constant: -5, unit: m}
  x_brake: {constant: -3, unit: m}
  cruise: {range: [0.1, 1.2], unit: m/s}
  decel: {range: [0.2, 1.5], unit: m/s**2}
---
# 11 speeds x 27 decelerations = 297 experiences (slow ones too: a robot braking to a point
# passes every lower speed on its way)
kind: Distribution
name: brakes
of: brake_parameters
values:
  cruise: {systematic: {range: [0.1, 1.1], step: 0.1}}
  decel: {systematic: {range: [0.2, 1.5], step: 0.05}}
---
kind: ExperienceClass
name: brake_experience
learning_tasks: [stop_at]
feature_language: brake_features
parameters: brake_parameters
distribution: brakes
abstractions:
  - name: braking
    inputs: [v0, stop_dist]
    outputs: [accel]
    keep: [took, to_go]
detect:
  parameters: [decel]
  # the experience is the braking: from the brake command until the robot is at rest
  start: "accel < -0.01 m/s**2"
  end: "speed < 0.01 m/s"
  failures:
    - {name: too_long, when: "t - t_start > 10 s", handler: abort}
collect:
  plan:
    seq:
      - go_to: {pose: {x: x_s, y: 0 m, heading: 0 deg}, via: routine}
      # speed up to the cruise speed, hold it until x passes the brake point, then brake
      - drive: {accel: 1 m/s**2}
        until: speed >= cruise
      - drive: {accel: 0 m/s**2}
        until: x >= x_brake
      - drive: {accel: -decel}
        until: speed < 0.01 m/s
      - drive: {accel: 0 m/s**2}
---
kind: ControlTask
name: stop_at
description: Brake from cruising speed to come to rest at a point ahead.
goal:
  x_stop: {binds: x, unit: m}
success:
  - {name: stopped_there, when: "speed < 0.02 m/s and abs(x - x_stop) < 0.1 m"}
failure:
  - {name: stopped_short, when: "speed < 0.02 m/s and x < x_stop - 0.1 m"}
  - {name: overshot, when: "x > x_stop + 0.1 m"}
routines:
  - {name: learned, learned_from: [brake_problem]}
  # the deceleration that stops at the point: v^2 = 2 a d
  - name: physics
    outputs: {accel: "-clip(speed**2 / (2 * max(x_stop - x, 0.01 m)), 0 m/s**2, 1.5 m/s**2)"}
  # brake hard at once: stops short
  - name: full_brake
    outputs: {accel: "-1.5 m/s**2"}
evaluation:
  tasks: 60
  seed: 5
  time_limit: 15 s
  draw:
    ahead: {uniform: [0.5 m, 2.5 m]}
  initial:
    x: {uniform: [-5 m, -2 m]}
    heading: 0 deg
    # cruising
    speed: {uniform: [0.5 m/s, 1.1 m/s]}
  goal:
    # far enough to stop at most at 1.2 m/s**2 from the speed at the start
    x_stop: initial(x) + max(ahead, initial(speed)**2 / (2 * 1.2 m/s**2))
  metrics:
    - {name: stop_error, expr: "x - x_stop", unit: cm}
    - {name: distance_error, expr: "abs(x - x_stop)", unit: cm}
    - {name: time, expr: t - t_start, unit: s, on_failure: time_limit}
---
kind: LearningElement
name: brake_net
hidden_units: 6
cycles: 300
activation: tanh
learning_function: {name: rprop}
---
kind: LearningProblem
name: brake_problem
control_task: stop_at
experiences:
  class: brake_experience
  abstraction: braking
  selection:
    # one row an experience: its speed, stopping distance and brake command at the start
    where: took < 0.01 s
learning_element: brake_net
