description: "Proposed controller trots on a deformable (FEM) 65 cm, 1 kg yoga ball, 129 vertices, E 19.9 kPa (the modulus whose Hertz sag, 3.0 cm, is the 1600 Pa inflated ball's) and holds it in place"
duration: 10.0
ball:
  kind: deformable
  radius: 0.325
  mass: 1.0
  shell: false
  pressure: 1600.0
  youngs_modulus: 0.0
  poissons_ratio: 0.45
  resolution_hint: 0.0
  friction: 0.9
plant:
  time_step: 0.001
  discrete_contact_approximation: lagged
controller:
  kind: proposed
  gait: trot
reference:
  kind: hold
