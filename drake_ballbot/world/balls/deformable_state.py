"""DeformableBallState: a deformable ball's nodes as a rigid ball's state.

Everything downstream of the plant (sensors, estimator, controller, logs)
reads the ball as a free rigid body: `ball_state` (13) = [quaternion wxyz,
p_WC (3), w_WC (3), v_WC (3)], as `plant.get_state_output_port(ball)`
gives it. This system makes that vector from the FEM ball's node
positions, which the plant reports on its `deformable_body_configuration`
output (a GeometryConfigurationVector: the 3N world positions of each
deformable geometry's vertices, keyed by GeometryId). The plant has no
output with the node velocities, so they are the nodes' displacement over
one plant step: this system keeps the configurations the port showed at
its last two periodic updates (period h, the plant's) in its discrete
state.

    centroid     c = sum m_i p_i / sum m_i   (m_i the lumped node masses:
                 Drake's own centre of mass for linear tetrahedra)
    orientation  R = argmin sum m_i |R r0_i - r_i|^2 over rotations
                 (Kabsch: SVD of H = sum m_i r0_i r_i^T, det fixed to +1),
                 r0_i, r_i the reference and current nodes about their
                 centroids; the reference is the identity, as the rigid
                 ball's registration pose
    velocity     v = (c(t) - c(t - h)) / h
    spin         w = argmin sum m_i |dv_i - w x r_i|^2, i.e.
                 (sum m_i [r_i]^T [r_i]) w = sum m_i r_i x dv_i, with
                 dv_i = (d_i - d_c) / h the nodes' displacements over the
                 step relative to the centroid's, and r_i the midpoint of
                 the step (for a rigid rotation by an angle a this returns
                 2 tan(a/2)/h about the exact axis: relative error a^2/12)

Drake advances deformables with the midpoint rule, q(t) = q(t - h) +
h (v(t - h) + v(t)) / 2, so v and w are the nodes' mean velocity over a
step. Which step depends on the plant's sampled output ports
(`MultibodyPlantConfig.use_sampled_output_ports`): with them (Drake's
default, and scene.py's) the port already shows the step's result when
this system updates at the same instant (measured in pydrake 1.58: the
plant's step is handled first), so the newer memory is the configuration
the state holds now and v, w are the mean over the last step, half a step
(0.5 ms) behind the state; without them one step older still
(tests/test_deformable_ball.py pins both in free fall, v = -g (t - h/2)
and -g (t - 3h/2)). Before two updates have happened they read zero.

Input ports:
    deformable_body_configuration (abstract GeometryConfigurationVector):
        connect `plant.get_deformable_body_configuration_output_port()`.
Output ports:
    ball_state (13): [quaternion wxyz, p_WC (m), w_WC (rad/s), v_WC (m/s)].
    node_positions (3N): the nodes' positions in world, as the input port
        shows them now ([x y z] per node, in the reference's order): what
        the marker tracker and the replay's surface read.

Args:
    geometry_id: the ball's GeometryId (`DeformableBall.geometry_id`).
    reference_positions: (N, 3) reference nodes
        (`DeformableBall.reference_positions`).
    vertex_masses: (N,) weights (`DeformableBall.vertex_masses`).
    time_step: the plant's period h (s): this system updates with it.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryConfigurationVector
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_ballbot.core.layouts import (
    BALL_POSITION,
    BALL_QUATERNION,
    BALL_RATES,
    BALL_STATE_SIZE,
)
from drake_ballbot.core.rotations import rotation_to_quaternion


def centroid(positions, masses):
    """Mass-weighted mean of (N, 3) positions."""
    return masses @ positions / masses.sum()


def best_fit_rotation(reference, current, masses):
    """The rotation R minimising sum m_i |R r0_i - r_i|^2 (Kabsch), r0 and
    r the (N, 3) nodes about their own centroids: from the SVD
    H = sum m_i r0_i r_i^T = U S V^T, R = V U^T, or with V's last column
    negated when that is a reflection (det -1)."""
    U, _, Vt = np.linalg.svd((masses[:, None] * reference).T @ current)
    R = Vt.T @ U.T
    if np.linalg.det(R) < 0.0:
        R = (Vt.T * [1.0, 1.0, -1.0]) @ U.T
    return R


def least_squares_spin(relative_positions, relative_velocities, masses):
    """w minimising sum m_i |v_i - w x r_i|^2 (r_i, v_i about the centroid):
    the lumped inertia I = sum m_i (|r_i|^2 1 - r_i r_i^T) times w equals
    the angular momentum sum m_i r_i x v_i."""
    weighted = masses[:, None] * relative_positions
    S = weighted.T @ relative_positions
    M = weighted.T @ relative_velocities        # sum m_i r_i v_i^T
    momentum = np.array([M[1, 2] - M[2, 1], M[2, 0] - M[0, 2],
                         M[0, 1] - M[1, 0]])
    return np.linalg.solve(np.trace(S) * np.eye(3) - S, momentum)


def step_velocities(previous, positions, masses, time_step):
    """[w (3), v (3)] of the nodes' motion from `previous` to `positions`
    ((N, 3) each) over one step: the centroid's displacement / h, and the
    least-squares spin of the relative displacements about the midpoint."""
    c_prev = centroid(previous, masses)
    c = centroid(positions, masses)
    r_prev, r = previous - c_prev, positions - c
    w = least_squares_spin(0.5 * (r + r_prev), (r - r_prev) / time_step,
                           masses)
    return np.concatenate([w, (c - c_prev) / time_step])


def ball_state_from_nodes(positions, previous, reference, masses, time_step):
    """The 13-vector from current and previous (N, 3) node positions
    (previous None: at rest); `reference` about its own centroid."""
    c = centroid(positions, masses)
    x = np.zeros(BALL_STATE_SIZE)
    x[BALL_QUATERNION] = rotation_to_quaternion(best_fit_rotation(
        reference, positions - c, masses))
    x[BALL_POSITION] = c
    if previous is not None:
        x[BALL_RATES] = step_velocities(previous, positions, masses, time_step)
    return x


class DeformableBallState(LeafSystem):
    """The FEM ball's nodes -> the rigid ball's 13-state (module docstring).
    """

    def __init__(self, geometry_id, reference_positions, vertex_masses,
                 time_step):
        super().__init__()
        self._geometry_id = geometry_id
        self._reference = np.asarray(reference_positions, dtype=float)
        self._masses = np.asarray(vertex_masses, dtype=float)
        self._reference_centred = self._reference - centroid(
            self._reference, self._masses)
        self._h = float(time_step)
        self._n = self._reference.size
        self._nodes = self.DeclareAbstractInputPort(
            "deformable_body_configuration",
            AbstractValue.Make(GeometryConfigurationVector()))
        # [samples kept (0-2), older positions (3N), newer positions (3N)]
        reference = self._reference.ravel()
        self._memory = self.DeclareDiscreteState(
            np.concatenate([[0.0], reference, reference]))
        self.DeclareInitializationDiscreteUpdateEvent(self._reset)
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._remember)
        self.DeclareVectorOutputPort("ball_state", BALL_STATE_SIZE,
                                     self._calc_ball_state)
        self.DeclareVectorOutputPort("node_positions", self._n,
                                     self._calc_node_positions)

    def _positions(self, context):
        value = self._nodes.Eval(context)
        return np.asarray(value.value(self._geometry_id)).ravel()

    def _reset(self, context, discrete_state):
        q = self._positions(context)
        discrete_state.set_value(self._memory, np.concatenate([[1.0], q, q]))

    def _remember(self, context, discrete_state):
        memory = context.get_discrete_state(self._memory).value()
        kept = min(memory[0] + 1.0, 2.0)
        discrete_state.set_value(self._memory, np.concatenate(
            [[kept], memory[1 + self._n:], self._positions(context)]))

    def _calc_ball_state(self, context, output: BasicVector):
        memory = context.get_discrete_state(self._memory).value()
        previous = None
        if memory[0] >= 2.0:
            previous = memory[1:1 + self._n].reshape(-1, 3)
            positions = memory[1 + self._n:].reshape(-1, 3)
        x = ball_state_from_nodes(
            self._positions(context).reshape(-1, 3), None,
            self._reference_centred, self._masses, self._h)
        if previous is not None:
            x[BALL_RATES] = step_velocities(previous, positions,
                                            self._masses, self._h)
        output.SetFromVector(x)

    def _calc_node_positions(self, context, output: BasicVector):
        output.SetFromVector(self._positions(context))
