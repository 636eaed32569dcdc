# yaml-language-server: $schema=../../schemas/rpllearn.schema.json
# The feature language of navigation experiences (paper, section 3.2 and figure 4):
# each recorded step is described relative to the pose where the experience started.
kind: FeatureLanguage
name: nav_features
features:
  - name: d
    description: distance from the start pose to the point reached
    expr: hypot(x - initial(x), y - initial(y))
    unit: m
  - name: phi
    description: bearing of the point reached, relative to the start heading
    expr: angle_diff(atan2(y - initial(y), x - initial(x)), initial(theta))
    unit: deg
  - name: dtheta
    description: heading change since the start
    expr: angle_diff(theta, initial(theta))
    unit: deg
  - name: elapsed
    description: time taken to reach the point
    expr: t - t_start
    unit: s
