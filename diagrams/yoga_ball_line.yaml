description: "Proposed controller rolls an inflated 65 cm, 1 kg yoga ball at 1600 Pa gauge (3.0 cm sag under the robot) along a straight line at 0.2 m/s"
duration: 20.0
ball:
  kind: inflated
  radius: 0.325
  mass: 1.0
  shell: true
  pressure: 1600.0
  friction: 0.9
controller:
  kind: proposed
  gait: trot
reference:
  kind: line
  speed: 0.2
  heading: 0.0
