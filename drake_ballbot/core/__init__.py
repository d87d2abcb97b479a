"""The facts everyone shares, the bottom floor: the robot's description and
its leg kinematics (robot.py), rotations, the control ticks' timing
(ticks.py), the shipped files (resources.py) and the compiled-kernel
machinery (jit.py).  Imports nothing else of the package."""
