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
What plant_sim shows of its state: ``body_markers``, ``path`` and ``head_path``.

:class:`PlantDisplay` is called after each state publication with the integrator time,
the state and the stamp that state carries; it publishes, at its own rates in simulated
time, the body as a MarkerArray (:class:`~rectifier_ros.nodes.markers.MarkerStream`) and
the latest poses of the centre of mass and of the head as nav_msgs/Path
(:class:`~rectifier_ros.nodes.markers.PathStream`), all as serialized bytes.  The body is
what the model offers: a link chain's joint and end points (``LinkChain.link_positions``
of its absolute link angles and the centre of mass), or a batoid's two wing grids
(``body_points.wing_points`` of the bilinear shape) as POINTS; other models show their
path only.  Everything is drawn in the frames odom and TF use: the pose of base_link
(:class:`~rectifier_ros.models.odometry.BaseLinkState`, the one odom carries) places
the body, so the chain is drawn in odom with its link angles turned into odom axes
(:meth:`BaseLinkOdometry.link_angles`), and in base_link (``marker_frame: base_link``)
relative to that pose; the batoid's body axes (x right, y forward) are base_link's
(-y, x).
"""

import math

from nav_msgs.msg import Path
import numpy as np
from rclpy.event_handler import PublisherEventCallbacks
from visualization_msgs.msg import MarkerArray

from .markers import body_markers, MarkerStream, PathStream, to_frame, wing_markers
from .ros_util import STREAM_QOS
from ..core.errors import InvalidArgumentError
from ..models.body_points import ChainPoints
from ..models.registry import ParameterSpec

FRAMES = ('odom', 'base_link')
#: plant_sim's display parameters (declared with its own).
PARAMETERS = (
    ParameterSpec('marker_rate', 30.0, 'rate of body_markers in simulated time (Hz); '
                  '0 = off', min=0.0, max=1000.0),
    ParameterSpec('marker_frame', 'odom', 'frame of body_markers: odom (the world) or '
                  'base_link (centre of mass at the origin)', choices=FRAMES),
    ParameterSpec('path_rate', 5.0, 'rate of path / head_path poses and publications in '
                  'simulated time (Hz); 0 = off', min=0.0, max=1000.0),
    ParameterSpec('path_length', 100, 'poses kept in path / head_path (the latest)',
                  min=1, max=100000),
)


def display_values(values):
    """Return the :data:`PARAMETERS` of ``values`` checked; raise with the reason."""
    out = {spec.name: values[spec.name] for spec in PARAMETERS}
    if out['marker_frame'] not in FRAMES:
        raise InvalidArgumentError(f'marker_frame must be one of {", ".join(FRAMES)}, got '
                                   f'{out["marker_frame"]!r}')
    return out


def body_shape(bundle):
    """Return ``('chain', LinkChain)``, ``('wings', bundle)`` or ``(None, None)``."""
    chain = bundle.extras.get('chain') or getattr(bundle.nonlinear, 'chain', None)
    if chain is not None and hasattr(chain, 'link_positions'):
        return 'chain', chain
    if 'grid' in bundle.extras:
        return 'wings', bundle
    return None, None


class _Rate:
    """Ticks at ``rate`` Hz of simulated time (:meth:`due`); restarts when time goes back."""

    def __init__(self, rate):
        self.period = 1.0 / rate if rate > 0 else math.inf
        self.next = -math.inf
        self._last = -math.inf

    def due(self, t):
        """Return whether a tick is due at ``t`` (s), and if so schedule the next one."""
        if self.period == math.inf:
            return False
        if t < self._last:                       # a reset: time went back
            self.next = -math.inf
        self._last = t
        if t < self.next - 1e-9:
            return False
        ahead = self.next + self.period
        self.next = ahead if ahead > t else t + self.period
        return True


class PlantDisplay:
    """
    The display publishers of a plant_sim ``node`` for ``bundle`` / ``plant``.

    ``values`` holds :data:`PARAMETERS` by name; ``frames`` is ``(odom_frame,
    base_frame)``.  :meth:`configure` adopts new values (the paths restart when their
    length or the frames change).
    """

    def __init__(self, node):
        self._node = node
        self._pubs = {}
        self._key = None
        self._markers = None
        self._paths = None
        self._t = -math.inf

    def _publisher(self, msg_type, topic):
        """
        Create the publisher of ``topic`` once, without QoS event handlers.

        rclpy's default handlers (incompatible QoS / type warnings) are waitables that the
        executor adds to every wait; a display topic does without them.
        """
        if topic not in self._pubs:
            self._pubs[topic] = self._node.create_publisher(
                msg_type, topic, STREAM_QOS,
                event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))
        return self._pubs[topic]

    def configure(self, bundle, plant, values, frames, odometry):
        """Adopt the model, the display parameters, the frame names and the odometry."""
        self._plant = plant
        self._odometry = odometry
        self._kind, self._shape = body_shape(bundle)
        self._odom, base = frames
        self._frame = self._odom if values['marker_frame'] == 'odom' else base
        key = (id(bundle), id(plant), id(odometry), int(values['path_length']), frames,
               values['marker_frame'], values['marker_rate'] > 0, values['path_rate'] > 0)
        self._marker_rate = _Rate(float(values['marker_rate']))
        self._path_rate = _Rate(float(values['path_rate']))
        if key == self._key:
            return
        self._key = key
        self._chain_points = ChainPoints(self._shape) if self._kind == 'chain' else None
        self._markers = None
        if self._kind is not None and values['marker_rate'] > 0:
            self._publisher(MarkerArray, 'body_markers')
            self._markers = MarkerStream(self._template())
        self._paths = None
        if values['path_rate'] > 0:
            self._publisher(Path, 'path')
            size = int(values['path_length'])
            self._paths = [PathStream(size, self._odom)]
            if self._kind == 'chain':
                self._publisher(Path, 'head_path')
                self._paths.append(PathStream(size, self._odom))

    def _template(self):
        if self._kind == 'chain':
            eta = self._plant.eta
            pts = self._shape.link_positions(self._odometry.link_angles(eta, np.zeros(3)))
            return body_markers(pts, 0, self._frame)
        from ..models.body_points import wing_points
        left, right = wing_points(self._shape, np.zeros(self._plant.n))
        msg = MarkerArray()
        for j, pts in enumerate((left, right)):
            marker = wing_markers(pts, 0, self._frame, ns='wing').markers[0]
            marker.id = j
            msg.markers.append(marker)
        return msg

    def body_points(self, theta, w, state, chain=None):
        """
        Return (points (k, 3), positions (markers, 3)) of the body in the marker frame.

        ``state`` is the BaseLinkState of the plant state (theta, w); ``chain`` a link
        chain's points in odom (computed when None).
        """
        positions = np.zeros((2, 3))
        com = state.position
        if self._kind == 'chain':
            pts = self.chain_points(theta, w, state) if chain is None else chain
            if self._frame != self._odom:
                pts = pts.copy()
                pts[:, :2] = to_frame(pts[:, :2], com[:2], state.yaw)
            positions[1] = pts[0]
            return pts, positions
        from ..models.body_points import wing_points
        body = np.vstack(wing_points(self._shape, np.asarray(theta) - self._plant.eta))
        pts = np.column_stack((body[:, 1], -body[:, 0], body[:, 2]))
        if self._frame == self._odom:
            pts = pts + com
        return pts, positions

    def chain_points(self, theta, w, state):
        """Return a link chain's joint and end points (n + 1, 3) in odom."""
        return self._chain_points(self._odometry.link_angles(theta, w), state.position[:2])

    def update(self, t, theta, w, stamp, state):
        """After a state publication: publish what is due at integrator time ``t``."""
        stamp_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
        if t < self._t:
            self.clear()                          # a reset: the paths restart
        self._t = t
        body = self._markers is not None and self._marker_rate.due(t)
        path = self._paths is not None and self._path_rate.due(t)
        if not (body or path):
            return
        com = state.position
        chain = None if self._chain_points is None else self.chain_points(theta, w, state)
        if body:
            points, positions = self.body_points(theta, w, state, chain)
            self._pubs['body_markers'].publish(self._markers.write(points, positions,
                                                                   stamp_ns))
        if path:
            com_path = self._paths[0]
            com_path.append(stamp_ns, com[0], com[1], state.yaw)
            self._pubs['path'].publish(com_path.payload())
            if len(self._paths) > 1:
                # the head: the free end of link 1, heading away from the body
                head = chain[0]
                angle = float(self._odometry.link_angles(theta, w)[0]) + math.pi
                self._paths[1].append(stamp_ns, head[0], head[1], angle)
                self._pubs['head_path'].publish(self._paths[1].payload())

    def clear(self):
        """Forget the paths (after a reset of the state)."""
        for path in self._paths or ():
            path.clear()
