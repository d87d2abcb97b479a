"""Convex single-rigid-body MPC (Di Carlo 2018) and the paper's R-MPC.

State x = [roll, pitch, yaw, p_WCm (3), w_WB (3), v_WCm (3)], all in W, Cm
the robot's centre of mass; input u = the 12 foot forces on the robot, in W.
Per step k of the horizon

    x(k+1) = A x(k) + B(k) u(k) + c

is the exact zero-order-hold discretization of the linearized model (yaw
frozen at its current value, lever arms r_i(k) from the foot that bears load
at step k to the reference centre of mass; with a moving support the loaded
feet are carried along by the rolling ball).  The condensed QP over the
forces alone is

    min  sum_k |x(k+1) - x_ref(k+1)|_Q^2 + |u(k) - u_ref(k)|_R^2
    s.t. friction pyramid of each foot in its own contact frame (t1, t2, n),
         0 <= f_i . n <= f_max for stance feet, = 0 for swing feet,

built with MathematicalProgram's matrix API (one program per contact
pattern, built on first use, its numbers updated at every solve) and solved
with OsqpSolver (mpc_program.py); the horizon's data, the prediction, the
cost and the pyramids are compiled kernels (mpc_horizon_kernels.py,
mpc_kernels.py).

u_ref shares the reference force among the stance feet of each step: its
vertical part is the weight m g, its horizontal part the paper's f_ref (zero
for the baseline).  R = alpha I (MIT's alpha = 4e-5), plus w_ref on the
horizontal components for the R-MPC.  MIT penalizes |u|^2 instead; against
u_ref the optimum at the reference state is exactly the weight support,
rather than forces that taper off towards the end of the horizon (which made
the first step carry ~9 % more than m g).

The R-MPC also tracks the reference ball torque: the torque the planned
forces put on the ball about its ground point G,

    tau_b(k) = sum_i (p_i(k) - p_G(k)) x (-u_i(k))      (the paper's Fig. 4)

enters the cost as w_tau |tau_b,xy(k) - tau_b_ref,xy|^2 at every step, with
the loaded feet p_i(k) and the ground point carried along by the rolling
ball.  With w_ref = w_tau = 0 and normals along world z this is the
baseline MPC.
"""

import time

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot.control.mpc import mpc_horizon_kernels as horizon_kernels
from drake_ballbot.control.mpc.mpc_kernels import GRAVITY, NU, NX  # noqa: F401
from drake_ballbot.control.mpc.mpc_program import (  # noqa: F401 (the API)
    MpcProblem,
    SolveTiming,
    SrbModel,
    contact_frames,
    floats,
    friction_pyramids,
)
from drake_ballbot.control.robot_model import com_offset_in_trunk
from drake_ballbot.control.signals import MpcDiagnostics
from drake_ballbot.core.layouts import BALL_STATE_SIZE, ROBOT_STATE_SIZE
from drake_ballbot.core.ticks import counted

# MpcDiagnostics' entries, written by index (a namedview's attribute costs
# ~2 us, several times over in each update).
_SOLVE_MS, _ITERATIONS, _FAILURES, _SOLVES, _SUCCESS = (
    MpcDiagnostics.get_fields().index(name) for name in (
        "solve_ms", "iterations", "failures", "solves", "success"))


class ConvexMpc(LeafSystem):
    """Plans the feet's forces every `config.period` seconds.

    Input ports:
        robot_state (37): the robot's plant state.
        body_reference (12): BodyReference.
        contact_table (4 * horizon): the scheduled contacts over the horizon.
        footholds (12): each leg's next touch-down point (W).
        force_reference (3): total horizontal force reference f_ref on the
            robot (R-MPC: `use_force_reference`; ignored otherwise).  The
            planned forces are weighted about it with R = alpha I
            (config.force_weight) and, with `horizontal_force_weight`, an
            extra config.horizontal_force_weight on their horizontal parts
            (about zero without the force reference).
        ball_torque_reference (3): tau_b_ref on the ball about its ground
            point (R-MPC: `track_ball_torque`, with a ball whose rolling
            inertia is given; ignored otherwise).
        ball_state (13): only with a ball (`ball_radius` given): contact
            normals point from the ball centre through each foot, and with
            `moving_support` the loaded feet are carried by the rolling
            surface over the horizon (otherwise they stay put, as MIT's).
    Output ports:
        forces (12): first step of the plan, force on the robot at each
            foot, in W (zero for swing feet).
        force_plan (12 * horizon): the whole plan.
        diagnostics (5): MpcDiagnostics of the last solve.

    A failed solve (OSQP not converged, non-finite result) is counted and the
    previous plan, shifted by one step and with swing feet zeroed, is used.
    `failure_rate` (faults.mpc_failure_rate) makes that fraction of solves
    count as failed, at random: solve k fails when a uniform draw seeded by
    (failure_seed, k) is below the rate, so the run stays reproducible.
    """

    def __init__(self, config, *, ball_radius=None, ball_rolling_inertia=None,
                 use_force_reference=False, horizontal_force_weight=False,
                 track_ball_torque=False, moving_support=False,
                 failure_rate=0.0, failure_seed=0):
        super().__init__()
        self._failure_rate = failure_rate
        self._failure_seed = failure_seed
        has_ball = ball_radius is not None
        self._ball_radius = float(ball_radius) if has_ball else 0.0
        self._moving_support = bool(moving_support and has_ball)
        self._no_ball = np.zeros(BALL_STATE_SIZE)
        # The single rigid body sits at the robot's centre of mass (7 mm
        # behind and 9 mm below the trunk origin at the stand pose), not at
        # the trunk origin as in MIT's MPC: that offset alone tilts the
        # trunk nose-up when the plan balances moments about the origin.
        self._p_BCm = floats(com_offset_in_trunk())
        self.config = config
        self.problem = MpcProblem(config)
        self.evaluations, self.compute_seconds = 0, 0.0
        self.solve_seconds = 0.0   # the sum of diagnostics' solve_ms (s)
        self._use_force_reference = use_force_reference
        self._horizontal_weight = (config.horizontal_force_weight
                                   if horizontal_force_weight else 0.0)
        # A light ball turns fast under a small torque: the torque term is
        # weighted by rho / (m g), the square of the ball's time scale, so
        # that on it the plan stays free to move the ball under the robot.
        self._torque_weight = (config.torque_weight * ball_rolling_inertia
                               / (config.mass * GRAVITY)
                               if ball_rolling_inertia else 0.0)
        self._track_ball_torque = (track_ball_torque and has_ball
                                   and self._torque_weight > 0)
        N = config.horizon
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._reference = self.DeclareVectorInputPort("body_reference", 12)
        self._table = self.DeclareVectorInputPort("contact_table", 4 * N)
        self._footholds = self.DeclareVectorInputPort("footholds", 12)
        self._force_ref = self.DeclareVectorInputPort("force_reference", 3)
        self._torque_ref = self.DeclareVectorInputPort(
            "ball_torque_reference", 3)
        self._ball = (self.DeclareVectorInputPort("ball_state",
                                                  BALL_STATE_SIZE)
                      if has_ball else None)
        self._plan = self.DeclareDiscreteState(NU * N)
        self._diag = self.DeclareDiscreteState(len(MpcDiagnostics._fields))
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0,
                                                self._update)
        self.DeclareVectorOutputPort("forces", NU, self._calc_forces,
                                     prerequisites_of_calc={
                                         self.discrete_state_ticket(
                                             self._plan)})
        self.DeclareStateOutputPort("force_plan", self._plan)
        self.DeclareStateOutputPort("diagnostics", self._diag)

    def _calc_forces(self, context, output):
        plan = context.get_discrete_state(self._plan).value()
        output.SetFromVector(plan[:NU])

    @counted
    def _update(self, context, discrete_state):
        cfg = self.config
        N = cfg.horizon
        x_robot = self._robot.Eval(context)
        reference = self._reference.Eval(context)
        table = self._table.Eval(context).reshape(N, 4)
        footholds = self._footholds.Eval(context).reshape(4, 3)
        force_reference = (self._force_ref.Eval(context)
                           if self._use_force_reference else None)
        torque_reference = (self._torque_ref.Eval(context)
                            if self._track_ball_torque else None)
        x_ball = (self._ball.Eval(context) if self._ball is not None
                  else self._no_ball)
        # Timed from here: the inputs above are other systems' work.
        start = time.perf_counter()
        # The feet from the joint angles too: no other system computes
        # RobotState.p_WF at an MPC tick, and unpacking it costs ~10x more.
        x0, x_ref, r, normals, r_b = horizon_kernels.horizon_data(
            floats(x_robot), self._p_BCm, floats(reference),
            floats(footholds), floats(table), cfg.period, floats(x_ball),
            self._ball_radius, self._moving_support)
        previous = context.get_discrete_state(self._plan).value()
        diag = context.get_discrete_state(self._diag).value().copy()
        solves = int(diag[_SOLVES])
        # The previous plan, one step later, is the initial guess.
        guess = (np.concatenate([previous[NU:], previous[-NU:]])
                 if solves > 0 else None)
        ball_torque = (None if torque_reference is None else
                       (r_b, torque_reference, self._torque_weight))
        plan, result = self.problem.solve(
            x0, x_ref, r, table, normals,
            force_reference=force_reference,
            force_reference_weight=self._horizontal_weight,
            ball_torque=ball_torque, initial_guess=guess)
        if plan is not None and self.injected_failure(solves):
            plan = None  # a fault: this solve counts as failed
        if plan is None:
            diag[_FAILURES] += 1
            plan = self._fallback(previous, table)
            diag[_SUCCESS] = 0.0
        else:
            diag[_SUCCESS] = 1.0
        diag[_SOLVES] = solves + 1
        diag[_ITERATIONS] = (0 if result is None else
                             getattr(result.get_solver_details(), "iter", 0))
        seconds = time.perf_counter() - start
        self.solve_seconds += seconds
        diag[_SOLVE_MS] = 1e3 * seconds
        discrete_state.set_value(self._plan, plan.ravel())
        discrete_state.set_value(self._diag, diag)

    def solve_timing(self):
        """Where the MPC's solves went, summed over every solve so far
        (seconds): `total` is what diagnostics' solve_ms adds up (the
        horizon's data, the QP's numbers, OsqpSolver.Solve and the plan's
        handling); `solver` the OsqpSolver.Solve calls, of which
        `osqp_setup` and `osqp_solve` are OSQP's own set-up (which Drake
        redoes at every Solve) and iterations, and `drake_parse` the rest
        (Drake turning the program into OSQP's data, the result); `data`
        is total - solver.  `solves` counts the OSQP solves, `iterations`
        their OSQP iterations."""
        timing = self.problem.timing
        return {
            "solves": timing.solves,
            "iterations": timing.osqp_iterations,
            "total": self.solve_seconds,
            "data": self.solve_seconds - timing.solver_seconds,
            "solver": timing.solver_seconds,
            "osqp_setup": timing.osqp_setup_seconds,
            "osqp_solve": timing.osqp_solve_seconds,
            "drake_parse": (timing.solver_seconds - timing.osqp_setup_seconds
                            - timing.osqp_solve_seconds),
        }

    def injected_failure(self, solve_index):
        """Whether faults.mpc_failure_rate fails solve `solve_index`."""
        if self._failure_rate <= 0.0:
            return False
        draw = np.random.default_rng(
            [*np.atleast_1d(self._failure_seed).tolist(), solve_index])
        return draw.random() < self._failure_rate

    def _fallback(self, previous, table):
        N = self.config.horizon
        plan = np.asarray(previous).reshape(N, NU).copy()
        plan[:-1] = plan[1:]
        mask = np.repeat(table, 3, axis=1)
        if not plan.any():
            # No earlier plan: share the weight among the stance feet.
            for k in range(N):
                stance = np.flatnonzero(table[k])
                for i in stance:
                    plan[k, 3 * i + 2] = (self.config.mass * GRAVITY
                                          / stance.size)
        return plan * mask
