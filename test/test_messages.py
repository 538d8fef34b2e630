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

"""Message conversions (rectifier_ros.nodes.messages); no executor, no DDS."""

from array import array

from builtin_interfaces.msg import Time
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rectifier_ros.core.errors import InvalidArgumentError
from rectifier_ros.core.gait import Gait
from rectifier_ros.core.harmonic import fit_trajectory
from rectifier_ros.nodes.messages import (duration_msg, gait_to_trajectory,
                                          joint_state_positions, JointStateWriter,
                                          MultiArrayWriter, trajectory_arrays,
                                          window_to_trajectory)
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory


def chain_gait(n=5, omega=3.7):
    """Return a gait with a non-trivial actuator map (phi = B^T theta) and posture."""
    rng = np.random.default_rng(7)
    B = np.tril(np.ones((n, n - 1)), -1)  # full column rank
    eta = rng.uniform(-0.2, 0.2, n)
    theta_hat = rng.normal(size=n) + 1j * rng.normal(size=n)
    u_hat = rng.normal(size=n - 1) + 1j * rng.normal(size=n - 1)
    return Gait(omega=omega, u_hat=0.1 * u_hat, theta_hat=0.1 * theta_hat, eta=eta, B=B,
                joint_names=tuple(f'j{k}' for k in range(n - 1)))


def test_gait_message_layout_and_exact_round_trip():
    gait = chain_gait()
    msg = gait_to_trajectory(gait, 16)
    assert list(msg.joint_names) == list(gait.joint_names)
    assert len(msg.points) == 16
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)  # zero = start now
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
                  for p in msg.points])
    np.testing.assert_allclose(t, np.arange(16) * gait.period / 16, atol=1e-9)  # 1 ns grid
    assert t[-1] < gait.period  # the point at T is not included
    ref = gait.one_period(16)
    np.testing.assert_array_equal(np.array(msg.points[3].positions), ref['phi'][3])
    np.testing.assert_array_equal(np.array(msg.points[3].effort), ref['u'][3])
    # Through the wire format (the oscillator subscribes raw) and back to phasors.
    arrays = trajectory_arrays(deserialize_message(serialize_message(msg), JointTrajectory))
    fit = fit_trajectory(arrays.t, arrays.positions, arrays.velocities, arrays.accelerations,
                         arrays.efforts)
    # 1 ns time quantization: relative errors ~ omega * 1e-9.
    assert fit.omega == pytest.approx(gait.omega, rel=1e-8)
    np.testing.assert_allclose(fit.phi_hat, gait.phi_hat, atol=1e-8)
    np.testing.assert_allclose(fit.offset, gait.phi_offset, atol=1e-8)
    np.testing.assert_allclose(fit.u_hat, gait.u_hat, atol=1e-8)
    assert not fit.endpoint


def test_gait_message_stamp_and_sample_count():
    msg = gait_to_trajectory(chain_gait(), 3, stamp=Time(sec=12, nanosec=5))
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 5)
    with pytest.raises(InvalidArgumentError, match='samples_per_cycle'):
        gait_to_trajectory(chain_gait(), 2)


def test_trajectory_with_endpoint_is_read_too():
    gait = chain_gait()
    msg = gait_to_trajectory(gait, 8)
    last = gait_to_trajectory(gait, 8).points[0]
    last.time_from_start = duration_msg(gait.period)
    msg.points = list(msg.points) + [last]
    arrays = trajectory_arrays(msg)
    fit = fit_trajectory(arrays.t, arrays.positions, arrays.velocities)
    assert fit.endpoint and fit.omega == pytest.approx(gait.omega, rel=1e-8)


def _bad(mutate):
    msg = gait_to_trajectory(chain_gait(), 8)
    mutate(msg)
    return msg


def _set(point, **fields):
    for key, value in fields.items():
        setattr(point, key, value)


@pytest.mark.parametrize('mutate, message', [
    (lambda m: setattr(m, 'joint_names', []), 'joint_names is empty'),
    (lambda m: setattr(m, 'joint_names', ['a', 'a', 'b', 'c']), 'duplicate names: a'),
    (lambda m: setattr(m, 'joint_names', ['a', '', 'b', 'c']), 'empty name'),
    (lambda m: setattr(m, 'points', m.points[:2]), 'need at least 3'),
    (lambda m: _set(m.points[2], positions=array('d', [0.0])), r'points\[2\].positions'),
    (lambda m: _set(m.points[4], velocities=array('d')), r'points\[4\].velocities'),
    (lambda m: _set(m.points[1], effort=array('d', [1.0] * 9)), r'points\[1\].effort'),
    (lambda m: _set(m.points[0], time_from_start=duration_msg(-1.0)), 'negative'),
])
def test_malformed_trajectories_name_the_field(mutate, message):
    with pytest.raises(InvalidArgumentError, match=message):
        trajectory_arrays(_bad(mutate))


def test_size_caps():
    msg = gait_to_trajectory(chain_gait(), 8)
    with pytest.raises(InvalidArgumentError, match='at most 4'):
        trajectory_arrays(msg, max_points=4)
    with pytest.raises(InvalidArgumentError, match='at most 2'):
        trajectory_arrays(msg, max_joints=2)


def test_optional_fields_may_be_empty_everywhere():
    msg = gait_to_trajectory(chain_gait(), 8)
    for p in msg.points:
        p.velocities, p.accelerations, p.effort = array('d'), array('d'), array('d')
    arrays = trajectory_arrays(msg)
    assert arrays.velocities is None and arrays.accelerations is None
    assert arrays.efforts is None and arrays.positions.shape == (8, 4)


def test_joint_state_writer_reuses_one_message():
    writer = JointStateWriter(['a', 'b', 'c'])
    buf = writer.msg.position
    msg = writer.write(3 * 10 ** 9 + 7, [1.0, 2.0, 3.0], np.array([0.1, 0.2, 0.3]), [4, 5, 6])
    assert msg is writer.msg and msg.position is buf  # no new arrays per tick
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (3, 7)
    assert list(msg.position) == [1.0, 2.0, 3.0]
    assert list(msg.velocity) == [0.1, 0.2, 0.3]
    assert list(msg.effort) == [4.0, 5.0, 6.0]
    writer.write(0, np.zeros(3), np.zeros(3))
    assert list(msg.position) == [0.0] * 3 and list(msg.name) == ['a', 'b', 'c']
    # The message still serializes (publish path) after in-place writes.
    back = deserialize_message(serialize_message(msg), JointState)
    assert list(back.effort) == [4.0, 5.0, 6.0]
    no_effort = JointStateWriter(['a'], effort=False)
    assert len(no_effort.write(1, [1.0], [0.0], [9.0]).effort) == 0


def test_multi_array_writer():
    writer = MultiArrayWriter(['a', 'b'])
    msg = writer.write(np.array([0.5, -0.5]))
    assert list(msg.data) == [0.5, -0.5]
    assert msg.layout.dim[0].label == 'joints' and msg.layout.dim[0].size == 2


def test_window_message():
    offsets = np.arange(5) * 0.01
    pos = np.arange(10.0).reshape(5, 2)
    msg = window_to_trajectory(['a', 'b'], 5 * 10 ** 9 + 1, offsets, pos, -pos)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (5, 1)
    assert [p.time_from_start.nanosec for p in msg.points] == [k * 10 ** 7 for k in range(5)]
    assert list(msg.points[4].positions) == [8.0, 9.0]
    assert list(msg.points[4].velocities) == [-8.0, -9.0]


def test_duration_rounding():
    d = duration_msg(0.9999999999)
    assert (d.sec, d.nanosec) == (1, 0)
    d = duration_msg(2.5)
    assert (d.sec, d.nanosec) == (2, 500_000_000)


def test_joint_state_positions():
    index = {'a': 0, 'b': 1, 'c': 2}
    msg = JointState(name=['c', 'x', 'a'], position=[3.0, 9.0, 1.0])
    pos, mask = joint_state_positions(msg, index)
    np.testing.assert_array_equal(mask, [True, False, True])
    assert pos[0] == 1.0 and pos[2] == 3.0 and np.isnan(pos[1])
    with pytest.raises(InvalidArgumentError, match='2 entries for 3 names'):
        joint_state_positions(JointState(name=['a', 'b', 'c'], position=[1.0, 2.0]), index)
    with pytest.raises(InvalidArgumentError, match='duplicate'):
        joint_state_positions(JointState(name=['a', 'a'], position=[1.0, 2.0]), index)
