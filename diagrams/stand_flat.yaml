description: "Stand controller (joint PD) on flat ground: the smoke test of the wiring"
duration: 10.0
controller:
  kind: stand
