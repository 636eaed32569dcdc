# yaml-language-server: $schema=../../schemas/rpllearn.schema.json
# specify distribution parameters nav_distribution (paper, section 3.2).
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
# 41 rotations x 17 translations = 697 experiences.
kind: Distribution
name: medium_curves
of: nav_distribution
values:
  rotation: {systematic: {range: [20.0, 60.0], step: 1.0}}
  translation: {systematic: {range: [0.2, 1.0], step: 0.05}}
---
# The same curves without the slow ones (section 4): 41 x 9 = 369 experiences.
kind: Distribution
name: medium_curves_fast
of: nav_distribution
values:
  rotation: {systematic: {range: [20.0, 60.0], step: 1.0}}
  translation: {systematic: {range: [0.6, 1.0], step: 0.05}}
