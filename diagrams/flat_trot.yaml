description: "Trot on flat ground at 0.5 m/s (baseline MPC + WBIC stack)"
duration: 20.0
controller:
  kind: baseline
  gait: trot
reference:
  kind: velocity
  vx: 0.5
