description: "Proposed controller trots on the ball (R = 1 m, 2 kg, mu = 0.9) and holds it in place"
duration: 60.0
ball:
  radius: 1.0
  mass: 2.0
  friction: 0.9
controller:
  kind: proposed
  gait: trot
reference:
  kind: hold
