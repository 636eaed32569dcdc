kind: FeatureLanguage
name: kick_features
features:
  # how far the kicked ball rolled before it came to rest: the episode's end is known here
  - {name: roll, expr: "hypot(final(bx) - initial(bx), final(by) - initial(by))", unit: m}
  - {name: took, expr: "t - t_start", unit: s}
---
kind: DistributionParameters
name: kick_parameters
parameters:
  # the ball lies in front of the robot, 5 cm from its edge
  gap: {constant: 0.05, unit: m}
  strength: {range: [0.2, 3.0], unit: m/s}
---
# 51 kicks, 0.3 .. 2.8 m/s
kind: Distribution
name: kicks
of: kick_parameters
values:
  strength: {systematic: {range: [0.3, 2.8], step: 0.05}}
---
kind: ExperienceClass
name: kick_experience
learning_tasks: [kick_to]
feature_language: kick_features
parameters: kick_parameters
distribution: kicks
abstractions:
  - name: by_roll
    inputs: [roll]
    outputs: [kick]
    keep: [took]
detect:
  parameters: [strength]
  # the experience is the ball's roll: from when it moves until it is at rest again
  start: "hypot(bvx, bvy) > 0.1 m/s"
  end: "hypot(bvx, bvy) < 0.02 m/s"
  failures:
    - {name: never_stops, when: "t - t_start > 15 s", handler: abort}
collect:
  plan:
    seq:
      - go_to: {pose: {rx: 0 m, ry: 0 m, heading: 0 deg, bx: 0.25 m + 0.11 m + gap, by: 0 m}}
      # kick until the ball rolls, then no more
      - drive: {kick: strength}
        until: "hypot(final(bvx), final(bvy)) > 0.1 m/s"
      - drive: {kick: 0 m/s}
---
kind: ControlTask
name: kick_to
description: Kick the ball so that it comes to rest within 0.3 m of a point ahead.
goal:
  bx_goal: {binds: bx, unit: m}
  by_goal: {binds: by, unit: m}
success:
  - {name: at_rest_there, when: "hypot(bvx, bvy) < 0.03 m/s and hypot(bx - bx_goal, by - by_goal) < 0.3 m"}
failure:
  - {name: at_rest_elsewhere, when: "t - t_start > 1 s and hypot(bvx, bvy) < 0.03 m/s and hypot(bx - bx_goal, by - by_goal) >= 0.3 m"}
routines:
  - {name: learned, learned_from: [kick_problem]}
  # a hand-written baseline that knows the rolling friction: v^2 = 2 a d
  - name: physics
    outputs: {kick: "sqrt(2 * friction * hypot(bx_goal - bx, by_goal - by))"}
    parameters: {friction: 0.4 m/s**2}
evaluation:
  tasks: 60
  seed: 7
  time_limit: 20 s
  draw:
    far: {uniform: [0.5 m, 6 m]}
  initial:
    rx: {uniform: [-4 m, 4 m]}
    ry: {uniform: [-3 m, 3 m]}
    heading: {uniform: [-180 deg, 180 deg]}
    bx: initial(rx) + 0.41 m * cos(initial(heading))
    by: initial(ry) + 0.41 m * sin(initial(heading))
  goal:
    bx_goal: initial(bx) + far * cos(initial(heading))
    by_goal: initial(by) + far * sin(initial(heading))
  require:
    - abs(bx_goal) < 11 m and abs(by_goal) < 7 m
  metrics:
    - {name: miss, expr: "hypot(bx - bx_goal, by - by_goal)", unit: cm}
    - {name: roll_time, expr: t - t_start, unit: s, on_failure: time_limit}
---
kind: LearningElement
name: kick_net
hidden_units: 4
cycles: 300
activation: tanh
learning_function: {name: rprop}
---
kind: LearningProblem
name: kick_problem
control_task: kick_to
experiences:
  class: kick_experience
  abstraction: by_roll
  selection:
    # one row an experience: the kick at the start of the roll
    where: took < 0.01 s
learning_element: kick_net
