description: "Proposed controller rolls an inflated 65 cm, 1 kg yoga ball at 1600 Pa gauge (3.0 cm sag under the robot) around a circle (r = 0.5 m, 0.2 m/s)"
duration: 30.0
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
  kind: circle
  radius: 0.5
  speed: 0.2
metrics:
  settle_time: 5.0
