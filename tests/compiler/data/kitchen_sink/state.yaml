# A "kitchen sink" project: every construct the compiler lowers, in small.
kind: StateVariables
name: sink_state
variables:
  - {name: x, meaning: position(robot), dim: x, unit: mm, observable: true, bounds: [-5000, 5000]}
  - {name: y, meaning: position(robot), dim: y, unit: m, observable: true}
  - {name: yaw, meaning: orientation(robot), dim: yaw, unit: deg, observable: true}
  - {name: v, meaning: velocity(robot), dim: translational, unit: km/h, observable: true}
  - {name: w, meaning: velocity(robot), dim: rotational, unit: rad/s, observable: true}
  - {name: ball_x, meaning: position(ball), dim: x, unit: m, observable: true}
  - {name: cv, meaning: command(robot), dim: translational, unit: m/s, controllable: true}
  - {name: cw, meaning: command(robot), dim: rotational, unit: deg/s, controllable: true}
composites:
  - {name: pose, meaning: pose(robot), of: [x, y, yaw]}
  - {name: x_pair, of: [x, ball_x]}
percept_vector: [x, y, yaw, v, w, ball_x]
control_vector: [cv, cw]
---
kind: FeatureLanguage
name: sink_features
features:
  - {name: dx, expr: "x - initial(x)", unit: cm}
  - {name: dist, expr: "sqrt(dx**2 + (y - initial(y))**2)", unit: m}
  - {name: bearing, expr: "wrap_angle(atan2(y - initial(y), x - initial(x)) - initial(yaw))", unit: deg}
  - {name: speed_ratio, expr: "clip(v / 1 m/s, 0, 2)", unit: ""}
  - {name: shaped, expr: "max(abs(sin(yaw)), cos(yaw), 0.1) * exp(-dist / 1 m) + log(1 + abs(sign(w)))", unit: ""}
  - {name: heading_change, expr: "angle_diff(yaw, initial(yaw))", unit: rad}
  - {name: near, expr: "min(dist, 3 m) if dist > 0.5 m else 0 m", unit: mm}
  - {name: elapsed, expr: "t - initial(t)", unit: ms}
