# yaml-language-server: $schema=../../schemas/rpllearn.schema.json
kind: DistributionParameters
name: nav_distribution
parameters:
  x_s: {constant: -5.0, unit: m}
  y_s: {constant: -2.5, unit: m}
  theta_s: {constant: 0.0, unit: deg}
  theta_end: {range: [0.0, 180.0], unit: deg}
  rotation: {range: [1.0, 180.0], unit: deg/s}
  translation: {range: [0.0, 1.0], unit: m/s}
---
# rotation and translation vary together (9 000 001 pairs), crossed with 181 end headings.
kind: Distribution
name: joint_curves
of: nav_distribution
values:
  rotation: {random: {n: 9000001, seed: 1}}
  translation: {random: {n: 9000001, seed: 2}}
  theta_end: {systematic: {step: 1.0}}
joint: [[rotation, translation]]
