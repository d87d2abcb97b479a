description: "Proposed controller trots on an inflated 65 cm, 1 kg yoga ball at 1600 Pa gauge (the standing robot sinks it 3.0 cm into the ground) and holds it in place"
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
  kind: hold
