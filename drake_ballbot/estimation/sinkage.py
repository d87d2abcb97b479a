"""How deep the stance feet sink into a soft ball: the estimator's dimples.

A foot on the inflated ball dents its wall.  Under n scheduled stance feet each
carries 1/n of the robot's weight and its centre settles depth(n) = R - r_f(n)
closer to the ball's centre than on the rigid sphere (r_f(n) the controller's
surface radius for n feet, the world's kinds.loaded_radii): 3.7 cm on four
feet, 7.5 cm on two on the 1600 Pa yoga ball.  The dimple follows its load with
the contact's own lag: Hunt-Crossley's f = k x (1 + d xdot) linearized at the
sag x0 is the spring k beside the damper k d x0, time constant tau = d x0 (5
cm/s of lag at 7.5 cm: the foot takes about half its stance to sink).  A swing
foot's dimple is gone (it lands on R).  The model needs no force sensing: the
load is the schedule's share of the weight, as the contact is the schedule's.

Where the foot grips the ball moves with its depth too: Drake puts a point
contact between the two surfaces' deepest points, k_b / (k_b + k_a) of
the depth from the foot sphere's (k_a, k_b the foot's and the ball's
geometry stiffnesses; inflated.py gives the foot the softer one), so a
deep foot turns about a point above its centre: 3.7 cm above it at 7 cm
of depth instead of r_foot below.
"""

import dataclasses as dc

import numpy as np


@dc.dataclass(frozen=True)
class FootSinkage:
    """The feet's dimples in a soft ball.

    Attributes:
        depths: a stance foot's settled depth (m) under 1, 2, 3 and 4
            stance feet.
        dissipation: the foot pair's Hunt-Crossley d (s/m); tau = d x0.
            0: the dimple follows its load at once.
        initial_depth: the feet's depth when the run starts (m).
        contact_fraction: where the foot's contact point lies along its
            depth, from the foot sphere's deepest point (0) to the ball's
            unloaded surface (1).
    """
    depths: tuple
    dissipation: float = 0.0
    initial_depth: float = 0.0
    contact_fraction: float = 0.0

    def target(self, contact):
        """Each foot's settled depth (4) under the scheduled contact."""
        stance = np.asarray(contact) > 0.5
        n = int(stance.sum())
        return np.where(stance, self.depths[n - 1] if n else 0.0, 0.0)


def sinkage_step(sinkage, depth, contact, dt):
    """The dimples after dt: each depth relaxes exactly (exponentially)
    toward its target.  Returns (depth (4), the mean sinking rate over
    the tick (4), m/s)."""
    depth = np.asarray(depth, float)
    target = sinkage.target(contact)
    tau = sinkage.dissipation * target
    # tau 0 (a swing foot, or no lag): the target at once.
    decay = np.exp(-dt / np.maximum(tau, 1e-12))
    new_depth = target + (depth - target) * decay
    rate = (new_depth - depth) / dt if dt > 0.0 else np.zeros(4)
    return new_depth, rate
