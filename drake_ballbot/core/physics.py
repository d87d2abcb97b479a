"""The physical constants every model shares."""

GRAVITY = 9.81   # m/s^2: the plant's (Drake's default) and every model's
