"""One experiment: the simulation that puts world and controller together
(simulation.py, interface.py), the fall monitor, the metrics, the outputs
(plots, replay, logs, provenance) and the diagram's picture."""
