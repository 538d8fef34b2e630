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
RViz / Foxglove messages of the body: visualization_msgs/MarkerArray and nav_msgs/Path.

Arrays in, messages out (no node here): the caller computes the points from the model
(``LinkChain.link_positions`` for a link chain: row 0 the head, row n the tail) and chooses
the frame.  Markers of one array share ``header`` (frame and the stamp of the state they
show); ids are fixed per namespace so that each publication replaces the previous one.

* :func:`body_markers`: the links as one LINE_STRIP through the joint and end points, the
  head as a SPHERE; :class:`BodyMarkerWriter` updates one such message in place (a stream);
* :func:`wing_markers`: a wing grid as POINTS, or as a TRIANGLE_LIST given the triangles;
* :func:`envelope_markers`: the body at a few phases of a gait, one LINE_STRIP each;
* :class:`PathTrail`: a nav_msgs/Path of the latest ``max_length`` poses.
"""

from collections import deque
import math

from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
import numpy as np
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .messages import time_msg

BODY_COLOR = (0.95, 0.55, 0.1, 1.0)
HEAD_COLOR = (0.85, 0.1, 0.1, 1.0)
WING_COLOR = (0.2, 0.5, 0.9, 0.8)


def _color(rgba):
    r, g, b, a = (float(c) for c in rgba)
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _points(xyz):
    """(k, 2) or (k, 3) array -> geometry_msgs/Point list (z = 0 for planar points)."""
    arr = np.asarray(xyz, dtype=float)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3) or not np.all(np.isfinite(arr)):
        raise ValueError(f'points must be a finite (k, 2) or (k, 3) array, got {arr.shape}')
    if arr.shape[1] == 2:
        arr = np.column_stack((arr, np.zeros(len(arr))))
    return [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in arr]


def _marker(kind, ns, marker_id, stamp_ns, frame_id, color):
    m = Marker()
    m.header.stamp = time_msg(stamp_ns)
    m.header.frame_id = frame_id
    m.ns, m.id, m.type, m.action = ns, int(marker_id), kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.color = _color(color)
    return m


def to_frame(points, origin, yaw):
    """Points (k, 2) of the world frame in a frame at ``origin`` rotated by ``yaw`` (rad)."""
    c, s = math.cos(yaw), math.sin(yaw)
    d = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
    return np.column_stack((c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]))


def body_markers(points, stamp_ns, frame_id='odom', ns='body', line_width=None,
                 head_diameter=None, color=BODY_COLOR, head_color=HEAD_COLOR):
    """
    Return the MarkerArray of a link chain: a LINE_STRIP through ``points``, a head SPHERE.

    ``points`` is (n + 1, 2|3).

    ``points`` row 0 is the head (the free end of link 1), row i the joint between links
    i and i + 1.  Widths default to 1 % and 4 % of the body length.
    """
    pts = _points(points)
    if len(pts) < 2:
        raise ValueError('a body needs at least two points')
    arr = np.asarray(points, dtype=float)
    length = float(np.sum(np.linalg.norm(np.diff(arr, axis=0), axis=1)))
    strip = _marker(Marker.LINE_STRIP, ns, 0, stamp_ns, frame_id, color)
    strip.points = pts
    strip.scale.x = line_width or 0.01 * length
    head = _marker(Marker.SPHERE, ns, 1, stamp_ns, frame_id, head_color)
    head.pose.position = pts[0]
    d = head_diameter or 0.04 * length
    head.scale.x = head.scale.y = head.scale.z = d
    return MarkerArray(markers=[strip, head])


class BodyMarkerWriter:
    """
    The MarkerArray of :func:`body_markers` for a stream: one message updated in place.

    Built for ``n_points`` points on the first :meth:`write` (widths from that body's
    length); later writes only set the points, the head and the stamps.
    """

    def __init__(self, frame_id='odom', ns='body'):
        self.frame_id, self.ns = frame_id, ns
        self.msg = None

    def write(self, points, stamp_ns):
        """Fill the message with ``points`` (n + 1, 2|3) at ``stamp_ns``; return it."""
        arr = np.asarray(points, dtype=float)
        if self.msg is None or len(self.msg.markers[0].points) != len(arr):
            self.msg = body_markers(arr, stamp_ns, self.frame_id, self.ns)
            return self.msg
        if not np.all(np.isfinite(arr)):
            raise ValueError('points must be finite')
        strip, head = self.msg.markers
        z = arr[:, 2].tolist() if arr.shape[1] == 3 else None
        for k, (p, (x, y)) in enumerate(zip(strip.points, arr[:, :2].tolist())):
            p.x, p.y = x, y
            if z is not None:
                p.z = z[k]
        head.pose.position.x, head.pose.position.y = strip.points[0].x, strip.points[0].y
        head.pose.position.z = strip.points[0].z
        stamp = time_msg(stamp_ns)
        strip.header.stamp = head.header.stamp = stamp
        return self.msg


def wing_markers(points, stamp_ns, frame_id='base_link', ns='wing', triangles=None,
                 point_size=0.01, color=WING_COLOR):
    """
    Return the MarkerArray of a wing grid: POINTS at ``points`` (k, 3), or a TRIANGLE_LIST.

    ``triangles`` (m, 3) are indices into ``points``; the list then holds 3 m points.
    """
    pts = _points(points)
    if triangles is None:
        m = _marker(Marker.POINTS, ns, 0, stamp_ns, frame_id, color)
        m.points = pts
        m.scale.x = m.scale.y = float(point_size)
        return MarkerArray(markers=[m])
    tri = np.asarray(triangles, dtype=int)
    if tri.ndim != 2 or tri.shape[1] != 3 or tri.min() < 0 or tri.max() >= len(pts):
        raise ValueError('triangles must be (m, 3) indices into points')
    m = _marker(Marker.TRIANGLE_LIST, ns, 0, stamp_ns, frame_id, color)
    m.points = [pts[i] for i in tri.reshape(-1)]
    m.scale.x = m.scale.y = m.scale.z = 1.0
    return MarkerArray(markers=[m])


def envelope_markers(shapes, stamp_ns, frame_id='base_link', ns='gait', line_width=None,
                     color=BODY_COLOR):
    """
    Return the MarkerArray of the body at k phases: one LINE_STRIP per shape (k, n + 1, 2|3).

    Marker j is shape j, its alpha falling from the colour's to a third of it.
    """
    arr = np.asarray(shapes, dtype=float)
    if arr.ndim != 3:
        raise ValueError(f'shapes must be (k, n + 1, 2|3), got {arr.shape}')
    out = MarkerArray()
    k = len(arr)
    for j, shape in enumerate(arr):
        rgba = list(color)
        rgba[3] = color[3] * (1.0 - (2.0 / 3.0) * j / max(1, k - 1))
        m = _marker(Marker.LINE_STRIP, ns, j, stamp_ns, frame_id, rgba)
        m.points = _points(shape)
        length = float(np.sum(np.linalg.norm(np.diff(shape, axis=0), axis=1)))
        m.scale.x = line_width or 0.01 * length
        out.markers.append(m)
    return out


class PathTrail:
    """The latest ``max_length`` poses as a nav_msgs/Path (oldest dropped first)."""

    def __init__(self, max_length, frame_id='odom'):
        if int(max_length) < 1:
            raise ValueError(f'max_length must be >= 1, got {max_length}')
        self.frame_id = frame_id
        self._poses = deque(maxlen=int(max_length))

    def __len__(self):
        return len(self._poses)

    def clear(self):
        self._poses.clear()

    def append(self, stamp_ns, x, y, yaw=0.0):
        """Add the pose at ``stamp_ns``: position (x, y), heading ``yaw`` (rad)."""
        pose = PoseStamped()
        pose.header.stamp = time_msg(stamp_ns)
        pose.header.frame_id = self.frame_id
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        pose.pose.orientation.z = math.sin(0.5 * yaw)
        pose.pose.orientation.w = math.cos(0.5 * yaw)
        self._poses.append(pose)

    def message(self):
        """Path stamped with its newest pose (zero when empty)."""
        msg = Path()
        msg.header.frame_id = self.frame_id
        if self._poses:
            msg.header.stamp = self._poses[-1].header.stamp
        msg.poses = list(self._poses)
        return msg
