# A skill on the ball: kick it so that it comes to rest at a point. The robot stands; only
# the kick is commanded (the control vector holds a subset of the simulator's commands).
kind: StateVariables
name: kicker_state
variables:
  - {name: rx, meaning: position(robot), dim: x, unit: m, observable: true}
  - {name: ry, meaning: position(robot), dim: y, unit: m, observable: true}
  - {name: heading, meaning: orientation(robot), unit: deg, observable: true}
  - {name: bx, meaning: position(ball), dim: x, unit: m, observable: true}
  - {name: by, meaning: position(ball), dim: y, unit: m, observable: true}
  - {name: bvx, meaning: velocity(ball), dim: x, unit: m/s, observable: true}
  - {name: bvy, meaning: velocity(ball), dim: y, unit: m/s, observable: true}
  - {name: ball_dist, meaning: distance(ball), unit: cm, observable: true}
  - {name: ball_dir, meaning: bearing(ball), unit: deg, observable: true}
  - {name: kick, meaning: command(robot), dim: kick, unit: m/s, controllable: true, bounds: [0, 3]}
percept_vector: [rx, ry, heading, bx, by, bvx, bvy, ball_dist, ball_dir]
control_vector: [kick]
---
kind: Robot
name: kicker
control_cycle: 50 ms
command_latency: 50 ms
robot_radius: 0.25 m
kick_reach: 0.1 m
kick_angle: 25 deg
max_kick_speed: 3 m/s
---
kind: World
name: pitch
x_range: [-12 m, 12 m]
y_range: [-8 m, 8 m]
ball: {radius: 0.11 m, rolling_friction: 0.4 m/s**2, wall_restitution: 0.6, perception_noise: 0.005 m}
