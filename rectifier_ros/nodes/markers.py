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
(``bench/bench_markers.py``), so the streams publish CDR bytes: a template's, numbers put in
place (:mod:`~rectifier_ros.nodes.cdr_template`): :class:`MarkerStream` (a MarkerArray of fixed
layout) and :class:`PathStream` (a ring of poses).  :class:`PlantDisplay` is what
``plant_sim`` publishes from its state: ``body_markers``, ``path`` (centre of mass) and
``head_path`` at rates in simulated time.
"""

from collections import deque
import math
import struct

from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .cdr_template import build, CdrTemplate, HEADER, sentinel_seconds, sentinels_f64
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


#: A builtin_interfaces/Time in CDR (int32 sec, uint32 nanosec) and a sequence length.
_TIME, _COUNT = struct.Struct('<iI'), struct.Struct('<I')


def _runs(indices):
    """Split ascending-by-one stretches of ``indices``: [(position in indices, first, count)]."""
    idx = np.asarray(indices).reshape(-1)
    breaks = np.flatnonzero(np.diff(idx) != 1) + 1
    starts = np.concatenate(([0], breaks))
    ends = np.concatenate((breaks, [len(idx)]))
    return [(int(a), int(idx[a]), int(b - a)) for a, b in zip(starts, ends)]


def _time_offsets(cdr, secs, nsecs):
    """Return the byte offsets of Time fields located by their sentinels (sec, nanosec)."""
    sec, nsec = cdr.locate_u32(secs), cdr.locate_u32(nsecs)
    if not np.array_equal(nsec, sec + 1):
        raise ValueError('unexpected CDR layout of builtin_interfaces/Time')
    return [4 * int(i) for i in sec]


class MarkerStream:
    """
    A MarkerArray of fixed layout as publishable bytes: points, positions, stamps rewritten.

    ``msg`` is the template (its strings, types, scales, colours and point counts stay).
    ``points`` ((k_total, 3): all markers' points in marker order) and ``positions``
    ((markers, 3): each marker's ``pose.position``) are the numbers a publication carries.
    The CDR bytes are a list of pieces: the template's constant bytes, the stretches of
    consecutive doubles (a marker's points, a position) as views of ``points`` and
    ``positions``, and the header stamps; :meth:`payload` joins them with the stamp
    given, :meth:`write` sets the numbers first.  ``position_points`` maps a marker to the
    point its ``pose.position`` repeats (a head sphere on a strip's first point): that
    position's bytes are the point's, and its row of ``positions`` is not used.
    """

    def __init__(self, msg, position_points=None):
        data = serialize_message(msg)
        self._position_points = dict(position_points or {})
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
        cdr = CdrTemplate(msg)
        self.points = np.zeros((total, 3))
        self.positions = np.zeros((count, 3))
        variable = [(at, 8, None) for at in _time_offsets(cdr, secs, nsecs)]
        point_bytes = memoryview(self.points).cast('B')
        for source, found in ((self.points, cdr.locate_f64(values[:3 * total])),
                              (self.positions, cdr.locate_f64(values[3 * total:]))):
            raw = memoryview(source).cast('B')
            for at, first, size in _runs(found):
                for start in range(at, at + size, 3 if source is self.positions else size):
                    view = raw[8 * start:8 * (at + size)]
                    if source is self.positions:
                        point = self._position_points.get(start // 3)
                        view = raw[8 * start:8 * start + 24] if point is None else \
                            point_bytes[24 * point:24 * point + 24]
                    variable.append((HEADER + 8 * (first + start - at), len(view), view))
        template = memoryview(bytes(cdr.buffer))
        self._pieces, self._stamp_pieces, end = [], [], 0
        for start, size, view in sorted(variable, key=lambda piece: piece[0]):
            if start < end:
                raise ValueError('unexpected CDR layout of visualization_msgs/MarkerArray')
            self._pieces.append(template[end:start])
            if view is None:
                self._stamp_pieces.append(len(self._pieces))
            self._pieces.append(view)
            end = start + size
        self._pieces.append(template[end:])
        self._last = self.payload(0)

    def write(self, points, positions, stamp_ns):
        """Set ``points`` (k_total, 3), ``positions`` (markers, 3); return :meth:`payload`."""
        self.points[...] = points
        self.positions[...] = positions
        return self.payload(stamp_ns)

    def payload(self, stamp_ns):
        """Return the bytes of ``points`` and ``positions`` with every stamp ``stamp_ns``."""
        pieces, stamp = self._pieces, _TIME.pack(*divmod(stamp_ns, 1_000_000_000))
        for k in self._stamp_pieces:
            pieces[k] = stamp
        self._last = out = b''.join(pieces)
        return out

    def message(self):
        """Return the bytes of the last payload as a MarkerArray (for tests and logs)."""
        return deserialize_message(self._last, MarkerArray)


class _Rows:
    """
    Serialized PoseStamped rows of one layout: ``length`` bytes each, ``count`` of them.

    :meth:`put` writes a pose into a row with one struct: the stamp, the constant bytes
    up to the position (the frame name), x and y, the constant bytes up to the
    orientation's z (position z and orientation x, y: zero), z and w.
    """

    def __init__(self, element, at_xy, at_q, count):
        self.length, self.layout = len(element), (len(element), at_xy, at_q)
        self.rows = bytearray(bytes(element) * count)
        self.view = memoryview(self.rows)
        self._format = struct.Struct(f'<iI{at_xy - 8}s2d{at_q - at_xy - 16}s2d')
        self._name = bytes(element[8:at_xy])
        self._zeros = bytes(element[at_xy + 16:at_q])

    def put(self, k, stamp, x, y, qz, qw):
        """Write the pose into row ``k``."""
        self._format.pack_into(self.rows, k * self.length, stamp[0], stamp[1], self._name,
                               x, y, self._zeros, qz, qw)


class PathStream:
    """
    A nav_msgs/Path of the latest ``max_length`` poses (oldest first) as publishable bytes.

    The CDR bytes of a Path are a prefix (its header, the sequence length) and the poses,
    each a serialized PoseStamped: the first one laid out from the prefix's end, the others
    (``stride`` bytes each) as any later sequence element, whose doubles CDR aligns to 8
    bytes from the payload's start; the two layouts differ when the frame name moves the
    first pose's doubles by 4 bytes.  The poses live in a ring of rows in the later
    elements' layout and, when the layouts differ, a ring in the first pose's.
    :meth:`payload` joins the prefix (the stamp of the newest pose, zero when empty, and
    the length) and the rows, oldest first (one or two blocks of the ring).  Positions
    are planar (z = 0), orientations a yaw about z.
    """

    def __init__(self, max_length, frame_id='odom'):
        size = int(max_length)
        if size < 1:
            raise ValueError(f'max_length must be >= 1, got {max_length}')
        self.max_length, self.frame_id = size, frame_id
        build(self._build)

    def _build(self):
        size, frame_id = self.max_length, self.frame_id
        full = 3                             # three elements: both layouts and the stride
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
        buf = cdr.buffer
        stamps = _time_offsets(cdr, secs, nsecs)
        fx, fy, fqz, fqw = (HEADER + 8 * cdr.locate_f64(v) for v in values)
        if not (np.array_equal(fy, fx + 8) and np.array_equal(fqw, fqz + 8)):
            raise ValueError('unexpected CDR layout of geometry_msgs/Pose')
        starts = stamps[:full] + [len(buf)]  # each element begins with its stamp
        head, count_at = stamps[full], starts[0] - 4    # the length precedes pose 0
        if _COUNT.unpack_from(buf, count_at)[0] != full or head >= count_at or \
                starts[2] - starts[1] != starts[3] - starts[2]:
            raise ValueError('unexpected CDR layout of nav_msgs/Path')

        def rows(k, count):
            element = buf[starts[k]:starts[k + 1]]
            return _Rows(element, int(fx[k]) - starts[k], int(fqz[k]) - starts[k], count)
        self._rows = rows(1, size)
        first = rows(0, size)
        self._first = None if first.layout == self._rows.layout else first
        self._prefix = bytearray(buf[:starts[0]])
        self._prefix_format = struct.Struct(f'<iI{count_at - head - 8}sI')
        self._header_name = bytes(buf[head + 8:count_at])
        self._head = head
        self._next = self._count = 0
        self._newest = (0, 0)

    def __len__(self):
        return self._count

    def clear(self):
        """Forget every pose."""
        self._next = self._count = 0

    def append(self, stamp_ns, x, y, yaw=0.0):
        """Add the pose at ``stamp_ns``: position (x, y), heading ``yaw`` (rad)."""
        k, size = self._next, self.max_length
        self._newest = stamp = divmod(int(stamp_ns), 1_000_000_000)
        qz, qw = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
        self._rows.put(k, stamp, x, y, qz, qw)
        if self._first is not None:
            self._first.put(k, stamp, x, y, qz, qw)
        self._next = (k + 1) % size
        self._count = min(self._count + 1, size)

    def payload(self):
        """Return the serialized Path of the poses held, oldest first."""
        n, prefix = self._count, self._prefix
        sec, nsec = self._newest if n else (0, 0)
        self._prefix_format.pack_into(prefix, self._head, sec, nsec, self._header_name, n)
        if n == 0:
            return bytes(prefix)
        size, rows = self.max_length, self._rows
        oldest, stride, view = (self._next - n) % size, rows.length, rows.view
        pieces = [prefix]
        if self._first is not None:          # pose 0 in its own layout, the rest as rows
            length = self._first.length
            pieces.append(self._first.view[oldest * length:(oldest + 1) * length])
            oldest, n = (oldest + 1) % size, n - 1
        wrap = min(n, size - oldest)
        pieces.append(view[oldest * stride:(oldest + wrap) * stride])
        if n > wrap:
            pieces.append(view[:(n - wrap) * stride])
        return b''.join(pieces)

    def message(self):
        """Return :meth:`payload` as a nav_msgs/Path (for tests and logs)."""
        return deserialize_message(self.payload(), Path)
