# yaml-language-server: $schema=../../../../../schemas/rpllearn.schema.json
kind: FeatureLanguage
name: dock_features
features:
  - name: along_to_go
    description: distance to where the robot came to rest, along its current heading
    expr: "(final(x) - x) * cos(heading) + (final(y) - y) * sin(heading)"
    unit: mm
  - name: heading_to_go
    description: heading change still to come
    expr: "angle_diff(final(heading), heading)"
    unit: deg
  - {name: elapsed, expr: "t - t_start", unit: s}
  - name: to_go
    description: time left until the robot is docked
    expr: "final(t) - t"
    unit: ms
---
kind: DistributionParameters
name: dock_parameters
parameters:
  x_dock: {constant: 0, unit: mm}
  h_dock: {constant: 0, unit: deg}
  d: {range: [200, 2500], unit: mm}
  h0: {range: [-15, 15], unit: deg}
  a: {range: [50, 1200], unit: mm/s**2}
---
# systematic distances x random heading offsets x listed accelerations:
# 13 x 10 x 4 = 520 episodes; the gentlest acceleration from far away times out.
kind: Distribution
name: approaches
of: dock_parameters
values:
  d: {systematic: {range: [400, 1600], step: 100}}
  h0: {random: {n: 10, seed: 7}}
  a: {list: [100, 200, 400, 700]}
---
kind: ExperienceClass
name: dock_experience
learning_tasks: [dock]
feature_language: dock_features
parameters: dock_parameters
distribution: approaches
abstractions:
  - name: time_to_go
    inputs: [along_to_go, heading_to_go, speed, turn_rate, acc]
    outputs: [to_go]
    keep: [elapsed]
detect:
  parameters: [x_dock, h_dock]
  start: "acc > 1 mm/s**2"
  # at rest again
  end: "t - t_start > 300 ms and abs(speed) < 20 mm/s and abs(turn_rate) < 3 deg/s"
  informative: "abs(x - x_dock) < 400 mm and abs(angle_diff(heading, h_dock)) < 5 deg"
  failures:
    - {name: time_out, when: "t - t_start > 8 s", handler: abort}
    - {name: drifted, when: "abs(y) > 300 mm", handler: abort}
collect:
  plan:
    seq:
      - go_to: {pose: {x: x_dock - d, y: 0 mm, heading: h_dock + h0}}
      # bang-bang rest to rest: the translation and the turn take the same time
      # sqrt(d / a) to accelerate and as long to brake
      - drive: {acc: a, ang_acc: "-sign(h0) * abs(h0) * a / d"}
      # + half a cycle: a wait of a whole number of cycles lasts one cycle more or less
      # depending on when it starts (float time), which spoils the symmetry
      - wait: sqrt(d / a) + 50 ms
      - drive: {acc: -a, ang_acc: "sign(h0) * abs(h0) * a / d"}
      # + half a cycle: a wait of a whole number of cycles lasts one cycle more or less
      # depending on when it starts (float time), which spoils the symmetry
      - wait: sqrt(d / a) + 50 ms
      - drive: {acc: 0 mm/s**2, ang_acc: 0 deg/s**2}
      - wait: 2 s
