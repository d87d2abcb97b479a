description: "Proposed controller holds the ball while the trunk is pushed forward, then sideways (2 N s each)"
duration: 12.0
ball:
  radius: 1.0
  mass: 2.0
  friction: 0.9
controller:
  kind: proposed
  gait: trot
reference:
  kind: hold
disturbances:
  - {time: 4.0, impulse: [2.0, 0.0, 0.0], body: trunk, duration: 0.05}
  - {time: 8.0, impulse: [0.0, 2.0, 0.0], body: trunk, duration: 0.05}
