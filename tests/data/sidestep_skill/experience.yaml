kind: DistributionParameters
name: sidestep_parameters
parameters:
  x_s: {constant: -4000, unit: mm}
  y_s: {constant: 0, unit: mm}
  yaw_s: {constant: 0, unit: deg}
  speed: {range: [0.5, 4.0], unit: km/h}
  swerve: {range: [-90, 90], unit: deg/s}
  pulse: {constant: 1200, unit: ms}
  run_up: {constant: 1500, unit: ms}
---
# 15 speeds x 12 swerve rates (both signs) = 180 experiences
kind: Distribution
name: swerves
of: sidestep_parameters
values:
  speed: {systematic: {range: [0.5, 4.0], step: 0.25}}
  swerve: {list: [-90, -75, -60, -45, -30, -15, 15, 30, 45, 60, 75, 90]}
---
kind: ExperienceClass
name: sidestep
learning_tasks: [reach_offset]
feature_language: sidestep_features
parameters: sidestep_parameters
distribution: swerves
abstractions:
  - name: plain
    inputs: [fwd, lat]
    outputs: [cmd_v, cmd_w]
    keep: [elapsed, turned]
  - name: mirrored
    inputs: [fwd, lat]
    outputs: [cmd_v, cmd_w]
    keep: [elapsed, turned, bearing]
    reflect:
      when: "(lat < 0 mm and not (abs(turned) < 0.5 deg)) or (lat >= -0.0 mm and cmd_w < 0 deg/s and abs(turned) < 0.5 deg)"
      negate: [lat, cmd_w, turned, bearing]
  - name: everything
    inputs: [dist_pow, dist_h, bearing, misalign, lat_clip, side, spread, tight, cube, slope, pace, remaining, to_end, final_turn, lower, slack, rate_ok, vel, yaw_rate]
  - name: nan_in
    inputs: [nan_q, fwd]
    outputs: [cmd_w]
    keep: [inf_q]
  - name: exotic
    inputs: [z_max, z_min, z_inv, inf_q, nan_q, n_min3, n_max3, n_clip, n_sign, n_if, n_cmp, i_wrap, i_diff, i_mtt, n_mtt, neg_mtt, i_hyp, big_hyp, tiny_hyp, sq_neg, pw_half, pw_third, pw_inv, lg0, ex_big, as2, ac2, tn, lat_clip]
detect:
  parameters: [swerve, pulse, yaw_s]
  start: "abs(cmd_w - swerve) < 0.01 deg/s"
  end: "t - t_start >= 2 * pulse"
  failures:
    - {name: left_hall, when: "abs(px) > 5800 mm or abs(py) > 3800 mm", handler: restart}
    - {name: stuck, when: "t - t_start > 10000 ms", handler: abort}
  informative: "abs(angle_diff(yaw, yaw_s)) < 45 deg"
collect:
  plan:
    seq:
      - go_to: {pose: {px: x_s, py: y_s, yaw: yaw_s}}
      - drive: {cmd_v: speed, cmd_w: 0 deg/s}
      - wait: run_up
      - drive: {cmd_v: speed, cmd_w: swerve}
      - wait: pulse
      - drive: {cmd_v: speed, cmd_w: -swerve}
      - wait: pulse
      - drive: {cmd_v: 0 km/h, cmd_w: 0 deg/s}
