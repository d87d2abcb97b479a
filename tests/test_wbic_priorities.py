"""The WBIC's prioritized acceleration pass (one Cholesky and one QR)
against Kim 2019's recursion written out level by level."""

import numpy as np
import pytest

from oracles.wbic import prioritized_accelerations


NV = 18


def _kim_recursion(A, contact_J, contact_bias, tasks):
    """Kim et al. 2019, eq. (10)-(13): dynamically consistent
    pseudo-inverses and null-space projectors, one level at a time."""
    A_inv = np.linalg.inv(A)

    def bar(J):
        return A_inv @ J.T @ np.linalg.pinv(J @ A_inv @ J.T, rcond=1e-10)

    Jc_bar = bar(contact_J)
    qdd = Jc_bar @ (-contact_bias)
    N = np.eye(NV) - Jc_bar @ contact_J
    for J, Jdv, xdd in tasks:
        J_pre = J @ N
        J_pre_bar = bar(J_pre)
        qdd = qdd + J_pre_bar @ (xdd - Jdv - J @ qdd)
        N = N @ (np.eye(NV) - J_pre_bar @ J_pre)
    return qdd


def _problem(rng, sizes):
    X = rng.normal(size=(NV, NV))
    A = X @ X.T + NV * np.eye(NV)
    contact_J = rng.normal(size=(sizes[0], NV))
    contact_bias = rng.normal(size=sizes[0])
    tasks = [(rng.normal(size=(n, NV)), rng.normal(size=n),
              rng.normal(size=n)) for n in sizes[1:]]
    return A, contact_J, contact_bias, tasks


# Row counts of the scenarios' task stacks: trot on the ball with the ball
# task, four feet on the ball, flat trot, flight, fewer rows than joints.
@pytest.mark.parametrize("sizes", [(3, 3, 3, 6, 3), (9, 3, 3, 3),
                                   (6, 3, 3, 6), (0, 3, 3, 12), (6, 3, 3)])
def test_matches_kims_recursion(sizes):
    rng = np.random.default_rng(sum(sizes) * 7 + len(sizes))
    A, contact_J, contact_bias, tasks = _problem(rng, sizes)
    expected = _kim_recursion(A, contact_J, contact_bias, tasks)
    qdd = prioritized_accelerations(A, contact_J, contact_bias, tasks)
    np.testing.assert_allclose(qdd, expected, rtol=1e-8, atol=1e-8)


def test_more_rows_than_joints_leaves_the_lowest_task_unmet():
    rng = np.random.default_rng(3)
    A, contact_J, contact_bias, tasks = _problem(rng, (6, 3, 3, 6, 6))
    qdd = prioritized_accelerations(A, contact_J, contact_bias, tasks)
    np.testing.assert_allclose(contact_J @ qdd + contact_bias, 0, atol=1e-9)
    # 6 + 3 + 3 + 6 rows fill the 18 joints: the levels above are met
    # exactly and the last one gets nothing.
    for J, Jdv, xdd in tasks[:3]:
        np.testing.assert_allclose(J @ qdd + Jdv, xdd, atol=1e-8)
    without_last = prioritized_accelerations(A, contact_J, contact_bias,
                                             tasks[:3])
    np.testing.assert_allclose(qdd, without_last, atol=1e-9)


def test_a_task_repeating_a_higher_one_is_degenerate_not_singular():
    rng = np.random.default_rng(5)
    A, contact_J, contact_bias, tasks = _problem(rng, (3, 3, 3, 3))
    J, Jdv, xdd = tasks[0]
    # The same rows again, asking for something else: nothing is left of
    # them in the higher task's null space.
    tasks.insert(1, (J.copy(), Jdv, xdd + 1.0))
    qdd = prioritized_accelerations(A, contact_J, contact_bias, tasks)
    assert np.all(np.isfinite(qdd))
    np.testing.assert_allclose(contact_J @ qdd + contact_bias, 0, atol=1e-9)
    np.testing.assert_allclose(J @ qdd + Jdv, xdd, atol=1e-8)
