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
The oscillator's twist regulator: ``odom`` and ``gait_target`` in, CPG trims out.

Created by :class:`~rectifier_ros.nodes.cpg_oscillator.CpgOscillator`.  Subscribes
``odom`` (nav_msgs/Odometry: the pose of ``base_link`` in ``odom``, REP 103/105)
and ``gait_target`` (geometry_msgs/TwistStamped, latched: the base_link twist a
gait was planned for, its ``header.stamp`` the stamp of that ``gait`` message).
A gait and its target are matched by stamp, whichever arrives first; the
regulator (:class:`~rectifier_ros.core.cpg_regulation.CPGRegulation`) then
regulates to that target from that gait on.  Its trims go to the CPG through
the oscillator's change path (at once, or at the next window's second point).
Parameters ``regulator.*``
(:data:`~rectifier_ros.nodes.oscillator_params.REGULATOR_PARAMETERS`).
"""

import math

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry

from .oscillator_params import REGULATOR_PARAMETERS
from .ros_util import LATCHED_QOS, STREAM_SUB_QOS
from ..core.cpg_regulation import CPGRegulation
from ..core.twist_regulator import RegulatorConfig, TwistRegulator

#: Gait targets remembered while their gait has not arrived.
MAX_PENDING_TARGETS = 16
#: The stream's frequency bound is the link's (:meth:`RegulatorLink.tick`), not the regulator's.
NAMES = tuple(spec.name for spec in REGULATOR_PARAMETERS
              if spec.name != 'regulator.frequency_max')


def config_from(values):
    """Return the :class:`RegulatorConfig` of the ``regulator.*`` values (raises if invalid)."""
    kw = {name.split('.', 1)[1]: values[name] for name in NAMES}
    return RegulatorConfig(**kw)


def _seconds(stamp):
    return stamp.sec + 1e-9 * stamp.nanosec


def _stamp_ns(stamp):
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class RegulatorLink:
    """Subscriptions and state of the regulator inside the oscillator node."""

    def __init__(self, node, direction):
        """Subscribe ``odom`` and ``gait_target``; ``direction`` as in CPGRegulation."""
        self._node = node
        self.regulation = CPGRegulation(TwistRegulator(config_from(node.parameters)), direction)
        self._targets = {}
        self._gait_stamp = None
        self._counters = {'odom_received': 0, 'gait_targets_received': 0}
        node.create_subscription(Odometry, 'odom', self._on_odom, STREAM_SUB_QOS)
        node.create_subscription(TwistStamped, 'gait_target', self._on_target, LATCHED_QOS)

    def configure(self, values):
        """Apply changed ``regulator.*`` parameters."""
        self.regulation.regulator.configure(config_from(values))

    def on_gait(self, stamp_ns, now_s):
        """Take the gait stamped ``stamp_ns``, accepted at node time ``now_s``."""
        self._gait_stamp = int(stamp_ns)
        target = self._targets.get(self._gait_stamp)
        self.regulation.on_gait(self._node.cpg, now_s, target)

    def _on_target(self, msg):
        try:
            self._counters['gait_targets_received'] += 1
            twist = (float(msg.twist.linear.x), float(msg.twist.angular.z))
            if not all(math.isfinite(v) for v in twist):
                return
            key = _stamp_ns(msg.header.stamp)
            self._targets[key] = twist
            while len(self._targets) > MAX_PENDING_TARGETS:
                self._targets.pop(next(iter(self._targets)))
            if key == self._gait_stamp:
                now = self._node.get_clock().now().nanoseconds * 1e-9
                self.regulation.on_gait(self._node.cpg, now, twist)
        except Exception as exc:  # noqa: B902 - never raise into the executor
            self._node.get_logger().error(f'gait_target failed: {exc!r}',
                                          throttle_duration_sec=5.0)

    def _on_odom(self, msg):
        try:
            cpg = self._node.cpg
            self._counters['odom_received'] += 1
            if cpg is None:
                return
            q, p = msg.pose.pose.orientation, msg.pose.pose.position
            yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
            t = _seconds(msg.header.stamp)
            self.regulation.on_odometry(cpg, t, p.x, p.y, yaw)
            self.tick(t)
        except Exception as exc:  # noqa: B902 - never raise into the executor
            self._node.get_logger().error(f'odom failed: {exc!r}', throttle_duration_sec=5.0)

    def tick(self, now_s):
        """Run the regulator at node time ``now_s``; pass its trims to the CPG."""
        node = self._node
        if node.cpg is None:
            return
        params = node.parameters
        self.regulation.user_scale = params['frequency_scale']
        ceiling = 2 * math.pi * params['rate_hz'] / 4          # four commands per period
        if params['regulator.frequency_max'] > 0:
            ceiling = min(ceiling, params['regulator.frequency_max'])
        self.regulation.frequency_ceiling = ceiling
        trims = self.regulation.update(node.cpg, now_s)
        if trims is not None:
            node.change_motion('set_regulation', *trims)

    def values(self):
        """Return the /diagnostics values of the regulator."""
        out = self.regulation.status().values()
        out.update(self._counters)
        reg = self.regulation.regulator
        target = reg.target
        out.update(speed_target=target[0] if target else 'none',
                   yaw_rate_target=target[1] if target else 'none',
                   curvature_regulated=self.regulation.direction is not None)
        return out
