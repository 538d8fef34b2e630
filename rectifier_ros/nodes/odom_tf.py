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
plant_sim's ``odom`` (nav_msgs/Odometry) and ``/tf`` (tf2_msgs/TFMessage, odom -> base_link).

Both carry the same stamp (the time the state is valid at) and the same pose: the
:class:`~rectifier_ros.models.odometry.BaseLinkState` of the plant, REP 103 / 105
(pose of base_link in odom, twist in base_link axes).  The transform is published
without tf2_ros, as a TFMessage on ``/tf`` with the QoS of tf2_ros's broadcaster
(reliable, volatile, depth 100).  tf2_msgs is not one of the common_interfaces; where it
is not installed (the pip wheels of this project's virtual environment have no
tf2_msgs) :data:`TF_AVAILABLE` is False and the transform is not published
(:attr:`OdomTf.tf_state` says so on /diagnostics).
"""

import math

from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .ros_util import STREAM_QOS

try:
    from tf2_msgs.msg import TFMessage
except ImportError:           # not a common_interfaces package: see the module docstring
    TFMessage = None

#: Whether tf2_msgs can be imported (``/tf`` can be published).
TF_AVAILABLE = TFMessage is not None
#: The QoS of tf2_ros's TransformBroadcaster.
TF_QOS = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)


def odometry(stamp_msg, state, odom_frame, base_frame):
    """Return the nav_msgs/Odometry of a BaseLinkState."""
    msg = Odometry()
    msg.header.stamp = stamp_msg
    msg.header.frame_id = odom_frame
    msg.child_frame_id = base_frame
    pose = msg.pose.pose
    pose.position.x, pose.position.y, pose.position.z = (float(x) for x in state.position)
    pose.orientation.z = math.sin(0.5 * state.yaw)
    pose.orientation.w = math.cos(0.5 * state.yaw)
    lin = msg.twist.twist.linear
    lin.x, lin.y, lin.z = (float(x) for x in state.linear)
    msg.twist.twist.angular.z = float(state.yaw_rate)
    return msg


def transform(odom):
    """Return the geometry_msgs/TransformStamped odom -> base_link of an Odometry message."""
    out = TransformStamped()
    out.header = odom.header
    out.child_frame_id = odom.child_frame_id
    p = odom.pose.pose.position
    t = out.transform.translation
    t.x, t.y, t.z = p.x, p.y, p.z
    out.transform.rotation = odom.pose.pose.orientation
    return out


class OdomTf:
    """
    The ``odom`` and ``/tf`` publishers of ``node``.

    :meth:`configure` turns the transform on or off (``publish_tf``); :meth:`publish`
    publishes one state on both.  ``tf_publisher`` is the /tf publisher (None when off
    or unavailable) and ``tf_message`` the callable that wraps the list of transforms
    into its message (``TFMessage(transforms=...)``).
    """

    def __init__(self, node):
        self._node = node
        self.odom_publisher = node.create_publisher(Odometry, 'odom', STREAM_QOS)
        self.tf_publisher = None
        self.tf_message = (lambda transforms: TFMessage(transforms=transforms)) \
            if TF_AVAILABLE else None
        self.requested = False
        self._warned = False

    def configure(self, publish_tf):
        """Create or destroy the /tf publisher for ``publish_tf``."""
        self.requested = bool(publish_tf)
        want = self.requested and TF_AVAILABLE
        if want and self.tf_publisher is None:
            self.tf_publisher = self._node.create_publisher(TFMessage, '/tf', TF_QOS)
        elif not want and self.tf_publisher is not None:
            self._node.destroy_publisher(self.tf_publisher)
            self.tf_publisher = None
        if self.requested and not TF_AVAILABLE and not self._warned:
            self._warned = True
            self._node.get_logger().warning(
                'publish_tf: tf2_msgs is not installed, /tf is not published (odom is)')

    @property
    def tf_state(self):
        """Return ``published``, ``off`` or ``unavailable (tf2_msgs not installed)``."""
        if not self.requested:
            return 'off'
        return 'published' if self.tf_publisher is not None else \
            'unavailable (tf2_msgs not installed)'

    def publish(self, stamp_msg, state, odom_frame, base_frame):
        """Publish ``state`` (BaseLinkState) stamped ``stamp_msg`` on odom and /tf."""
        odom = odometry(stamp_msg, state, odom_frame, base_frame)
        self.odom_publisher.publish(odom)
        if self.tf_publisher is not None:
            self.tf_publisher.publish(self.tf_message([transform(odom)]))
        return odom
