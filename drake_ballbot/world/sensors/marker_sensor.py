"""MarkerBallSensor: motion capture of the deformable ball from markers.

On the FEM ball there is no rigid body whose pose a tracker could report:
the tracker sees markers on the surface. At every capture this sensor
reads the markers' positions p_WM from the FEM nodes (a few surface
vertices, markers.choose_markers), adds white noise N(0, marker_noise^2)
per axis to each, and fits the ball's pose as the best rigid transform of
the markers' reference positions (the undeformed mesh) onto the measured
ones (markers.fit_rigid_transform). Where the surface is dimpled under a
foot or flattened on the ground, the markers there move with it and the
fit follows them: the frame is what a real mocap system would deliver, not
the mass-weighted fit of all nodes that `ball_state` holds.

Timing, latency, dropouts and the frame's layout are BallSensor's (the
estimator reads the two alike). Every marker is seen in every frame (no
occlusion by the robot or the ground), a simplification.

Input ports:
    node_positions (3N): the FEM ball's node positions in world
        (DeformableBallState's `node_positions`).
Output ports:
    ball_measurement (9): the newest frame that has arrived: [valid,
        capture time (s), p_WC (m), quaternion wxyz].

Args:
    config: sensors.ball (rate, latency, markers, marker_noise; its
        position_noise and orientation_noise are the rigid ball's).
    reference_positions: (N, 3) the nodes at registration
        (DeformableBall.reference_positions); marker i's r_CM is its
        reference position minus `reference_centre`.
    marker_indices: which nodes carry markers.
    reference_centre: p_WC at registration (the nodes' mass-weighted
        centroid, as `ball_state` has it), so that both report the same
        centre for the undeformed ball.
    dropout_rate, seed: as BallSensor's.
"""

import numpy as np

from drake_ballbot.world.sensors.ball_sensor import BallSensor
from drake_ballbot.world.sensors.markers import fit_rigid_transform
from drake_ballbot.world.sensors.noise import IndexedNoise


class MarkerBallSensor(BallSensor):
    """Frames of the ball's pose fitted to noisy surface markers (module
    docstring)."""

    def __init__(self, config, reference_positions, marker_indices,
                 reference_centre, *, dropout_rate=0.0, seed=0):
        reference_positions = np.asarray(reference_positions, dtype=float)
        super().__init__(config, dropout_rate=dropout_rate, seed=seed,
                         input_port=("node_positions",
                                     reference_positions.size))
        self.marker_indices = np.asarray(marker_indices, dtype=int)
        self.r_CM = (reference_positions[self.marker_indices]
                     - np.asarray(reference_centre, dtype=float))
        self._marker_noise = config.marker_noise
        self._marker_samples = IndexedNoise(seed, "ball_markers",
                                            self.r_CM.size)

    def marker_positions(self, nodes, j):
        """p_WM (M, 3) of capture j: the marked nodes of `nodes` (3N) plus
        that capture's noise."""
        noise = self._marker_samples.sample(j).reshape(-1, 3)
        return (np.asarray(nodes).reshape(-1, 3)[self.marker_indices]
                + self._marker_noise * noise)

    def measure(self, nodes, j):
        """Frame j from the node positions (3N): the fitted pose."""
        R_WC, p_WC = fit_rigid_transform(self.r_CM,
                                         self.marker_positions(nodes, j))
        return self.frame(j, p_WC, R_WC)
