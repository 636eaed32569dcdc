kind: Robot
name: pioneer2
wheel_base: 0.4 m
