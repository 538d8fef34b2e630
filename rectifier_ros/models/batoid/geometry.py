# Copyright 2026 The rectifier_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

r"""
Wing surface geometry: point heights, slopes (4.4)/(4.6), curvatures, B (4.9).

Every quantity here is linear in the joint heights z of one wing and is
returned as a matrix acting on z.

Slopes.  With :math:`n_r = -n_\ell` (the point mass is the midpoint of its
two joints), the normal (4.4) reduces to
:math:`n \propto n_r \times (n_u - n_d)`, and the slope
:math:`s = -(n_1, n_2)/n_3` (4.6) is *exactly* linear in z because the
in-plane coordinates are fixed.  Edge rule of (4.4): a missing :math:`n_d`
(:math:`n_u`) is replaced by :math:`-n_u` (:math:`-n_d`); with neither, the
cross-row slope is taken as zero (documented choice, see docs/batoid.md).

Curvature (4.6)-(4.7).  For a pair of points (p, o) with joint separation
:math:`\Delta r` (in-plane unit vector e, normal e_perp), we use the bending
:math:`c_\parallel = e\cdot\Delta s/|\Delta r|` and twist
:math:`c_\perp = e_\perp\cdot\Delta s/|\Delta r|`.  On a rectangular grid
these are exactly the reference's nonzero terms (c_xx, c_yx along a row;
c_yy, c_xy along a column); the printed ratios with a zero denominator are
undefined there, and on a radial grid the printed x/y ratios blow up as a
row angle approaches 0 or pi/2, which the rotated frame avoids.
"""

import numpy as np

from ...core.errors import InvalidModelError

#: Smallest allowed |sin| of the angle between row and cross-row directions.
MIN_SIN = 0.05


def heights(wing):
    r"""Return M with point-mass heights :math:`\zeta = M z` (root joints at 0)."""
    n = wing.size
    M = np.zeros((n, n))
    idx = np.arange(n)
    M[idx, idx] = 0.5
    has = wing.prev >= 0
    M[idx[has], wing.prev[has]] += 0.5
    return M


def _prev_joint_xy(wing):
    """Position of joint (i, j-1) for each joint (the root for j = 1)."""
    out = wing.roots[wing.row].copy()
    has = wing.prev >= 0
    out[has] = wing.joints[wing.prev[has]]
    return out


def slopes(wing):
    """
    Slope matrices (Sx, Sy) with :math:`s_x = S_x z`, :math:`s_y = S_y z` (4.6).

    Returns ``(Sx, Sy, counts)`` where ``counts`` gives how many points used
    each edge rule.
    """
    n = wing.size
    M = heights(wing)
    eye = np.eye(n)
    prev_xy = _prev_joint_xy(wing)
    a_xy = 0.5 * (wing.joints - prev_xy)                 # n_r in-plane
    Az = 0.5 * eye.copy()                                # n_r z-component, rows on z
    has = wing.prev >= 0
    Az[np.flatnonzero(has), wing.prev[has]] -= 0.5
    up, down = wing.up, wing.down
    P = wing.points
    b_xy = np.zeros((n, 2))
    Bz = np.zeros((n, n))
    both = (up >= 0) & (down >= 0)
    only_up = (up >= 0) & (down < 0)
    only_down = (up < 0) & (down >= 0)
    none = (up < 0) & (down < 0)
    k = np.flatnonzero(both)
    b_xy[k] = P[up[k]] - P[down[k]]
    Bz[k] = M[up[k]] - M[down[k]]
    k = np.flatnonzero(only_up)
    b_xy[k] = 2.0 * (P[up[k]] - P[k])
    Bz[k] = 2.0 * (M[up[k]] - M[k])
    k = np.flatnonzero(only_down)
    b_xy[k] = 2.0 * (P[k] - P[down[k]])
    Bz[k] = 2.0 * (M[k] - M[down[k]])
    k = np.flatnonzero(none)
    b_xy[k] = np.column_stack((-a_xy[k, 1], a_xy[k, 0]))
    nz = a_xy[:, 0] * b_xy[:, 1] - a_xy[:, 1] * b_xy[:, 0]
    sin = np.abs(nz) / (np.linalg.norm(a_xy, axis=1) * np.linalg.norm(b_xy, axis=1))
    if np.any(sin < MIN_SIN):
        bad = int(np.argmin(sin))
        raise InvalidModelError(
            f'grid: the row and cross-row directions at point {wing.names()[bad]} are '
            f'nearly parallel (|sin| = {sin[bad]:.3g}); the surface normal (4.4) is undefined')
    Sx = (b_xy[:, 1, None] * Az - a_xy[:, 1, None] * Bz) / nz[:, None]
    Sy = (a_xy[:, 0, None] * Bz - b_xy[:, 0, None] * Az) / nz[:, None]
    counts = {'interior': int(both.sum()), 'edge_up_only': int(only_up.sum()),
              'edge_down_only': int(only_down.sum()), 'isolated': int(none.sum())}
    return Sx, Sy, counts


def normal_4_4(wing, z):
    """
    Unnormalized normal of (4.4) from the four cross products, shape (N, 3).

    Literal transcription (used to check :func:`slopes`): neighbours that do
    not exist follow the edge rule; isolated points are not supported here.
    """
    z = np.asarray(z, dtype=float)
    M = heights(wing)
    zeta = M @ z
    zj = z
    prev_z = np.zeros(wing.size)
    has = wing.prev >= 0
    prev_z[has] = z[wing.prev[has]]
    P3 = np.column_stack((wing.points, zeta))
    J3 = np.column_stack((wing.joints, zj))
    L3 = np.column_stack((_prev_joint_xy(wing), prev_z))
    n_r = J3 - P3
    n_l = L3 - P3
    n_u = np.full_like(P3, np.nan)
    n_d = np.full_like(P3, np.nan)
    k = wing.up >= 0
    n_u[k] = P3[wing.up[k]] - P3[k]
    k = wing.down >= 0
    n_d[k] = P3[wing.down[k]] - P3[k]
    miss_u = wing.up < 0
    miss_d = wing.down < 0
    n_u[miss_u] = -n_d[miss_u]
    n_d[miss_d] = -n_u[miss_d]
    return (np.cross(n_r, n_u) + np.cross(n_u, n_l) + np.cross(n_l, n_d)
            + np.cross(n_d, n_r))


def curvature_pairs(wing):
    """
    Point pairs of (4.6): rows (p, (i, j-1)) and columns (p, (i-1, j)).

    Returns ``(p, o, kind, delta, mid)``: point index, other index (-1 for the
    root, whose slope is zero), 0 = row / 1 = column, joint separation
    (P, 2) and the midpoint of the two joints (P, 2).
    """
    prev_xy = _prev_joint_xy(wing)
    n = wing.size
    p_row = np.arange(n)
    o_row = wing.prev.copy()
    d_row = wing.joints - prev_xy
    m_row = 0.5 * (wing.joints + prev_xy)
    has_up = np.flatnonzero(wing.up >= 0)
    o_col = wing.up[has_up]
    d_col = wing.joints[has_up] - wing.joints[o_col]
    m_col = 0.5 * (wing.joints[has_up] + wing.joints[o_col])
    p = np.concatenate((p_row, has_up))
    o = np.concatenate((o_row, o_col))
    kind = np.concatenate((np.zeros(n, int), np.ones(has_up.size, int)))
    return p, o, kind, np.vstack((d_row, d_col)), np.vstack((m_row, m_col))


def curvature_operators(wing, Sx, Sy, frame='local'):
    r"""
    Return the bending and twist operators (C_par, C_perp), each (P, N), and the pairs.

    Row q of C_par gives :math:`c_\parallel` of pair q as a linear function of z.
    ``frame='xy'`` instead returns the printed ratios of (4.6) as stacked
    blocks, C_par = [c_xx; c_yy] and C_perp = [c_yx; c_xy], every ratio whose
    denominator vanishes (|dx| or |dy| < 1e-9 m) dropped.
    """
    p, o, kind, delta, mid = curvature_pairs(wing)
    length = np.linalg.norm(delta, axis=1)
    e = delta / length[:, None]
    dSx = Sx[p].copy()
    dSy = Sy[p].copy()
    has = o >= 0
    dSx[has] -= Sx[o[has]]
    dSy[has] -= Sy[o[has]]
    if frame == 'xy':
        dx, dy = delta[:, 0], delta[:, 1]
        okx, oky = np.abs(dx) > 1e-9, np.abs(dy) > 1e-9
        rx = np.where(okx, 1.0 / np.where(okx, dx, 1.0), 0.0)[:, None]
        ry = np.where(oky, 1.0 / np.where(oky, dy, 1.0), 0.0)[:, None]
        c_par = np.vstack((dSx * rx, dSy * ry))           # c_xx, c_yy
        c_perp = np.vstack((dSy * rx, dSx * ry))          # c_yx, c_xy
        pairs = {'point': p, 'other': o, 'kind': kind, 'delta': delta, 'mid': mid,
                 'length': length, 'stacked': 2}
        return c_par, c_perp, pairs
    c_par = (e[:, 0, None] * dSx + e[:, 1, None] * dSy) / length[:, None]
    c_perp = (-e[:, 1, None] * dSx + e[:, 0, None] * dSy) / length[:, None]
    pairs = {'point': p, 'other': o, 'kind': kind, 'delta': delta, 'mid': mid,
             'length': length, 'stacked': 1}
    return c_par, c_perp, pairs


def row_difference(wing):
    """First difference along the rows, (T z)_{i,j} = z_{i,j} - z_{i,j-1} (4.9)."""
    n = wing.size
    T = np.eye(n)
    has = wing.prev >= 0
    T[np.flatnonzero(has), wing.prev[has]] = -1.0
    return T


def actuation(wing):
    """Actuator block ``(T T)^T`` of B (4.9): u acts on the row curvature ``T T z``."""
    T = row_difference(wing)
    return (T @ T).T
