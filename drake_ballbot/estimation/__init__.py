"""What a controller computes from the sensors: the state estimator
(estimator.py), its trunk, orientation and ball filters, the feet's
sinkage, and the truth mixer that takes chosen parts of the true state
instead.  One LeafSystem per module; the filters are plain functions and
classes it uses."""
