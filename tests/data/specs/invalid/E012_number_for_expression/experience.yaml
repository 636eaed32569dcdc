# yaml-language-server: $schema=../../schemas/rpllearn.schema.json
# def-experience-class nav_experience (paper, section 3.2).
kind: ExperienceClass
name: nav_experience
learning_tasks: [navigate_without_orientation]
feature_language: nav_features
parameters: nav_distribution
distribution: medium_curves
abstractions:
  - name: plain
    inputs: [d, phi]
    outputs: [c_trans, c_rot]
    keep: [elapsed, dtheta]
  - name: reflected
    inputs: [d, phi]
    outputs: [c_trans, c_rot]
    keep: [elapsed, dtheta]
    reflect:
      # symmetry about the robot's x-axis (figure 5): a right turn is a mirrored left turn
      when: phi < 0 deg
      negate: [phi, c_rot, dtheta]
detect:
  parameters: [x_s, y_s, theta_s, theta_end]
  start: hypot(x - x_s, y - y_s) < 0.05 m and abs(angle_diff(theta, theta_s)) < 2 deg
  end: angle_diff(theta, theta_end) >= 0 deg
  failures:
    - name: out_of_bounds
      when: abs(x) > 6 m or abs(y) > 4 m
      handler: restart
    - name: time_out
      when: t - t_start > 12 s
      handler: abort
  restart:
    max_attempts: 3
    perturb:
      x_s: 0.1 m
      y_s: 0.1 m
collect:
  plan:
    seq:
      - go_to:
          pose: {x: x_s, y: y_s, theta: theta_s}
      - wait: 600
      - drive: {c_trans: translation, c_rot: rotation}
