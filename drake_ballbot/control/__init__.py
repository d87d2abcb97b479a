"""The controller, the controller's side: one sub-folder a stage
(reference/, feet/, mpc/, wbic/), the controller-side robot and ball
models, the signals, the stand controller and the wiring (controller.py).
Builds without the simulated world (world/)."""
