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

For a stream at tens of Hz the message objects cost more than the plant they show
(``bench/bench_markers.py``), so the streams publish serialized bytes written in place
(:mod:`~rectifier_ros.nodes.cdr_template`): :class:`MarkerStream` (a MarkerArray of fixed
layout) and :class:`PathStream` (a ring of poses).  :class:`PlantDisplay` is what
``plant_sim`` publishes from its state: ``body_markers``, ``path`` (centre of mass) and
``head_path`` at rates in simulated time.
"""

from collections import deque
import math

from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .cdr_template import build, CdrTemplate, sentinel_seconds, sentinels_f64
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


def _split_ns(stamp_ns):
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return sec, nsec


class MarkerStream:
    """
    A MarkerArray of fixed layout as publishable bytes: points, positions, stamps rewritten.

    ``msg`` is the template (its strings, types, scales, colours and point counts stay);
    :meth:`write` takes all markers' points in marker order ((k_total, 3)), each marker's
    ``pose.position`` ((markers, 3)) and the stamp of every header.
    """

    def __init__(self, msg):
        data = serialize_message(msg)
        build(lambda: self._build(deserialize_message(data, MarkerArray)))   # no shared fields

    def _build(self, msg):
        counts = [len(m.points) for m in msg.markers]
        total, count = sum(counts), len(msg.markers)
        values = sentinels_f64(3 * (total + count))
        secs, nsecs = sentinel_seconds(count)
        k = 0
        for j, m in enumerate(msg.markers):
            for p in m.points:
                p.x, p.y, p.z = (float(v) for v in values[3 * k:3 * k + 3])
                k += 1
            pos = m.pose.position
            pos.x, pos.y, pos.z = (float(v) for v in values[3 * (total + j):3 * (total + j) + 3])
            m.header.stamp.sec, m.header.stamp.nanosec = int(secs[j]), int(nsecs[j])
        self.counts = counts
        self._cdr = CdrTemplate(msg)
        self._points = self._cdr.locate_f64(values[:3 * total]).reshape(total, 3)
        self._positions = self._cdr.locate_f64(values[3 * total:]).reshape(count, 3)
        self._sec = self._cdr.locate_u32(secs)
        self._nsec = self._cdr.locate_u32(nsecs)

    def write(self, points, positions, stamp_ns):
        """Write ``points`` (k_total, 3), ``positions`` (markers, 3), the stamp; return bytes."""
        cdr = self._cdr
        cdr.f64[self._points] = points
        cdr.f64[self._positions] = positions
        cdr.u32[self._sec], cdr.u32[self._nsec] = _split_ns(stamp_ns)
        return cdr.payload()

    def message(self):
        """Return the current bytes as a MarkerArray (for tests and logs)."""
        return deserialize_message(self._cdr.payload(), MarkerArray)


class PathStream:
    """
    A nav_msgs/Path of the latest ``max_length`` poses (oldest first) as publishable bytes.

    The poses live in a ring of serialized PoseStamped (the layout of a sequence element
    after the first, whose doubles are 8-byte aligned); :meth:`payload` writes the oldest
    into the first element of the CDR bytes of a full path, copies the rest as one or two
    blocks, and returns the first ``len(self)`` poses (the path is stamped with its newest
    pose, zero when empty).  Positions are planar (z = 0), orientations a yaw about z.
    """

    FIELDS = (('sec', '<u4'), ('nsec', '<u4'), ('x', '<f8'), ('y', '<f8'), ('qz', '<f8'),
              ('qw', '<f8'))

    def __init__(self, max_length, frame_id='odom'):
        size = int(max_length)
        if size < 1:
            raise ValueError(f'max_length must be >= 1, got {max_length}')
        self.max_length, self.frame_id = size, frame_id
        build(self._build)

    def _build(self):
        size, frame_id = self.max_length, self.frame_id
        full = size + 2                      # spare elements give the sequence stride
        msg = Path()
        msg.header.frame_id = frame_id
        values = sentinels_f64(4 * full).reshape(4, full)
        secs, nsecs = sentinel_seconds(full + 1)
        for k in range(full):
            pose = PoseStamped()
            pose.header.frame_id = frame_id
            pose.header.stamp.sec, pose.header.stamp.nanosec = int(secs[k]), int(nsecs[k])
            p, q = pose.pose.position, pose.pose.orientation
            p.x, p.y, q.z, q.w = (float(v) for v in values[:, k])
            msg.poses.append(pose)
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(secs[full]), int(nsecs[full])
        cdr = CdrTemplate(msg)
        sec, nsec = cdr.locate_u32(secs), cdr.locate_u32(nsecs)
        fx, fy, fqz, fqw = (cdr.locate_f64(v) for v in values)
        byte = {'sec': 4 * sec[:full], 'nsec': 4 * nsec[:full], 'x': 4 + 8 * fx,
                'y': 4 + 8 * fy, 'qz': 4 + 8 * fqz, 'qw': 4 + 8 * fqw}
        starts = 4 * sec[:full]              # each element begins with its stamp
        self._count_at = int(sec[0]) - 1     # the sequence length precedes pose 0
        if cdr.u32[self._count_at] != full:
            raise ValueError('unexpected CDR layout of nav_msgs/Path')
        self._stride = stride = int(starts[2] - starts[1])
        self._start = int(starts[0]), int(starts[1])
        self._buffer, self._u32 = cdr.buffer, cdr.u32
        self._head = 4 * int(sec[full]), 4 * int(nsec[full])
        self._ring = bytearray(bytes(cdr.buffer[starts[1]:starts[2]]) * size)
        self._views, self._first = {}, {}
        for name, dtype in self.FIELDS:
            self._views[name] = np.ndarray((size,), dtype=dtype, buffer=self._ring,
                                           offset=int(byte[name][1] - starts[1]),
                                           strides=(stride,))
            self._first[name] = np.ndarray((1,), dtype=dtype, buffer=cdr.buffer,
                                           offset=int(byte[name][0]))
        self._uniform = starts[1] - starts[0] == stride and all(
            byte[name][0] - starts[0] == byte[name][1] - starts[1] for name in byte)
        self._next = self._count = 0

    def __len__(self):
        return self._count

    def clear(self):
        """Forget every pose."""
        self._next = self._count = 0

    def append(self, stamp_ns, x, y, yaw=0.0):
        """Add the pose at ``stamp_ns``: position (x, y), heading ``yaw`` (rad)."""
        k, v = self._next, self._views
        v['sec'][k], v['nsec'][k] = _split_ns(stamp_ns)
        v['x'][k], v['y'][k] = x, y
        v['qz'][k], v['qw'][k] = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
        self._next = (k + 1) % self.max_length
        self._count = min(self._count + 1, self.max_length)

    def _copy_rows(self, at, first, count):
        """Copy ``count`` ring rows from row ``first`` on (wrapping) to byte ``at``."""
        buf, ring, stride, size = self._buffer, memoryview(self._ring), self._stride, \
            self.max_length
        part = min(count, size - first)
        buf[at:at + part * stride] = ring[first * stride:(first + part) * stride]
        if count > part:
            at += part * stride
            buf[at:at + (count - part) * stride] = ring[:(count - part) * stride]

    def payload(self):
        """Return the serialized Path of the poses held, oldest first."""
        n, size, stride, buf = self._count, self.max_length, self._stride, self._buffer
        self._u32[self._count_at] = n
        head_sec, head_nsec = self._head
        if n == 0:
            buf[head_sec:head_sec + 4] = buf[head_nsec:head_nsec + 4] = bytes(4)
            return bytes(memoryview(buf)[:self._start[0]])
        oldest, newest = (self._next - n) % size, (self._next - 1) % size
        if self._uniform:                    # pose 0 laid out as the others: all rows
            self._copy_rows(self._start[0], oldest, n)
        else:
            for name, first in self._first.items():
                first[0] = self._views[name][oldest]
            self._copy_rows(self._start[1], (oldest + 1) % size, n - 1)
        row = memoryview(self._ring)[newest * stride:newest * stride + 8]
        buf[head_sec:head_sec + 4], buf[head_nsec:head_nsec + 4] = row[:4], row[4:]
        return bytes(memoryview(buf)[:self._start[1] + (n - 1) * stride])

    def message(self):
        """Return :meth:`payload` as a nav_msgs/Path (for tests and logs)."""
        return deserialize_message(self.payload(), Path)
