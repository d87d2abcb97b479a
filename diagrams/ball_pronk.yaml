description: "Proposed controller pronks on the ball, holding it in place"
duration: 20.0
ball:
  radius: 1.0
  mass: 2.0
  friction: 0.9
controller:
  kind: proposed
  gait: pronk
reference:
  kind: hold
