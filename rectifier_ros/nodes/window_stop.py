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
A rest point at the end of a joint_trajectory window, for controllers that want one.

joint_trajectory_controller rejects a trajectory whose last point moves unless
``allow_nonzero_velocity_at_trajectory_end`` is set.  :func:`append_stop` appends one point
at rest after the window's last point: with the last point's positions p and velocities v
and a common duration tau = max|v| / deceleration, the rest point is p + v tau / 2 with zero
velocity, so the controller's cubic between the two is p + v s - v s^2 / (2 tau) (constant
deceleration v / tau, at most ``deceleration`` on every joint).  The cubic segments before
the last point depend only on their own end points, so the window's motion is unchanged;
a rolling stream replaces the window before its end and never reaches the tail, and a
stream that stops ends in a stop instead of a jump to a held position.
"""

import numpy as np
from trajectory_msgs.msg import JointTrajectoryPoint

from .messages import duration_msg, NS

#: Shortest tail (s): the controller needs strictly increasing times.
MIN_TAIL = 1e-3


def append_stop(msg, deceleration):
    """
    Append the rest point to ``msg`` (in place) and return it.

    ``deceleration`` > 0 bounds the deceleration of every joint (rad/s^2, or m/s^2).  The
    last point must have positions and velocities; accelerations, if present, are zero at
    the rest point (the segment is then the controller's quintic).
    """
    deceleration = float(deceleration)
    if not np.isfinite(deceleration) or deceleration <= 0:
        raise ValueError(f'deceleration must be finite and > 0, got {deceleration}')
    if not msg.points:
        raise ValueError('the trajectory has no points')
    last = msg.points[-1]
    p = np.asarray(last.positions, dtype=float)
    v = np.asarray(last.velocities, dtype=float)
    if p.size == 0 or v.shape != p.shape:
        raise ValueError('the last point needs positions and velocities of equal length')
    # tau on the message's 1 ns grid, so that the rest point matches the time it carries
    tau = round(max(float(np.max(np.abs(v))) / deceleration, MIN_TAIL) * NS) / NS
    point = JointTrajectoryPoint()
    point.positions = (p + 0.5 * tau * v).tolist()
    point.velocities = [0.0] * p.size
    if len(last.accelerations):
        point.accelerations = [0.0] * p.size
    start_ns = last.time_from_start.sec * NS + last.time_from_start.nanosec
    point.time_from_start = duration_msg((start_ns + round(tau * NS)) / NS)
    msg.points.append(point)
    return msg
