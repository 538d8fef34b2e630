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

"""
Points of a body for display (no ROS): a link chain along a gait, a batoid's wings.

* :func:`gait_shapes`: joint and end points of a link chain at a few phases of a gait;
* :func:`wing_points`: the joints of both wings of a batoid (body frame, x across, y
  along the body) with their heights z for a shape theta of the bilinear model, the body
  joints r_{i,0} of each row at z = 0 appended;
* :func:`wing_triangles`: a triangulation of a wing's points in the xy plane;
* :class:`ChainPoints`: a link chain's joint and end points into one array, for a stream.
"""

import numpy as np


def gait_shapes(chain, gait, count=4, centre=(0.0, 0.0)):
    """
    Joint and end points (count, n + 1, 2) of the body at ``count`` phases of one period.

    The link angles at time t are eta + Re(theta_hat exp(j omega t)) (the gait's shape,
    ``Gait.sample``) at t = k T / count; the centre of mass sits at ``centre``.  Row 0 of
    each shape is the head (``LinkChain.link_positions``).
    """
    count = int(count)
    if count < 1:
        raise ValueError(f'count must be >= 1, got {count}')
    t = np.arange(count) * gait.period / count
    theta = gait.sample(t)['theta']
    centre = np.broadcast_to(np.asarray(centre, dtype=float), (count, 2))
    return chain.link_positions(theta, centre)


def wing_points(bundle, theta):
    """
    Return (left, right) wing points (k, 3) in m for a real shape ``theta`` (n).

    z of the wing joints is the full model's coordinate ``T theta`` (the batoid's
    embedding of the reduced shape, the heights of ``analyses.wing_heights``); the rows'
    body joints follow at z = 0.
    """
    from .batoid.analyses import wing_heights
    theta = np.asarray(theta, dtype=float).reshape(-1)
    grid = bundle.extras['grid']
    out = []
    for wing, z in zip(grid.wings, wing_heights(bundle, theta)):
        joints = np.column_stack((wing.joints, np.real(z)))
        roots = np.column_stack((wing.roots, np.zeros(len(wing.roots))))
        out.append(np.vstack((joints, roots)))
    return tuple(out)


def wing_triangles(points):
    """Return triangles (m, 3) of a Delaunay triangulation of ``points``' x, y."""
    from scipy.spatial import Delaunay
    return Delaunay(np.asarray(points, dtype=float)[:, :2]).simplices.astype(int)


class ChainPoints:
    """
    Joint and end points of a link chain written into one (n + 1, 3) array (z = 0).

    The same points as ``LinkChain.link_positions`` as one linear map of the link
    directions: from the head p_0 = 0, p_{i+1} = p_i + 2 l_i (cos theta_i, sin theta_i),
    then all shifted so that the mass-weighted mean of the link centres (p_i + p_{i+1}) / 2
    is the centre of mass w (its definition in (2.3)).  Both steps are linear in the
    directions and in w, so p = A D^T with the constant (n + 1, n + 1) matrix
    A = [(I - 1 c^T) S diag(2 l) | 1] (S sums the links before each point, S_ik = 1 for
    k < i; c holds the centre weights of the points; the last column adds w) and D the
    (3, n + 1) rows (cos theta, w_x), (sin theta, w_y), (0, 0).  Each call is one cos,
    one sin and one product written straight into ``points`` (or the ``out`` array given
    to the constructor), which each call overwrites; z comes out as +0 exactly (the
    w column adds 1 * +0 to every sum).
    """

    def __init__(self, chain, out=None):
        two_l = 2.0 * np.asarray(chain.half_lengths, dtype=float)
        n = len(two_l)
        weights = np.asarray(chain.masses, dtype=float) / float(np.sum(chain.masses))
        centre_weights = 0.5 * (np.append(weights, 0.0) + np.append(0.0, weights))
        sums = np.tril(np.ones((n + 1, n)), -1) * two_l
        self._map = np.column_stack((sums - np.outer(np.ones(n + 1), centre_weights @ sums),
                                     np.ones(n + 1)))
        self._rows = np.zeros((3, n + 1))
        self._cos, self._sin = self._rows[0, :n], self._rows[1, :n]
        self._n = n
        self.points = np.zeros((n + 1, 3)) if out is None else out
        if self.points.shape != (n + 1, 3) or not self.points.flags.c_contiguous:
            raise ValueError(f'out must be a C-contiguous ({n + 1}, 3) array')

    def __call__(self, theta, w):
        """Return ``points`` for link angles ``theta`` (n) and centre of mass ``w`` (2 or 3)."""
        rows, n = self._rows, self._n
        np.cos(theta, out=self._cos)
        np.sin(theta, out=self._sin)
        rows[:2, n] = w[:2]
        return np.matmul(self._map, rows.T, out=self.points)
