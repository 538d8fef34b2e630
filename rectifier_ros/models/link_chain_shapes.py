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

"""Shapes of a link chain along a gait: the points of the body at a few phases (no ROS)."""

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
