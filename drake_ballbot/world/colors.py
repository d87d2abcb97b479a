"""The colours the world is drawn in (Meshcat and the replay)."""

import numpy as np

GROUND_COLOR = np.array([0.55, 0.6, 0.55, 1.0])
BALL_COLOR = np.array([0.95, 0.55, 0.15, 1.0])         # orange
BALL_STRIPE_COLOR = np.array([0.12, 0.25, 0.75, 1.0])  # blue
