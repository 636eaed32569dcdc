# yaml-language-server: $schema=../../schemas/rpllearn.schema.json
kind: DistributionParameters
name: nav_distribution
parameters:
  x_s: {constant: -5.0, unit: m}
  y_s: {constant: -2.5, unit: m}
  theta_s: {constant: 0.0, unit: deg}
  theta_end: {constant: 90.0, unit: deg}
  rotation: {range: [1.0, 180.0], unit: deg/s}
  translation: {range: [0.0, 1.0], unit: m/s}
---
# n has a zero too many: 20 million random rotations are a typo, not a plan.
kind: Distribution
name: random_curves
of: nav_distribution
values:
  rotation: {random: {n: 20000000, seed: 1}}
  translation: {systematic: {range: [0.2, 1.0], step: 0.05}}
