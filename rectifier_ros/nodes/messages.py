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
Conversions between core arrays and ROS messages (no numerics here).

The gait message (contract between planner and oscillator):
``trajectory_msgs/JointTrajectory`` with ``joint_names`` = actuator names and
N >= 3 points at ``t_k = k T / N``, k = 0..N-1: one period on ``[0, T)``,
the point at T (a repeat of the first) *not* included.  ``positions`` are the
actuator displacements with the nominal posture, ``velocities`` and
``accelerations`` their derivatives, ``effort`` the input u(t).  Readers
(:func:`trajectory_arrays` + :func:`rectifier_ros.core.harmonic.fit_trajectory`)
accept the point at T as well.

Writers for the oscillator's outputs reuse one preallocated message and write
into its ``array('d')`` buffers through numpy views, so a 1 kHz stream builds
no Python lists per tick.
"""

from array import array
from dataclasses import dataclass

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import TwistStamped
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ..core.errors import InvalidArgumentError

#: Largest accepted gait: points per period and joints.
MAX_POINTS = 4096
MAX_JOINTS = 256
#: Largest accepted serialized gait message (bytes); checked before deserializing.
MAX_GAIT_BYTES = 16 * 1024 * 1024
NS = 1_000_000_000


def duration_msg(seconds):
    """Return ``builtin_interfaces/Duration`` for ``seconds`` >= 0 (rounded to 1 ns)."""
    ns = int(round(float(seconds) * NS))
    return Duration(sec=ns // NS, nanosec=ns % NS)


def time_msg(nanoseconds):
    """Return ``builtin_interfaces/Time`` for an integer time in ns."""
    ns = int(nanoseconds)
    return Time(sec=ns // NS, nanosec=ns % NS)


def _doubles(values):
    """Return ``array('d')`` holding a float64 ndarray's values (no Python list)."""
    return array('d', np.ascontiguousarray(values, dtype=np.float64).tobytes())


def _gait_samples(gait, samples_per_cycle):
    """
    Sample one period of ``gait`` for the gait message.

    Returns ``(ns, fields)``: ``time_from_start`` of each point in integer ns
    (rounded as :func:`duration_msg` rounds) and the (N, l) arrays of
    ``positions``, ``velocities``, ``accelerations`` and ``effort``.
    """
    samples = gait.one_period(samples_per_cycle)
    ns = [int(round(float(t) * NS)) for t in samples['t']]
    fields = [np.ascontiguousarray(samples[key], dtype=np.float64)
              for key in ('phi', 'phi_dot', 'phi_ddot', 'u')]
    return ns, fields


def gait_to_trajectory(gait, samples_per_cycle, stamp=None):
    """
    Return one period of ``gait`` as the ``gait`` JointTrajectory message.

    Parameters
    ----------
    gait : rectifier_ros.core.gait.Gait
        The gait; ``gait.one_period(samples_per_cycle)`` gives the samples.
    samples_per_cycle : int
        N >= 3 points at ``t_k = k T / N``, k = 0..N-1 (T itself excluded).
    stamp : builtin_interfaces.msg.Time, optional
        ``header.stamp``; default zero ("start now").

    """
    ns, fields = _gait_samples(gait, samples_per_cycle)
    n_joints = fields[0].shape[1]
    pos, vel, acc, eff = (array('d', f.tobytes()) for f in fields)
    msg = JointTrajectory()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.joint_names = list(gait.joint_names)
    points = []
    for k, t_ns in enumerate(ns):
        lo, hi = k * n_joints, (k + 1) * n_joints
        sec, nanosec = divmod(t_ns, NS)
        points.append(JointTrajectoryPoint(
            positions=pos[lo:hi], velocities=vel[lo:hi], accelerations=acc[lo:hi],
            effort=eff[lo:hi], time_from_start=Duration(sec=sec, nanosec=nanosec)))
    msg.points = points
    return msg


@dataclass(frozen=True, eq=False)
class TrajectoryArrays:
    """Arrays of a JointTrajectory: ``t`` (N,) in s, fields (N, l) or None if empty."""

    names: tuple
    t: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray = None
    accelerations: np.ndarray = None
    efforts: np.ndarray = None


def check_names(names, field='joint_names', max_joints=MAX_JOINTS):
    """Return ``names`` as a tuple; raise unless nonempty, unique and not too many."""
    names = tuple(names)
    if not names:
        raise InvalidArgumentError(f'{field} is empty')
    if len(names) > max_joints:
        raise InvalidArgumentError(f'{field} has {len(names)} entries (at most {max_joints})')
    if any(not nm for nm in names):
        raise InvalidArgumentError(f'{field} contains an empty name')
    if len(set(names)) != len(names):
        dup = sorted({nm for nm in names if names.count(nm) > 1})
        raise InvalidArgumentError(f'{field} has duplicate names: {", ".join(dup)}')
    return names


def _field(points, attr, n_joints, required):
    """Stack one field of every point into (N, l); None when all are empty."""
    lengths = [len(getattr(p, attr)) for p in points]
    if not required and not any(lengths):
        return None
    for k, size in enumerate(lengths):
        if size != n_joints:
            raise InvalidArgumentError(
                f'points[{k}].{attr} has {size} entries; expected {n_joints} '
                f'(one per joint name{"" if required else ", or empty in every point"})')
    return np.array([np.frombuffer(getattr(p, attr), dtype=np.float64) for p in points])


def trajectory_arrays(msg, max_points=MAX_POINTS, max_joints=MAX_JOINTS):
    """
    Convert a JointTrajectory to :class:`TrajectoryArrays`, checking its structure.

    Raises
    ------
    InvalidArgumentError
        Naming the field: empty, duplicate or too many joint names, fewer
        than 3 or more than ``max_points`` points, array lengths that differ
        from the joint count (velocities, accelerations and effort may be
        empty in every point), a negative ``time_from_start``.  Values
        (NaN, uniform time grid, single harmonic) are checked by
        :func:`rectifier_ros.core.harmonic.fit_trajectory`.

    """
    names = check_names(msg.joint_names, max_joints=max_joints)
    points = msg.points
    if len(points) < 3:
        raise InvalidArgumentError(f'points has {len(points)} entries; need at least 3 '
                                   'samples of the period')
    if len(points) > max_points:
        raise InvalidArgumentError(f'points has {len(points)} entries (at most {max_points})')
    n_joints = len(names)
    positions = _field(points, 'positions', n_joints, True)
    fields = {attr: _field(points, attr, n_joints, False)
              for attr in ('velocities', 'accelerations', 'effort')}
    ns = np.array([p.time_from_start.sec * NS + p.time_from_start.nanosec for p in points],
                  dtype=np.int64)
    if ns.min() < 0:
        raise InvalidArgumentError('points[].time_from_start must not be negative')
    return TrajectoryArrays(names=names, t=ns * 1e-9, positions=positions,
                            velocities=fields['velocities'],
                            accelerations=fields['accelerations'], efforts=fields['effort'])


def cmd_vel_twist(twist):
    """
    Return ``(linear.x, linear.y, angular.z)`` of a ``cmd_vel`` ``geometry_msgs/Twist``.

    REP 103 in ``base_link`` axes: ``linear.x > 0`` forward (tail to head), ``linear.y``
    to the left, ``angular.z > 0`` counter-clockwise seen from above (m/s, rad/s).  The
    planner converts it to the model's axes (:mod:`.twist_command`).
    """
    return float(twist.linear.x), float(twist.linear.y), float(twist.angular.z)


def twist_stamped(stamp, frame_id, linear_x, linear_y, angular_z):
    """Return a ``geometry_msgs/TwistStamped`` (REP 103 twist in ``frame_id`` axes)."""
    msg = TwistStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.twist.linear.x = float(linear_x)
    msg.twist.linear.y = float(linear_y)
    msg.twist.angular.z = float(angular_z)
    return msg


def below_speed_floor(speed, deadband):
    """Whether a target ``speed`` is too small to plan for: ``|speed| < deadband`` (or 0)."""
    return speed == 0 or abs(speed) < deadband


def _view(buf):
    return np.asarray(memoryview(buf))


class JointStateWriter:
    """A reusable ``sensor_msgs/JointState`` whose arrays are numpy views."""

    def __init__(self, names, effort=True):
        """Preallocate the message for ``names`` (effort optional)."""
        n = len(names)
        self.msg = JointState()
        self.msg.name = list(names)
        self.msg.position = array('d', bytes(8 * n))
        self.msg.velocity = array('d', bytes(8 * n))
        self.msg.effort = array('d', bytes(8 * n)) if effort else array('d')
        self.position = _view(self.msg.position)
        self.velocity = _view(self.msg.velocity)
        self.effort = _view(self.msg.effort) if effort else None

    def write(self, stamp_ns, position, velocity, effort=None):
        """Fill the message in place and return it."""
        stamp = self.msg.header.stamp
        stamp.sec, stamp.nanosec = divmod(int(stamp_ns), NS)
        self.position[:] = position
        self.velocity[:] = velocity
        if self.effort is not None and effort is not None:
            self.effort[:] = effort
        return self.msg


class MultiArrayWriter:
    """A reusable ``std_msgs/Float64MultiArray`` of joint positions (joint order)."""

    def __init__(self, names):
        """Preallocate for ``len(names)`` joints, layout dimension ``joints``."""
        n = len(names)
        self.msg = Float64MultiArray()
        self.msg.layout.dim = [MultiArrayDimension(label='joints', size=n, stride=n)]
        self.msg.data = array('d', bytes(8 * n))
        self.data = _view(self.msg.data)

    def write(self, values):
        """Fill the message in place and return it."""
        self.data[:] = values
        return self.msg


def window_to_trajectory(names, stamp_ns, offsets, positions, velocities):
    """
    Return a JointTrajectory window (positions + velocities).

    ``header.stamp`` is the window's start time ``stamp_ns`` (ns) and point k
    has ``time_from_start = offsets[k]`` (s); ``positions`` / ``velocities``
    are (k, l).
    """
    msg = JointTrajectory()
    msg.header.stamp = time_msg(stamp_ns)
    msg.joint_names = list(names)
    points = []
    for k, dt in enumerate(offsets):
        point = JointTrajectoryPoint()
        point.positions = _doubles(positions[k])
        point.velocities = _doubles(velocities[k])
        point.time_from_start = duration_msg(dt)
        points.append(point)
    msg.points = points
    return msg


def joint_state_positions(msg, index):
    """
    Measured positions of ``msg`` in a joint order.

    ``index`` maps joint name to its position in the output.  Returns
    ``(positions, mask)`` with NaN and False for joints not in ``msg``.

    Raises
    ------
    InvalidArgumentError
        If ``position`` and ``name`` differ in length or names repeat.

    """
    names = list(msg.name)
    if len(msg.position) != len(names):
        raise InvalidArgumentError(
            f'joint_states: position has {len(msg.position)} entries for {len(names)} names')
    if len(set(names)) != len(names):
        raise InvalidArgumentError('joint_states: duplicate joint names')
    out = np.full(len(index), np.nan)
    values = np.frombuffer(msg.position, dtype=np.float64) if names else ()
    for name, value in zip(names, values):
        k = index.get(name)
        if k is not None:
            out[k] = value
    return out, np.isfinite(out)
