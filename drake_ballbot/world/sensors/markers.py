"""Markers on the deformable ball's surface, and the ball's pose from them.

A motion-capture system sees markers glued on the ball, not its centre:
the tracker (marker_sensor.py) reads a few surface vertices of the FEM mesh
and fits the rigid transform X_WC = (R_WC, p_WC) that carries the markers'
reference positions (the undeformed mesh, about the ball's centre C) onto
the measured ones, in the least-squares sense (Kabsch / Umeyama without
scale):

    R_WC, p_WC = argmin sum_i |R r_CMi + p - p_WMi|^2
    R_WC: Kabsch on the markers about their own centroids,
    p_WC = mean(p_WM) - R_WC mean(r_CM).

Which markers (`choose_markers`): farthest-point sampling over the surface
vertices, starting at the top one (largest z), each next marker the
surface vertex farthest from those chosen (ties: the lowest index). On
Drake's sphere meshes the first six are the octahedron's corners (top,
bottom, +-x, +-y) and the next ones midpoints of its edges, 45 degrees
from them: ten markers, the default, are spread over the whole sphere,
at least 0.765 R (45 degrees) apart. The set is fixed by the mesh, the
same in every run.

With white noise sigma (per axis) on every marker and a fit near the truth,
the fitted rotation's error is a rotation vector of covariance
sigma^2 J^-1, J = sum (|r_i|^2 1 - r_i r_i^T) (r_i about the markers'
centroid: the markers' "inertia" of unit masses), and the centre's error
is the centroid's (sigma^2 / M) plus the rotation error's lever arm, the
centroid's offset from C (`fit_noise`).
"""

import numpy as np

from drake_ballbot.core.rotations import skew
from drake_ballbot.world.balls.deformable_state import best_fit_rotation


def choose_markers(reference_positions, surface, count):
    """Indices (count,) into `reference_positions` (N, 3) of `count`
    surface vertices (`surface`: their indices) spread over the sphere by
    farthest-point sampling from the top vertex."""
    surface = np.asarray(surface)
    if not 1 <= count <= len(surface):
        raise ValueError(f"{count} markers on {len(surface)} surface "
                         "vertices")
    p = np.asarray(reference_positions, dtype=float)[surface]
    p = p - p.mean(axis=0)

    def distances(k):
        # Rounded to a nanometre: the mesh's symmetric ties go to the
        # lowest index wherever the ball stands.
        return np.round(np.linalg.norm(p - p[k], axis=1), 9)

    chosen = [int(np.argmax(np.round(p[:, 2], 9)))]
    distance = distances(chosen[0])
    while len(chosen) < count:
        chosen.append(int(np.argmax(distance)))
        distance = np.minimum(distance, distances(chosen[-1]))
    return surface[chosen]


def fit_rigid_transform(r_CM, p_WM):
    """(R_WC (3, 3), p_WC (3,)) minimising sum_i |R r_CMi + p - p_WMi|^2
    over rotations R and translations p, for (M, 3) reference positions
    r_CM (about C) and measured positions p_WM of the same markers."""
    r_CM = np.asarray(r_CM, dtype=float)
    p_WM = np.asarray(p_WM, dtype=float)
    r_mean, p_mean = r_CM.mean(axis=0), p_WM.mean(axis=0)
    R_WC = best_fit_rotation(r_CM - r_mean, p_WM - p_mean,
                             np.ones(len(r_CM)))
    return R_WC, p_mean - R_WC @ r_mean


def fit_noise(r_CM, sigma):
    """Predicted covariances (3x3 each) of the fit's errors for white
    marker noise `sigma` (m, per axis): (centre position, rotation vector).
    """
    r_CM = np.asarray(r_CM, dtype=float)
    r_mean = r_CM.mean(axis=0)
    r = r_CM - r_mean
    J = np.sum(r * r) * np.eye(3) - r.T @ r
    rotation = sigma**2 * np.linalg.inv(J)
    lever = skew(r_mean)
    # p_WC = mean(p_WM) - R r_mean: its error is the centroid's minus
    # dtheta x r_mean = + [r_mean]x dtheta; the two are uncorrelated.
    position = sigma**2 / len(r_CM) * np.eye(3) + lever @ rotation @ lever.T
    return position, rotation
