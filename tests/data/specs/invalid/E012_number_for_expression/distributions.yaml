# yaml-language-server: $schema=../../schemas/rpllearn.schema.json
# specify distribution parameters nav_distribution (paper, section 3.2).
kind: DistributionParameters
name: nav_distribution
parameters:
  x_s: {constant: -5.0, unit: m}
  y_s: {constant: -2.5, unit: m}
  theta_s: {constant: 0.0, unit: deg}
  # The paper's curves end at 90 deg; the Bezier navigation hands the approach routine
  # targets up to about 85 deg to the side, which curves to 170 deg cover.
  theta_end: {constant: 170.0, unit: deg}
  rotation: {range: [1.0, 180.0], unit: deg/s}
  translation: {range: [0.0, 1.2], unit: m/s}
---
# 41 rotations x 21 translations = 861 experiences (the paper: 20..60 deg/s, 0.2..1.0 m/s;
# wider here, so that the routines know the tight and the fast curves the navigation needs).
kind: Distribution
name: medium_curves
of: nav_distribution
values:
  rotation: {systematic: {range: [20.0, 180.0], step: 4.0}}
  translation: {systematic: {range: [0.2, 1.2], step: 0.05}}
---
# The same curves without the slow ones (section 4): 41 x 13 = 533 experiences.
kind: Distribution
name: medium_curves_fast
of: nav_distribution
values:
  rotation: {systematic: {range: [20.0, 180.0], step: 4.0}}
  translation: {systematic: {range: [0.6, 1.2], step: 0.05}}
