description: "Proposed controller rolls the ball around a circle (r = 0.7 m, 0.3 m/s), the paper's main scenario"
duration: 40.0
ball:
  radius: 1.0
  mass: 2.0
  friction: 0.9
controller:
  kind: proposed
  gait: trot
reference:
  kind: circle
  radius: 0.7
  speed: 0.3
metrics:
  settle_time: 5.0
