kind: ControlTask
name: reach_offset
description: Reach a point ahead and to the side of the robot.
goal:
  x_goal: {binds: px, unit: mm}
  y_goal: {binds: py, unit: mm}
success:
  - {name: reached, when: "hypot(px - x_goal, py - y_goal) < 150 mm"}
failure:
  - {name: timed_out, when: "t - t_start > 15000 ms"}
  - {name: left_hall, when: "abs(px) > 5800 mm or abs(py) > 3800 mm"}
routines:
  - {name: pursuit, programmed: pure_pursuit, parameters: {v_max: 3.6 km/h}}
  - {name: learned, learned_from: [plain_net, mirrored_net]}
  - name: p_control
    outputs:
      cmd_v: "clip(hypot(x_goal - px, y_goal - py) / 1 s, 0 km/h, 3.6 km/h)"
      cmd_w: "clip(gain * angle_diff(atan2(y_goal - py, x_goal - px), yaw), -90 deg/s, 90 deg/s)"
    parameters: {gain: 2.0 1/s}
evaluation:
  tasks: 40
  seed: 3
  time_limit: 15000 ms
  draw:
    ahead: {uniform: [600 mm, 1800 mm]}
    aside: {uniform: [-500 mm, 500 mm]}
  initial:
    px: {uniform: [-3000 mm, 3000 mm]}
    py: {uniform: [-2000 mm, 2000 mm]}
    yaw: {uniform: [-180 deg, 180 deg]}
  goal:
    x_goal: initial(px) + ahead * cos(initial(yaw)) - aside * sin(initial(yaw))
    y_goal: initial(py) + ahead * sin(initial(yaw)) + aside * cos(initial(yaw))
  metrics:
    - {name: miss, expr: "hypot(px - x_goal, py - y_goal)", unit: mm}
    - name: time
      expr: t - t_start
      unit: ms
      on_failure: time_limit
      lower_bound: "min_travel_time(hypot(x_goal - initial(px), y_goal - initial(py)), 0 m/s, max_speed, max_accel)"
    - {name: heading_change, expr: "abs(angle_diff(yaw, initial(yaw)))", unit: deg}
---
kind: LearningElement
name: side_net
hidden_units: 6
cycles: 80
activation: tanh
learning_function: {name: rprop}
---
kind: LearningProblem
name: plain_net
control_task: reach_offset
experiences:
  class: sidestep
  abstraction: plain
  selection:
    where: "fwd >= 50 mm"
    most_efficient: {by: elapsed, cells: {fwd: 25 mm, lat: 10 mm}}
learning_element: side_net
---
kind: LearningProblem
name: mirrored_net
control_task: reach_offset
experiences:
  class: sidestep
  abstraction: mirrored
  selection:
    where: "fwd >= 50 mm and elapsed > 0 ms"
    most_efficient: {by: elapsed, cells: {fwd: 25 mm, lat: 10 mm}}
learning_element: side_net
---
kind: LearningProblem
name: nan_net
control_task: reach_offset
experiences:
  class: sidestep
  abstraction: nan_in
learning_element: side_net
---
kind: LearningProblem
name: nan_sel_net
control_task: reach_offset
experiences:
  class: sidestep
  abstraction: nan_in
  selection:
    where: "not (nan_q < 0.5)"
    most_efficient: {by: inf_q, cells: {nan_q: "0.1", fwd: 20 mm}}
learning_element: side_net
