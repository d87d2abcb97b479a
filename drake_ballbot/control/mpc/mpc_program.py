"""The convex MPC's quadratic program (control/mpc/mpc.py has the model's
equations): the single rigid body's numbers, one MathematicalProgram
per contact pattern (built once, its numbers updated through its bindings at
every solve), and MpcProblem, which fills it from the compiled kernels
(mpc_kernels.py) and solves it with OsqpSolver.

Only the stance feet's forces are variables, as MIT eliminates swing feet.
One 120-variable program for every pattern, with the swing feet's forces
bounded to zero, gave the same plans in as many OSQP iterations but cost
about 30 % more per Solve (Drake parses, and OSQP sets up and iterates on,
the larger program every time), so each pattern keeps its own (a gait has
at most ~10).
"""

import dataclasses as dc
import math
import time

import numpy as np
import scipy.sparse
from pydrake.solvers import MathematicalProgram, OsqpSolver, SolverOptions

from drake_ballbot.control.mpc import mpc_kernels as kernels
from drake_ballbot.control.mpc.mpc_kernels import (
    GRAVITY,
    NU,
    ROWS_PER_FOOT,
)


def floats(a):
    """a as a writable float64 array, as the kernels take it (a copy only
    when it is not one already)."""
    if (type(a) is np.ndarray and a.dtype == np.float64
            and a.flags.writeable):
        return a
    return np.array(a, dtype=float)


def contact_frames(normals):
    """Tangents t1, t2 and normal n (rows of a 3x3) of each of n contact
    normals, (n, 3, 3): t1 is world x (world y where the normal is along
    x) made tangent, t2 = n x t1."""
    return kernels.contact_frames(np.array(normals, dtype=float))


def friction_pyramids(normals, mu):
    """5x3 rows W with W f >= 0 for the pyramid (|f.t| <= mu f.n) and f.n,
    of each of n normals, (n, 5, 3)."""
    return kernels.friction_pyramids(np.array(normals, dtype=float),
                                     float(mu))


class SrbModel:
    """The single rigid body's numbers: mass, diagonal inertia, step (its
    discrete model is the kernels', mpc_kernels.qp_cost; the matrices in
    numpy are the tests', tests/oracles/mpc.py)."""

    def __init__(self, mass, inertia_diag, dt):
        self.mass = float(mass)
        self.inertia = np.array(inertia_diag, dtype=float)
        self.I_B = np.diag(self.inertia)
        self.dt = float(dt)


class _PatternProgram:
    """The QP for one contact pattern: variables for stance feet only, a
    quadratic cost and the friction pyramids, set up once; `solve` updates
    the cost's numbers and the pyramids' rows through the bindings."""

    def __init__(self, contact, mu):
        self.active_feet = np.argwhere(np.asarray(contact) > 0.5)  # (k, i)
        # Plan entries of the variables: (step k, foot i, component j).
        self.index = (NU * self.active_feet[:, :1]
                      + 3 * self.active_feet[:, 1:] + np.arange(3)).ravel()
        n = self.index.size
        self.prog = MathematicalProgram()
        self.u = self.prog.NewContinuousVariables(n, "f")
        self.cost = self.prog.AddQuadraticCost(np.eye(n), np.zeros(n), self.u,
                                               is_convex=True)
        rows = ROWS_PER_FOOT * len(self.active_feet)
        self.lb = np.zeros(rows)
        self.ub = np.full(rows, np.inf)
        self.mu = float(mu)
        self.constraint = self.prog.AddLinearConstraint(
            np.zeros((rows, n), order="F"), self.lb, self.ub, self.u)
        # The pyramids' rows in compressed columns, refilled in place:
        # LinearConstraint.UpdateCoefficients takes them as they are (a
        # dense matrix would be converted, ~3x the cost), and a new
        # scipy.sparse matrix per solve costs more than the update.
        self._A = scipy.sparse.csc_matrix((rows, n))

    @property
    def A(self):
        """The pyramids' rows, dense (rows, n)."""
        return self._A.toarray()

    def set_pyramids(self, data, rows, starts, f_max):
        """The pyramids' rows from mpc_kernels.pyramid_columns (compressed
        columns), 0 <= f.n <= f_max."""
        A = self._A
        A.data, A.indices, A.indptr = data, rows, starts
        self.ub[ROWS_PER_FOOT - 1::ROWS_PER_FOOT] = f_max
        self.constraint.evaluator().UpdateCoefficients(A, self.lb, self.ub)


@dc.dataclass
class SolveTiming:
    """Running sums over the OSQP solves: the OsqpSolver.Solve calls' wall
    time (Drake's parsing of the program, OSQP, the result) and, of it,
    OSQP's own set-up (osqp_setup: scaling, KKT factorization, which Drake
    redoes at every Solve) and solve (the iterations)."""
    solves: int = 0
    solver_seconds: float = 0.0
    osqp_setup_seconds: float = 0.0
    osqp_solve_seconds: float = 0.0
    osqp_iterations: int = 0


class MpcProblem:
    """The condensed QP.  One program per contact pattern over the horizon
    is built on first use (a gait has at most ~10) with variables for the
    stance feet only, as MIT eliminates swing feet; `solve` updates its
    coefficients and calls OSQP."""

    def __init__(self, config):
        self.config = config
        self.N = config.horizon
        self.model = SrbModel(config.mass, config.inertia, config.period)
        self.n = NU * self.N
        self._state_weights = np.array(config.state_weights, dtype=float)
        self._programs = {}
        self.solver = OsqpSolver()
        self.options = SolverOptions()
        for name, value in (("eps_abs", config.eps_abs),
                            ("eps_rel", config.eps_rel),
                            ("max_iter", config.max_iter),
                            ("polishing", 0), ("verbose", 0),
                            ("adaptive_rho_interval", 25)):
            self.options.SetOption(OsqpSolver.id(), name, value)
        self.timing = SolveTiming()
        self._settings = kernels.make_settings(
            dt=self.model.dt, mass=self.model.mass,
            inertia=self.model.inertia, force_weight=config.force_weight,
            mu=float(config.mu))
        self._no_torque = (np.zeros((self.N, 4, 3)), np.zeros(3), 0.0)
        self._last_solution = None

    def program(self, contact):
        key = (np.asarray(contact) > 0.5).tobytes()
        if key not in self._programs:
            self._programs[key] = _PatternProgram(contact, self.config.mu)
        return self._programs[key]

    def solve(self, x0, x_ref, lever_arms, contact, normals,
              force_reference=None, force_reference_weight=0.0,
              ball_torque=None, initial_guess=None):
        """Solves for the force plan.

        Args:
            x0: current state (12).
            x_ref: reference states x_ref(1..N), shape (N, 12).
            lever_arms: r_i(k), shape (N, 4, 3).
            contact: 0/1 table, shape (N, 4).
            normals: contact normals, shape (N, 4, 3).
            force_reference: total horizontal force reference (3) or None.
            force_reference_weight: w_ref, extra weight on its horizontal
                components.
            ball_torque: None, or (r_b (N, 4, 3): loaded feet relative to
                the ball's ground point, tau_ref (3), w_tau) for the torque
                tracking term.
            initial_guess: a plan (N*12) to start from, or None.
        Returns:
            (plan (N, 12) or None on failure, MathematicalProgramResult or
            None when no foot is on the ground over the horizon)
        """
        cfg = self.config
        contact = floats(contact)
        qp = self.program(contact)
        idx = qp.index
        if idx.size == 0:
            # No foot on the ground over the whole horizon: nothing to plan.
            return np.zeros((self.N, NU)), None
        x0, lever_arms = floats(x0), floats(lever_arms)
        total = np.array([0.0, 0.0, cfg.mass * GRAVITY])
        if force_reference is not None:
            total[:2] = force_reference[:2]
        if ball_torque is None or ball_torque[2] <= 0:
            ball_torque = self._no_torque
        r_b, tau_ref, w_tau = ball_torque
        H, g, *pyramids = kernels.qp_data(
            x0, floats(x_ref), lever_arms, floats(normals), contact, idx,
            self._state_weights, self._settings,
            (total, float(force_reference_weight)),
            (floats(r_b), floats(tau_ref), float(w_tau)))
        # H is symmetric: its transpose is the column-major matrix the
        # binding takes without a copy.
        qp.cost.evaluator().UpdateCoefficients(H.T, g, 0.0, True)
        qp.set_pyramids(*pyramids, cfg.f_max)
        guess = (np.asarray(initial_guess)[idx] if initial_guess is not None
                 else np.full(idx.size, np.nan))
        start = time.perf_counter()
        result = self.solver.Solve(qp.prog, guess, self.options)
        timing = self.timing
        timing.solver_seconds += time.perf_counter() - start
        details = result.get_solver_details()
        timing.solves += 1
        timing.osqp_setup_seconds += details.setup_time
        timing.osqp_solve_seconds += details.solve_time
        timing.osqp_iterations += details.iter
        if not result.is_success():
            return None, result
        x = result.get_x_val()
        if not math.isfinite(x.sum()):      # a NaN or inf anywhere
            return None, result
        u = np.zeros(self.n)
        u[idx] = x
        self._last_solution = (x0.copy(), lever_arms.copy(), u)
        return u.reshape(self.N, NU), result

    def force_reference_plan(self, contact, force_reference=None):
        """u_ref (N*12): m g and f_ref,xy shared among each step's stance
        feet."""
        total = np.array([0.0, 0.0, self.config.mass * GRAVITY])
        if force_reference is not None:
            total[:2] = np.asarray(force_reference)[:2]
        return kernels.force_reference_plan(floats(contact), total)
