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
# Each parameter's values are few enough; their cross product is 16 001 x 8 001.
kind: Distribution
name: dense_curves
of: nav_distribution
values:
  rotation: {systematic: {range: [20.0, 180.0], step: 0.01}}
  translation: {systematic: {range: [0.2, 1.0], step: 0.0001}}
