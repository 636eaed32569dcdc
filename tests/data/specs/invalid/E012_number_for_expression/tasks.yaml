# yaml-language-server: $schema=../../schemas/rpllearn.schema.json
# Control tasks (paper, section 3.3): approach a point, and navigate to a pose.
kind: ControlTask
name: navigate_without_orientation
description: Approach a target point; the orientation at the target does not matter.
goal:
  x_goal: {binds: x, unit: m}
  y_goal: {binds: y, unit: m}
percepts: [x, y, theta, v_trans, v_rot]
controls: [c_trans, c_rot]
success:
  - name: reached
    when: hypot(x - x_goal, y - y_goal) < 0.15 m
failure:
  - name: time_out
    when: t - t_start > 30 s
  - name: out_of_bounds
    when: abs(x) > 6 m or abs(y) > 4 m
routines:
  - name: pure_pursuit
    programmed: pure_pursuit
  - name: learned
    learned_from: [variant_1, variant_2, variant_3]
---
kind: ControlTask
name: navigate_with_orientation
description: Reach a goal pose along a Bezier curve with heuristic control points.
goal:
  x_goal: {binds: x, unit: m}
  y_goal: {binds: y, unit: m}
  theta_goal: {binds: theta, unit: deg}
percepts: [x, y, theta, v_trans, v_rot]
controls: [c_trans, c_rot]
success:
  - name: reached
    # a goal pose: the position and the orientation
    when: hypot(x - x_goal, y - y_goal) < 0.2 m and abs(angle_diff(theta, theta_goal)) < 5 deg
failure:
  - name: time_out
    when: t - t_start > 40 s
  - name: out_of_bounds
    when: abs(x) > 6 m or abs(y) > 4 m
routines:
  - name: bezier
    sequence:
      # The programmed part: a Bezier curve to the goal pose, whose intermediate targets the
      # approach routine of navigate_without_orientation (learned or programmed) drives to.
      - programmed: bezier
        subtask: navigate_without_orientation
        parameters:
          # the intermediate target: this far along the curve (less near the goal), visible
          lookahead: 1.2 m
          # control points at this fraction of the start-goal distance
          handle: 0.5
        until: hypot(x - x_goal, y - y_goal) < 0.15 m
      # A curve passed beside the goal: drive the last decimetres slowly.
      - programmed: pure_pursuit
        parameters: {v_max: 0.3 m/s}
        until: hypot(x - x_goal, y - y_goal) < 0.1 m
      # The final alignment: turn on the spot to the goal heading.
      - programmed: turn
evaluation:
  # random start and goal poses (the same for every routine), 1 m away from the edges
  tasks: 100
  seed: 0
  time_limit: 40 s
  draw:
    distance: {uniform: [1.5 m, 5 m]}
    bearing: {uniform: [-180 deg, 180 deg]}
  initial:
    x: {uniform: [-5 m, 5 m]}
    y: {uniform: [-3 m, 3 m]}
    theta: {uniform: [-180 deg, 180 deg]}
  goal:
    x_goal: initial(x) + distance * cos(bearing)
    y_goal: initial(y) + distance * sin(bearing)
    theta_goal: {uniform: [-180 deg, 180 deg]}
  require:
    - abs(x_goal) <= 5 m and abs(y_goal) <= 3 m
  metrics:
    - name: position_error
      expr: hypot(x - x_goal, y - y_goal)
      unit: m
    - name: angle_deviation
      expr: abs(angle_diff(theta, theta_goal))
      unit: deg
    - name: time
      expr: t - t_start
      unit: s
      on_failure: time_limit
      # the straight line at top speed, or the turn at top turn rate, from rest
      lower_bound: >-
        max(min_travel_time(hypot(x_goal - initial(x), y_goal - initial(y)), 0 m/s, max_speed,
        max_accel), min_travel_time(abs(angle_diff(theta_goal, initial(theta))), 0 deg/s,
        max_turn_rate, max_turn_accel))
