description: "Trot turning in place at 1 rad/s on flat ground"
duration: 20.0
controller:
  kind: baseline
  gait: trot
reference:
  kind: velocity
  yaw_rate: 1.0
