description: "Proposed controller bounds on the ball, holding it in place"
duration: 20.0
ball:
  radius: 1.0
  mass: 2.0
  friction: 0.9
controller:
  kind: proposed
  gait: bound
reference:
  kind: hold
