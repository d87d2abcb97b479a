description: "Stand controller on the ball (R = 1 m, 2 kg): the robot falls, and the fall is reported"
duration: 10.0
ball:
  radius: 1.0
  mass: 2.0
  friction: 0.9
controller:
  kind: stand
reference:
  kind: hold
