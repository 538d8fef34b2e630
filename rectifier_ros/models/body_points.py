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
* :func:`wing_triangles`: a triangulation of a wing's points in the xy plane.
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
