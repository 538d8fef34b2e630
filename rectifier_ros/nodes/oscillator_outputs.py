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
The cpg_oscillator's outputs: their publishers, message writers and trajectory windows.

Per tick, :meth:`OscillatorOutputs.publish` writes the CPG's sample to every configured
output: ``joint_commands`` (sensor_msgs/JointState), ``commands``
(std_msgs/Float64MultiArray) and, every ``window_duration / 2``, a ``joint_trajectory``
window of ``window_duration`` seconds previewed from the CPG (points one tick apart, or
``window_duration / MAX_WINDOW_POINTS`` when longer), optionally ending in a stop
(:func:`~.window_stop.append_stop`).  It remembers when the last window ends, so the node
can tell whether a controller is still following a promised motion.
"""

import math

import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from .messages import JointStateWriter, MultiArrayWriter, window_to_trajectory
from .oscillator_params import TOPICS
from .ros_util import STREAM_QOS
from .window_stop import append_stop

#: Most points in one trajectory window.
MAX_WINDOW_POINTS = 500
NS = 1_000_000_000
_TYPES = {'joint_state': JointState, 'float64_multi_array': Float64MultiArray,
          'joint_trajectory': JointTrajectory}


def window_spacing(rate_hz, window_duration):
    """Time (s) between the points of a window: one tick, or more for long windows."""
    return max(1.0 / rate_hz, window_duration / MAX_WINDOW_POINTS)


class OscillatorOutputs:
    """The publishers of ``node`` for a tuple of output kinds (``oscillator_params.TOPICS``)."""

    def __init__(self, node):
        """Publish nothing until :meth:`configure`; joints come with :meth:`set_joints`."""
        self._node = node
        self._pubs = {}
        self._writers = {}
        self._joints = None
        self.kinds = ()
        self.next_window_ns = None
        self.window_end_ns = None
        self.windows = 0

    def configure(self, kinds):
        """Publish exactly ``kinds``: create and destroy publishers; windows start afresh."""
        for key in list(self._pubs):
            if key not in kinds:
                self._node.destroy_publisher(self._pubs.pop(key))
        for key in kinds:
            if key not in self._pubs:
                self._pubs[key] = self._node.create_publisher(_TYPES[key], TOPICS[key],
                                                              STREAM_QOS)
        self.kinds = tuple(kinds)
        self.next_window_ns = None
        self.window_end_ns = None

    def set_joints(self, names, has_effort):
        """Write messages for the joints ``names`` (with efforts when ``has_effort``)."""
        joints = (tuple(names), bool(has_effort))
        if joints != self._joints:
            self._joints = joints
            self._writers = {'joint_state': JointStateWriter(names, has_effort),
                             'float64_multi_array': MultiArrayWriter(names)}

    def window_running(self, now_ns):
        """Whether a ``joint_trajectory`` window sent earlier still runs at ``now_ns``."""
        return ('joint_trajectory' in self._pubs and self.window_end_ns is not None
                and now_ns is not None and self.window_end_ns > now_ns)

    def publish(self, stamp_ns, sample, cpg, rate_hz, window_duration, stop_deceleration):
        """Publish ``sample`` (the CPG's at ``stamp_ns``) and, when due, a window of ``cpg``."""
        pubs = self._pubs
        if 'joint_state' in pubs:
            pubs['joint_state'].publish(self._writers['joint_state'].write(
                stamp_ns, sample.position, sample.velocity, sample.effort))
        if 'float64_multi_array' in pubs:
            pubs['float64_multi_array'].publish(
                self._writers['float64_multi_array'].write(sample.position))
        if 'joint_trajectory' in pubs and (self.next_window_ns is None
                                           or stamp_ns >= self.next_window_ns):
            spacing = window_spacing(rate_hz, window_duration)
            offsets = np.arange(int(math.floor(window_duration / spacing + 1e-9)) + 1) * spacing
            win = cpg.preview(offsets)
            msg = window_to_trajectory(self._joints[0], stamp_ns, offsets, win.position,
                                       win.velocity)
            if stop_deceleration > 0:
                append_stop(msg, stop_deceleration)
            pubs['joint_trajectory'].publish(msg)
            self.next_window_ns = stamp_ns + int(window_duration * NS / 2)
            self.window_end_ns = stamp_ns + int(round(offsets[-1] * NS))
            self.windows += 1
