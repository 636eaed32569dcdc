kind: DistributionParameters
name: sink_parameters
parameters:
  x0: {constant: 100, unit: mm}
  y0: {constant: -0.5, unit: m}
  yaw0: {constant: 45, unit: deg}
  speed: {range: [0.1, 1.0], unit: m/s}
  turn: {range: [-90, 90], unit: deg/s}
  hold: {range: [100, 2000], unit: ms}
---
kind: Distribution
name: grid
of: sink_parameters
values:
  speed: {list: [0.2, 0.4]}
  turn: {random: {n: 4, seed: 3, range: [-45, 45]}}
  hold: {systematic: {step: 950}}
---
kind: Distribution
name: zipped
of: sink_parameters
values:
  speed: {list: [0.3, 0.6, 0.9]}
  turn: {list: [-30, 0, 30]}
  hold: {list: [500, 1000, 1500]}
joint: [[speed, hold]]
---
kind: ExperienceClass
name: sink_experience
learning_tasks: [reach]
feature_language: sink_features
parameters: sink_parameters
distribution: grid
abstractions:
  - name: tuple_only
    inputs: [dist, bearing, v, speed_ratio, shaped, near]
  - name: mirrored
    inputs: [dist, bearing, w]
    outputs: [cv, cw]
    keep: [elapsed, heading_change, dx]
    reflect:
      when: "bearing < 0 deg and (t - t_start > 0 s or not initial(x) > 10 m)"
      negate: [bearing, cw, w, heading_change]
detect:
  parameters: [x0, y0, yaw0, hold]
  start: "hypot(x - x0, y - y0) < 5 cm and abs(angle_diff(yaw, yaw0)) < 3 deg"
  end: "t - t_start >= hold or v > 3 km/h"
  informative: "abs(w) < 2 rad/s"
  failures:
    - {name: lost, when: "abs(x) > 4900 mm", handler: restart}
    - {name: stalled, when: "t - t_start > 5 s and v < 1 cm/s", handler: abort}
  restart:
    max_attempts: 2
    perturb: {x0: 2 cm, yaw0: 1 deg}
collect:
  plan:
    seq:
      - go_to: {pose: {x: x0, y: y0, yaw: yaw0}, tolerance: 1 cm}
      - seq:
          - drive: {cv: speed, cw: turn * 0.5}
          - wait: hold
          - drive: {cv: 0 m/s, cw: 0 deg/s}
          - wait: 100 ms
---
kind: ControlTask
name: reach
goal:
  x_goal: {binds: x, unit: mm}
  y_goal: {binds: y, unit: m}
percepts: [x, y, yaw]
controls: [cv, cw]
success:
  - {name: close, when: "hypot(x - x_goal, y - y_goal) < 10 cm"}
  - {name: stopped, when: "abs(v) < 0.01 m/s and hypot(x - x_goal, y - y_goal) < 20 cm"}
failure:
  - {name: timeout, when: "t - t_start > 20 s"}
routines:
  - {name: learned, learned_from: [sink_problem]}
  - {name: pursuit, programmed: pure_pursuit, parameters: {v_max: 0.5 m/s, heading_gain: 2 1/s}}
  - name: proportional
    outputs:
      cv: "clip(gain * hypot(x - x_goal, y - y_goal), 0 m/s, 1 m/s)"
      cw: "3 * angle_diff(atan2(y_goal - y, x_goal - x), yaw) / 1 s"
    parameters: {gain: 0.8 1/s}
  - name: staged
    sequence:
      - {learned_from: [sink_problem], until: "t - t_start > 2 s or abs(angle_diff(yaw, 0 deg)) > 80 deg"}
      - programmed: pure_pursuit
evaluation:
  tasks: 8
  seed: 2
  time_limit: 20 s
  draw:
    reach: {normal: [2 m, 0.3 m]}
    side: {choice: [-1, 1]}
  initial:
    x: {uniform: [-1000 mm, 1000 mm]}
    yaw: {uniform: [-90 deg, 90 deg]}
    v: {uniform: [0 km/h, 1 km/h]}
  goal:
    x_goal: "initial(x) + reach * cos(initial(yaw))"
    y_goal: "side * reach * sin(initial(yaw))"
  require:
    - "abs(x_goal) < 4 m"
  metrics:
    - {name: miss, expr: "hypot(x - x_goal, y - y_goal)", unit: cm}
    - name: time
      expr: t - t_start
      unit: ms
      on_failure: time_limit
      lower_bound: "min_travel_time(hypot(x_goal - initial(x), y_goal - initial(y)), initial(v), max_speed, max_accel)"
---
kind: LearningElement
name: sink_net
system: torch
hidden_units: [4, 3]
cycles: 10
activation: tanh
learning_function: {name: rprop, delta0: 0.1, delta_max: 50.0, alpha: 0.0}
---
kind: LearningProblem
name: sink_problem
control_task: reach
experiences:
  class: sink_experience
  abstraction: mirrored
  distribution: zipped
  selection:
    where: "cv > 0.1 m/s"
    most_efficient: {by: elapsed, cells: {dist: 0.1 m}}
learning_element: sink_net
---
kind: World
name: sink_field
x_range: [-5 m, 5 m]
y_range: [-4 m, 4 m]
ball: {radius: 11 cm, rolling_friction: 0.3 m/s**2}
