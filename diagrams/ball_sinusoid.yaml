description: "Proposed controller rolls the ball along a sinusoid (amplitude 0.5 m, wavelength 4 m) at 0.3 m/s"
duration: 30.0
ball:
  radius: 1.0
  mass: 2.0
  friction: 0.9
controller:
  kind: proposed
  gait: trot
reference:
  kind: sinusoid
  speed: 0.3
  amplitude: 0.5
  wavelength: 4.0
