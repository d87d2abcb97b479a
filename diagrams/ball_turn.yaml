description: "Proposed controller turns in place on the ball at 0.5 rad/s, holding the ball"
duration: 20.0
ball:
  radius: 1.0
  mass: 2.0
  friction: 0.9
controller:
  kind: proposed
  gait: trot
reference:
  kind: turn
  yaw_rate: 0.5
