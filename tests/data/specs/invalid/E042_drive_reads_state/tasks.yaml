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
    when: hypot(x - x_goal, y - y_goal) < 0.2 m
failure:
  - name: time_out
    when: t - t_start > 40 s
  - name: out_of_bounds
    when: abs(x) > 6 m or abs(y) > 4 m
routines:
  - name: bezier
    programmed: bezier
    subtask: navigate_without_orientation
