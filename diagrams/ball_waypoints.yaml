description: "Proposed controller rolls the ball through timed waypoints (a figure eight from waypoints_figure8.csv)"
duration: 36.0
ball:
  radius: 1.0
  mass: 2.0
  friction: 0.9
controller:
  kind: proposed
  gait: trot
reference:
  kind: waypoints
  waypoints_file: waypoints_figure8.csv
