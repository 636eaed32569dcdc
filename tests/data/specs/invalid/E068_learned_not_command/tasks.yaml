# yaml-language-server: $schema=../../../../../schemas/rpllearn.schema.json
kind: ControlTask
name: dock
description: Come to rest at the docking point with the docking heading.
goal:
  x_dock: {binds: x, unit: mm}
  y_dock: {binds: y, unit: mm}
  h_dock: {binds: heading, unit: deg}
percepts: [x, y, heading, speed, turn_rate]
controls: [acc, ang_acc]
success:
  - name: docked
    when: >-
      hypot(x - x_dock, y - y_dock) < 60 mm and abs(angle_diff(heading, h_dock)) < 3 deg
      and abs(speed) < 10 mm/s
failure:
  - name: lost
    when: hypot(x - x_dock, y - y_dock) > 3000 mm
routines:
  # critically damped PD, natural frequency 2 1/s
  - name: pd_fast
    outputs:
      acc: "(2 1/s)**2 * ((x_dock - x) * cos(heading) + (y_dock - y) * sin(heading)) - 2 * 2 1/s * speed"
      ang_acc: "16 1/s**2 * angle_diff(h_dock, heading) - 8 1/s * turn_rate"
  # the same with a parameter gain: slow
  - name: pd_slow
    parameters: {k: 0.8 1/s}
    outputs:
      acc: "k**2 * ((x_dock - x) * cos(heading) + (y_dock - y) * sin(heading)) - 2 * k * speed"
      ang_acc: "16 1/s**2 * angle_diff(h_dock, heading) - 8 1/s * turn_rate"
  - name: learned
    learned_from: [ttg_problem]
evaluation:
  tasks: 40
  seed: 3
  time_limit: 10 s
  draw:
    dist: {uniform: [400 mm, 2000 mm]}
  initial:
    x: {uniform: [-2000 mm, 0 mm]}
    y: {uniform: [-500 mm, 500 mm]}
    heading: {uniform: [-10 deg, 10 deg]}
  goal:
    x_dock: initial(x) + dist
    y_dock: initial(y)
    h_dock: 0 deg
  metrics:
    - {name: position_error, expr: "hypot(x - x_dock, y - y_dock)", unit: mm}
    - {name: heading_error, expr: "abs(angle_diff(heading, h_dock))", unit: deg}
    - name: time
      expr: t - t_start
      unit: s
      on_failure: time_limit
      # bang-bang from rest to rest
      lower_bound: "2 * sqrt(hypot(x_dock - initial(x), y_dock - initial(y)) / max_accel)"
