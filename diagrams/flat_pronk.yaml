description: "Pronk on flat ground in place (try --set reference.vx=0.5)"
duration: 10.0
controller:
  kind: baseline
  gait: pronk
reference:
  kind: velocity
  vx: 0.0
