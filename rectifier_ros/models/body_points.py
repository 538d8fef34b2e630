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

    The same points as ``LinkChain.link_positions`` by the recursion of the chain, in
    complex form: from the head p_0 = 0, p_{i+1} = p_i + 2 l_i exp(j theta_i); then all
    are shifted so that the mass-weighted mean of the link centres (p_i + p_{i+1}) / 2 is
    the centre of mass w (its definition in (2.3)).  ``points`` is overwritten by each call.
    """

    def __init__(self, chain):
        self._two_l = 2.0 * np.asarray(chain.half_lengths, dtype=float)
        weights = np.asarray(chain.masses, dtype=float) / float(np.sum(chain.masses))
        self._centre_weights = 0.5 * (np.append(weights, 0.0) + np.append(0.0, weights))
        self._z = np.zeros(len(self._two_l) + 1, dtype=complex)
        self.points = np.zeros((len(self._two_l) + 1, 3))

    def __call__(self, theta, w):
        """Return ``points`` for link angles ``theta`` (n) and centre of mass ``w`` (2)."""
        z = self._z
        z[0] = 0.0
        np.cumsum(self._two_l * np.exp(1j * np.asarray(theta, dtype=float)), out=z[1:])
        z += complex(w[0], w[1]) - self._centre_weights @ z
        pts = self.points
        pts[:, 0], pts[:, 1] = z.real, z.imag
        return pts
