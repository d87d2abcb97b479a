description: "Proposed controller trots on the ball and rolls it along a straight line at 0.3 m/s"
duration: 20.0
ball:
  radius: 1.0
  mass: 2.0
  friction: 0.9
controller:
  kind: proposed
  gait: trot
reference:
  kind: line
  speed: 0.3
  heading: 0.0
