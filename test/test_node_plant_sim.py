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

"""The plant_sim node in-process (own Context, bounded spin loops) and as a subprocess."""

import math
import os
from pathlib import Path
import signal
import time

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rectifier_ros.core.command_stream import CommandStream, MAX_LAG, Pacing
from rectifier_ros.core.errors import InvalidArgumentError
from rectifier_ros.core.model import BilinearRectifier
from rectifier_ros.core.reference import HeldReference
from rectifier_ros.core.servo import JointServo, servo_gains
from rectifier_ros.core.stepper import PlantStepper
from rectifier_ros.models.registry import ModelBundle
from rectifier_ros.nodes.plant_sim import PlantSim
from rectifier_ros.testing.harness import NodeHarness
from rectifier_ros.testing.processes import NodeProcess
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

ROOT = Path(__file__).resolve().parent.parent
ROT = np.array([[0.0, 1.0], [-1.0, 0.0]])
OMEGA = 2 * math.pi
RADIUS = 0.6


def disk_bundle(point_mass=0.01, k=1.0, disk_inertia=0.2):
    """Disk-mass rectifier (3.9) (c = 1, d = 0.5, a = 0.2) with a tether k; B = I."""
    eye = np.eye(2)
    model = BilinearRectifier(J=point_mass * eye, D=1.5 * eye, K=k * eye, B=eye,
                              Lambda=ROT[None], Q0=[[0.2]], Q2=eye[None, None],
                              m=disk_inertia, actuator_names=('force_x', 'force_y'),
                              name='test disk-mass')
    return ModelBundle(bilinear=model, nonlinear=None)


def chain_bundle():
    """Three shape variables, two actuators phi = B^T theta (a 3-link chain's joints)."""
    B = np.array([[1.0, 0.0], [-1.0, 1.0], [0.0, -1.0]])
    lam = np.array([[0.0, 0.4, 0.1], [-0.4, 0.0, 0.4], [-0.1, -0.4, 0.0]])
    model = BilinearRectifier(J=0.01 * np.eye(3), D=np.eye(3), K=np.zeros((3, 3)), B=B,
                              Lambda=lam[None], Q0=[[1.0]], m=0.5,
                              actuator_names=('joint_1', 'joint_2'), name='test chain')
    return ModelBundle(bilinear=model, nonlinear=None)


BUNDLES = {'disk': disk_bundle, 'stiff': lambda: disk_bundle(point_mass=1e-5),
           'chain': chain_bundle}


def loader(name):
    if name not in BUNDLES:
        raise InvalidArgumentError(f'scenario {name!r} cannot be loaded: unknown')
    return BUNDLES[name]()


def circle_speed():
    """(4.10) on the circle of radius r: v = omega r^2 / (r^2 + a/c) (exact for it)."""
    return OMEGA * RADIUS ** 2 / (RADIUS ** 2 + 0.2)


class PlantHarness(NodeHarness):
    """A PlantSim on the test bundles, and a probe recording its outputs."""

    def __init__(self, context, params=None, cli_args=None, probe_ns=None):
        overrides = [Parameter(k, value=v) for k, v in (params or {}).items()]
        node = PlantSim(bundle_loader=loader, context=context,
                        parameter_overrides=overrides, cli_args=cli_args)
        super().__init__(context, [node], probe_name='probe', probe_namespace=probe_ns or '/')
        self.states = self.subscribe('joint_states', JointState, 100)
        self.odoms = self.subscribe('odom', Odometry, 100)
        self.clocks = self.subscribe('/clock', Clock, 100)
        self.diags = self.subscribe('/diagnostics', DiagnosticArray, 10)
        self.commands = self.probe.create_publisher(JointState, 'joint_commands', 10)

    def spin(self, predicate, timeout=10.0):
        return self.spin_until(predicate, timeout)


@pytest.fixture
def harness(ros_context):
    made = []

    def make(**kw):
        h = PlantHarness(ros_context, **kw)
        made.append(h)
        return h
    yield make
    for h in made:
        h.close()


def secs(time_msg):
    return time_msg.sec + 1e-9 * time_msg.nanosec


def t_of(msg):
    return secs(msg.header.stamp)


def diag_values(msg):
    return {kv.key: kv.value for kv in msg.status[0].values}


# -- parameters ------------------------------------------------------------------------
def test_parameters_from_params_file_with_descriptors(harness, tmp_path):
    path = tmp_path / 'plant.yaml'
    path.write_text('/**:\n  ros__parameters:\n    scenario: disk\n    input_mode: shape\n'
                    '    step_size: 0.002\n    publish_rate: 50.0\n    command_timeout: 0.25\n'
                    '    joint_names: [x_axis, y_axis]\n')
    h = harness(cli_args=['--ros-args', '--params-file', str(path)])
    node = h.node
    assert node.get_parameter('scenario').value == 'disk'
    assert node.get_parameter('input_mode').value == 'shape'
    assert node.get_parameter('step_size').value == 0.002
    assert node.get_parameter('publish_rate').value == 50.0
    assert node.get_parameter('joint_names').value == ['x_axis', 'y_axis']
    desc = node.describe_parameter('step_size')
    assert desc.description and desc.floating_point_range[0].to_value == 0.1
    assert 'one of: torque, shape' in node.describe_parameter('input_mode').additional_constraints
    stats = node.statistics()
    assert stats['input_mode'] == 'shape' and stats['shape_prescribed'] is True
    assert h.spin(lambda: h.states, 10.0)
    assert list(h.states[-1].name) == ['x_axis', 'y_axis']


def test_rejects_bad_values_and_keeps_old_ones(harness):
    h = harness(params={'scenario': 'disk'})
    node = h.node
    cases = [
        ('step_size', 0.05, 'publish interval'),          # > 1 / publish_rate
        ('dynamics', 'nonlinear', 'no nonlinear plant'),
        ('input_mode', 'position', 'input_mode must be one of'),
        ('joint_names', ['only_one'], 'joint_names has 1 entries'),
        ('joint_names', ['a', 'a'], 'unique'),
        ('scenario', 'stiff', 'read-only'),               # one model, fixed at start-up
        ('publish_rate', 0.0, 'out of range'),            # rclpy range check
    ]
    for name, value, reason in cases:
        old = node.get_parameter(name).value
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful, name
        assert reason in result.reason, (name, result.reason)
        assert node.get_parameter(name).value == old
    assert node.statistics()['scenario'] == 'disk'
    # A valid change is applied, the rest stays.
    assert node.set_parameters([Parameter('publish_rate', value=200.0)])[0].successful
    assert node.statistics()['step_size'] == 0.001
    # Cross-parameter set applied atomically: both or none.
    result = node.set_parameters_atomically([Parameter('publish_rate', value=20.0),
                                             Parameter('step_size', value=0.008)])
    assert result.successful
    assert node.statistics()['step_size'] == 0.008


def test_invalid_startup_configuration_raises_with_reason(ros_context):
    with pytest.raises(InvalidArgumentError, match='stability limit'):
        PlantSim(bundle_loader=loader, context=ros_context,
                 parameter_overrides=[Parameter('scenario', value='stiff')])
    with pytest.raises(InvalidArgumentError, match='cannot be loaded'):
        PlantSim(bundle_loader=loader, context=ros_context,
                 parameter_overrides=[Parameter('scenario', value='missing')])


# -- integration and publication --------------------------------------------------------
def _stream_gait(h, mode, until, lead=0.0):
    """
    Answer every joint_states message with the circular gait's command for its stamp.

    Shape mode sends phi = theta(t) and its velocity; torque mode sends u(t) at
    ``t + lead`` (the command is applied from its reception until the next one).
    """
    model = disk_bundle().bilinear
    nu = circle_speed()
    theta_hat = np.array([RADIUS, -1j * RADIUS])
    u_hat = model.impedance(OMEGA, nu) @ theta_hat

    def answer(msg):
        t = t_of(msg) + lead
        rot = np.exp(1j * OMEGA * t)
        cmd = JointState(name=['force_x', 'force_y'])
        cmd.header.stamp = msg.header.stamp
        if mode == 'shape':
            cmd.position = (theta_hat * rot).real.tolist()
            cmd.velocity = (1j * OMEGA * theta_hat * rot).real.tolist()
        else:
            cmd.effort = (u_hat * rot).real.tolist()
        h.commands.publish(cmd)
    h.probe.create_subscription(JointState, 'joint_states', answer, 100)
    assert h.spin(lambda: h.odoms and t_of(h.odoms[-1]) >= until, 60.0)


def _average_speed(odoms, t0, t1):
    """Average odom x velocity from the position difference over [t0, t1]."""
    ts = np.array([t_of(m) for m in odoms])
    xs = np.array([m.pose.pose.position.x for m in odoms])
    i0, i1 = np.argmin(abs(ts - t0)), np.argmin(abs(ts - t1))
    return (xs[i1] - xs[i0]) / (ts[i1] - ts[i0])


def test_shape_mode_streams_gait_to_predicted_speed(harness):
    # Exact shape mode (B = I): the plant follows the streamed circle; odom x is the disk
    # angle, its rate the (4.10) speed, exact on a circle.  In this single-executor loop a
    # command reaches the plant two publish intervals (20 ms) after its stamp; it is
    # extrapolated to second order over omega tau ~ 0.13-0.19 rad and blended in, which
    # leaves ~1e-3 position error and a speed bias of ~0.5 %: tolerance 1.5 %.
    # Transient time constant J / (a + c r^2) = 0.36 s: average over t in [3, 5] s.
    h = harness(params={'scenario': 'disk', 'input_mode': 'shape', 'real_time_factor': 0.0,
                        'publish_clock': True})
    _stream_gait(h, 'shape', until=5.02)
    assert _average_speed(h.odoms, 3.0, 5.0) == pytest.approx(circle_speed(), rel=1.5e-2)
    last = h.states[-1]
    assert np.hypot(*last.position) == pytest.approx(RADIUS, rel=1e-2)
    assert len(last.effort) == 0              # prescribed shape: no input is modelled
    odom = h.odoms[-1]
    assert odom.header.frame_id == 'odom' and odom.child_frame_id == 'base_link'
    assert odom.pose.pose.orientation.w == 1.0
    assert odom.twist.twist.linear.x == pytest.approx(circle_speed(), rel=1e-2)


def test_torque_mode_integrates_commanded_efforts(harness):
    # Torque mode: efforts u(t) of the planned circle, held for 10 ms each (sent for the
    # middle of the interval they are applied over).  The tethered disk (k = 1, J = 0.01,
    # see test_simulate) converges to the planned orbit; the zero-order hold and the
    # delivery jitter of the commands perturb it by ~1 %: tolerance 3 % on the speed.
    h = harness(params={'scenario': 'disk', 'real_time_factor': 0.0, 'publish_clock': True,
                        'command_timeout': 0.1})
    _stream_gait(h, 'torque', until=6.02, lead=0.005)
    assert _average_speed(h.odoms, 4.0, 6.0) == pytest.approx(circle_speed(), rel=3e-2)
    last = h.states[-1]
    assert len(last.effort) == 2 and np.all(np.isfinite(last.effort))
    assert np.hypot(*last.position) == pytest.approx(RADIUS, rel=5e-2)
    stats = h.node.statistics()
    assert stats['commands_accepted'] > 400 and stats['dropped_unknown_joint'] == 0


def test_joint_states_and_clock_stamps_follow_integrator(harness):
    # With publish_clock, /clock and the stamps are the integrator time: multiples of the
    # publish interval (10 ms), strictly increasing, identical on both topics.
    h = harness(params={'scenario': 'disk', 'real_time_factor': 0.0, 'publish_clock': True})
    assert h.spin(lambda: len(h.clocks) >= 50 and len(h.states) >= 50, 20.0)
    clocks = np.array([secs(c.clock) for c in h.clocks[:50]])
    stamps = np.array([t_of(m) for m in h.states[:50]])
    assert np.all(np.diff(clocks) > 0)
    np.testing.assert_allclose(clocks / 0.01, np.round(clocks / 0.01), atol=1e-6)
    np.testing.assert_allclose(stamps, clocks, atol=1e-9)
    assert clocks[0] > 0                     # zero time means "uninitialised"


def test_clock_runs_faster_than_wall_time_with_rtf_0(harness):
    # RTF 0 = as fast as possible.  A 5 ms step on the 2-DOF disk costs ~0.2 ms, so the
    # capacity is well above real time even on a loaded machine; the bound is > 1x.
    h = harness(params={'scenario': 'disk', 'real_time_factor': 0.0, 'publish_clock': True,
                        'step_size': 0.005, 'publish_rate': 20.0})
    assert h.spin(lambda: h.clocks, 10.0)
    wall0, sim0 = time.monotonic(), secs(h.clocks[-1].clock)
    h.spin(lambda: False, 1.5)
    wall1, sim1 = time.monotonic(), secs(h.clocks[-1].clock)
    assert (sim1 - sim0) > (wall1 - wall0)
    stats = h.node.statistics()
    assert stats['real_time_factor_capacity'] > 1.0


# -- malformed input --------------------------------------------------------------------
def test_malformed_commands_are_dropped_and_counted(harness):
    h = harness(params={'scenario': 'disk', 'real_time_factor': 0.0})
    node = h.node
    good = ['force_x', 'force_y']
    bad = [
        ('wrong_joint_count', JointState(name=['force_x'], effort=[1.0])),
        ('bad_length', JointState(name=good, effort=[1.0, 2.0, 3.0])),
        ('non_finite', JointState(name=good, effort=[1.0, float('nan')])),
        ('non_finite', JointState(name=good, effort=[float('inf'), 0.0])),
        ('unknown_joint', JointState(name=['force_x', 'elbow'], effort=[1.0, 2.0])),
        ('duplicate_joint', JointState(name=['force_x', 'force_x'], effort=[1.0, 2.0])),
        ('no_names', JointState()),
        ('missing_field', JointState(name=good, position=[0.1, 0.2])),
    ]
    expected = {}
    for reason, msg in bad:
        expected[reason] = expected.get(reason, 0) + 1
        h.commands.publish(msg)
    assert h.spin(lambda: node.statistics()['commands_received'] >= len(bad), 10.0)
    stats = node.statistics()
    for reason, count in expected.items():
        assert stats[f'dropped_{reason}'] == count, reason
    assert stats['commands_accepted'] == 0
    # 10^6-entry arrays: handed to the callback directly (an 8 MB sample exceeds the
    # shared-memory segment of the DDS transport the tests are confined to).
    huge = JointState(name=good, effort=np.zeros(10 ** 6).tolist())
    node._on_command(huge)
    many = JointState(name=[f'j{i}' for i in range(10 ** 6)])
    node._on_command(many)
    stats = node.statistics()
    assert stats['dropped_bad_length'] == expected['bad_length'] + 1
    assert stats['dropped_wrong_joint_count'] == expected['wrong_joint_count'] + 1
    # Still running, nothing non-finite integrated, a good command (names reordered) works.
    h.commands.publish(JointState(name=['force_y', 'force_x'], effort=[0.0, 1.5]))
    assert h.spin(lambda: node.statistics()['commands_accepted'] == 1, 10.0)
    n0 = len(h.states)
    assert h.spin(lambda: len(h.states) > n0 + 5 and h.states[-1].effort[0] == 1.5, 10.0)
    assert list(h.states[-1].effort) == [1.5, 0.0]
    assert all(np.all(np.isfinite(m.position)) for m in h.states)
    # The counters are on /diagnostics (1 Hz) with WARN level.
    assert h.spin(lambda: h.diags, 5.0)
    values = diag_values(h.diags[-1])
    assert int(values['dropped_non_finite']) == 2
    assert h.diags[-1].status[0].level == b'\x01'


# -- timeout, reset -----------------------------------------------------------------------
def test_command_timeout_zeroes_the_input(harness):
    h = harness(params={'scenario': 'disk', 'real_time_factor': 0.0, 'publish_clock': True,
                        'command_timeout': 0.2})
    assert h.spin(lambda: h.states, 10.0)
    h.commands.publish(JointState(name=['force_x', 'force_y'], effort=[1.0, -0.5]))
    assert h.spin(lambda: any(m.effort[0] == 1.0 for m in h.states), 10.0)
    t_on = min(t_of(m) for m in h.states if m.effort[0] == 1.0)
    assert h.spin(lambda: t_of(h.states[-1]) > t_on + 0.5, 20.0)
    on = [m for m in h.states if t_on <= t_of(m) < t_on + 0.19]
    off = [m for m in h.states if t_of(m) > t_on + 0.22]
    assert on and all(list(m.effort) == [1.0, -0.5] for m in on)
    assert off and all(list(m.effort) == [0.0, 0.0] for m in off)
    assert h.node.statistics()['commands_timeouts'] == 1


def test_reset_service_returns_to_nominal_posture_at_t0(harness):
    h = harness(params={'scenario': 'disk', 'real_time_factor': 0.0, 'publish_clock': True,
                        'command_timeout': 10.0})
    h.commands.publish(JointState(name=['force_x', 'force_y'], effort=[1.0, 0.0]))
    assert h.spin(lambda: h.states and h.states[-1].position[0] > 0.1, 20.0)
    client = h.probe.create_client(Trigger, '/plant_sim/reset')
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    assert h.spin(future.done, 10.0)
    response = future.result()
    assert response.success and '"t": 0.0' in response.message
    stats = h.node.statistics()
    assert stats['commands_resets'] == 1 and stats['command_active'] is False
    # The reset publishes the state at t = 0: nominal posture (rho = 0) at rest.
    assert h.spin(lambda: any(t_of(m) == 0.0 for m in h.states), 5.0)
    zero = [m for m in h.states if t_of(m) == 0.0][-1]
    assert list(zero.position) == [0.0, 0.0] and list(zero.velocity) == [0.0, 0.0]
    # Afterwards it integrates from rest with zero input (the command was cleared).
    assert h.spin(lambda: t_of(h.states[-1]) > 0.2 and t_of(h.states[-1]) < 5.0, 10.0)
    assert list(h.states[-1].position) == [0.0, 0.0]


# -- the joint servo (n > l) ---------------------------------------------------------------
def test_shape_mode_with_fewer_actuators_uses_joint_servo(harness):
    # 3 shape variables, 2 joints: phi does not fix theta, so the servo tracks phi with
    # poles at -200 and -(200 + D/J) 1/s.  The reference blends in over engage_time =
    # 0.5 s; 0.5 s later the error is < 1e-6 rad.
    h = harness(params={'scenario': 'chain', 'input_mode': 'shape', 'real_time_factor': 0.0,
                        'publish_clock': True, 'command_timeout': 5.0})
    stats = h.node.statistics()
    assert stats['shape_prescribed'] is False
    h.commands.publish(JointState(name=['joint_2', 'joint_1'], position=[-0.1, 0.2]))
    assert h.spin(lambda: h.node.statistics()['commands_accepted'] == 1, 10.0)
    t_on = h.node.statistics()['time']
    assert h.spin(lambda: h.states and t_of(h.states[-1]) > t_on + 1.0, 20.0)
    last = h.states[-1]
    np.testing.assert_allclose(last.position, [0.2, -0.1], atol=1e-6)
    np.testing.assert_allclose(last.velocity, 0.0, atol=1e-5)
    assert len(last.effort) == 2


class RealTimeDriver:
    """
    Drive a real-time PlantSim (``publish_clock`` false) without spinning, on a fake clock.

    The node's clocks (steady seconds and node-clock nanoseconds) read ``self.wall``; the
    integrator is stepped one publish interval per :meth:`tick` (and the wall clock follows
    it), commands are handed to the subscription callback stamped with the time their
    values hold.  Nothing depends on the machine's speed.
    """

    BASE_NS = 1_700_000_000 * 1_000_000_000

    def __init__(self, node, names, omega=20.0, amplitude=(0.3, -0.25)):
        self.node, self.names, self.wall = node, names, 0.0
        self.omega, self.amp = omega, np.asarray(amplitude)
        node._clock_now = lambda: (self.wall, self.BASE_NS + int(round(self.wall * 1e9)))
        node._anchor(wall=0.0)

    def stream(self, t):
        """Return the position and velocity the stream commands for time ``t``."""
        rot = np.exp(1j * (self.omega * t + np.array([0.0, 1.2])))
        return (self.amp * rot).real, (1j * self.omega * self.amp * rot).real

    def command(self, t, delay=0.002):
        """Deliver the stream's command for time ``t``, ``delay`` s after it was sent."""
        p, v = self.stream(t)
        self.wall = max(self.wall, t + delay)
        ns = self.BASE_NS + int(round(t * 1e9))
        msg = JointState(name=self.names, position=p.tolist(), velocity=v.tolist())
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        self.node._on_command(msg)

    def follow(self, t, count, spacing=0.01):
        """Deliver ``count`` commands from ``t`` on, one per tick; return the next time."""
        for _ in range(count):
            self.command(t)
            t += spacing
            self.tick()
        return t

    def tick(self):
        """Step one publish interval; return the joint positions phi = B^T theta."""
        node = self.node
        node._advance(node._cfg.steps_per_publish)
        self.wall = max(self.wall, node._stepper.t)
        return node._cfg.plant.B.T @ node._stepper.theta


def realtime_chain(context):
    """Return a real-time shape-mode PlantSim of the chain (timeout and engage: 0.5 s)."""
    return PlantSim(bundle_loader=loader, context=context, parameter_overrides=[
        Parameter('scenario', value='chain'), Parameter('input_mode', value='shape'),
        Parameter('real_time_factor', value=1.0), Parameter('command_timeout', value=0.5),
        Parameter('engage_time', value=0.5)])


def test_node_follows_the_core_command_stream_exactly(ros_context):
    """
    The node's shape-mode path is the core's: CommandStream + servo + stepper, step for step.

    The same commands (a stream, a pause past the timeout, a resumed burst, a stall past
    MAX_LAG) go to a real-time PlantSim on a fake clock and to the core objects built from
    its parameters; the joint positions agree to rounding and the counters match.
    """
    node = realtime_chain(ros_context)
    try:
        drive = RealTimeDriver(node, ['joint_1', 'joint_2'])
        cfg = node._cfg
        pacing = Pacing(1.0)
        pacing.anchor(0.0, 0.0)
        rest = cfg.plant.B.T @ cfg.plant.eta
        kp, kd = servo_gains(cfg.plant.model.J, cfg.plant.B, cfg.plant.model.D, 200.0, 1.0)
        servo = JointServo(cfg.plant.B, kp, kd, cfg.plant.n, HeldReference(rest))
        stepper = PlantStepper(cfg.plant, cfg.dt, 'torque')
        stream = CommandStream(rest, cfg.dt, 0.01, 0.5, 0.5, time_base='paced', pacing=pacing,
                               clock=node._clock_now, feedforward=True)

        def command(t, delay=0.002):
            drive.command(t, delay)
            p, v = drive.stream(t)
            servo.reference = stream.command(stepper.t, drive.BASE_NS + int(round(t * 1e9)),
                                             position=p, velocity=v)

        def tick():
            steps = 10
            while steps > 0:
                k = stream.steps_before_timeout(stepper.t, steps)
                if k == 0:
                    stream.expire(stepper.t)
                    servo.reference = stream.reference
                    continue
                stepper.step(control=servo, n=k)
                steps -= k
            phi = drive.tick()
            np.testing.assert_allclose(phi, cfg.plant.B.T @ stepper.theta, atol=1e-12)

        t = 0.0
        for _ in range(100):
            command(t)
            t += 0.01
            tick()
        for _ in range(80):                     # past the 0.5 s timeout
            tick()
        t = node._stepper.t
        for _ in range(3):                      # a burst before the next tick
            command(t)
            t += 0.01
        for _ in range(50):
            tick()
            command(t)
            t += 0.01
        drive.wall += 0.35                      # a stall past MAX_LAG
        while t < drive.wall:
            command(t, delay=0.0)
            t += 0.01
        for _ in range(50):
            tick()
            command(t)
            t += 0.01
        stats = node.statistics()
        assert stats['commands_timeouts'] == 1
        assert stats['commands_overruns'] == pacing.overruns == 1
    finally:
        node.destroy_node()


def test_a_tick_behind_takes_the_queued_commands_in_before_the_catch_up(ros_context):
    """
    After a deschedule the plant takes the queued commands in first, then catches up.

    The process stands still for 150 ms while the stream (20 rad/s, 100 Hz) goes on.  The
    first tick after it steps nothing (the commands sent meanwhile wait in the
    executor), then the commands come in, all valid ahead of the integrator: the
    reference passes through each of them at its own time (to rounding, 1e-12), and the
    next tick catches up to the pacing's due time.  Caught up first, on the shape held
    after the last command's extrapolation, the integrator would have run past the stream.
    """
    node = realtime_chain(ros_context)
    try:
        drive = RealTimeDriver(node, ['joint_1', 'joint_2'])
        interval = node._cfg.steps_per_publish * node._cfg.dt
        t = drive.follow(0.0, 50)
        t0 = node._stepper.t
        drive.wall += 0.15
        node._tick()
        assert node._stepper.t == t0
        queued = []
        while t <= drive.wall - 0.002:
            node._on_command(drive_message(drive, t))
            queued.append(t)
            t += 0.01
        pacing = node._pacing
        ref = node._commands.reference
        ahead = [t_k for t_k in queued
                 if pacing.t + (t_k - pacing.wall) * pacing.rtf > node._stepper.t + 0.01]
        assert len(ahead) >= 12, (len(ahead), len(queued))
        for t_k in ahead:
            t_c = pacing.t + (t_k - pacing.wall) * pacing.rtf
            np.testing.assert_allclose(ref.position(t_c), drive.stream(t_k)[0], atol=1e-12)
        node._tick()
        assert node._stepper.t == pytest.approx(pacing.due(drive.wall), abs=interval)
    finally:
        node.destroy_node()


def drive_message(drive, t):
    """Return the stream's command for time ``t`` (stamped then) as a JointState."""
    p, v = drive.stream(t)
    ns = drive.BASE_NS + int(round(t * 1e9))
    msg = JointState(name=drive.names, position=p.tolist(), velocity=v.tolist())
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    return msg


# -- names ---------------------------------------------------------------------------------
def test_namespace_and_remapping(harness):
    h = harness(params={'scenario': 'disk', 'real_time_factor': 0.0},
                cli_args=['--ros-args', '-r', '__ns:=/robot1', '-r', 'joint_commands:=cmd'],
                probe_ns='/robot1')
    node = h.node
    assert node.get_fully_qualified_name() == '/robot1/plant_sim'
    pubs = {name for name, _ in node.get_publisher_names_and_types_by_node(
        'plant_sim', '/robot1')}
    assert {'/robot1/joint_states', '/robot1/odom'} <= pubs
    subs = {name for name, _ in node.get_subscriber_names_and_types_by_node(
        'plant_sim', '/robot1')}
    assert '/robot1/cmd' in subs
    services = {name for name, _ in node.get_service_names_and_types_by_node(
        'plant_sim', '/robot1')}
    assert '/robot1/plant_sim/reset' in services
    assert h.spin(lambda: h.states, 10.0)          # the probe listens in /robot1
    cmd = h.probe.create_publisher(JointState, 'cmd', 10)
    cmd.publish(JointState(name=['force_x', 'force_y'], effort=[0.5, 0.5]))
    assert h.spin(lambda: node.statistics()['commands_accepted'] == 1, 10.0)


# -- as a process ---------------------------------------------------------------------------
def _start(args, ns):
    return NodeProcess('plant_sim', {'scenario': 'smr'}, ns, root=ROOT, ros_args=args)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_process_exits_cleanly_on_signal(ros_context, spin_until, sig):
    ns = f'/proc{os.getpid()}_{int(sig)}'
    proc = _start([], ns)
    probe = Node('probe', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    states = []
    probe.create_subscription(JointState, f'{ns}/joint_states', states.append, 10)
    try:
        assert spin_until(executor, lambda: states or not proc.alive, 30.0)
        assert proc.alive, proc.text()
        rc = proc.stop(sig, timeout=20)
    finally:
        proc.close()
        executor.shutdown()
        probe.destroy_node()
    assert not proc.timed_out, proc.text()
    assert rc == 0, proc.stderr()
    assert 'Traceback' not in proc.text()


def test_process_reports_bad_configuration_without_traceback():
    proc = _start(['-p', 'dynamics:=chaotic'], f'/bad{os.getpid()}')
    try:
        rc = proc.wait(timeout=30)
    finally:
        proc.close()
    err = proc.stderr()
    assert rc == 2
    assert 'error: dynamics must be one of bilinear, nonlinear' in err
    assert 'Traceback' not in err


def test_shipped_leech_scenario_nonlinear_with_servo(ros_context, spin_until):
    # The real loader: config/leech.yaml (18 links, 17 joints) through load_scenario.
    # The nonlinear plant is accepted, shape mode needs the servo (n = 18 > l = 17), and
    # 17 joint states are published from the nominal (straight) posture at rest.
    node = PlantSim(context=ros_context, parameter_overrides=[
        Parameter('scenario', value='leech'), Parameter('dynamics', value='nonlinear'),
        Parameter('input_mode', value='shape'), Parameter('real_time_factor', value=0.0)])
    probe = Node('probe', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    executor.add_node(probe)
    states = []
    probe.create_subscription(JointState, 'joint_states', states.append, 10)
    try:
        stats = node.statistics()
        assert stats['dynamics'] == 'nonlinear' and stats['shape_prescribed'] is False
        assert spin_until(executor, lambda: len(states) >= 3, 20.0)
        assert len(states[-1].name) == 17 and len(states[-1].effort) == 17
        np.testing.assert_allclose(states[-1].position, 0.0, atol=1e-9)
    finally:
        executor.shutdown()
        node.destroy_node()
        probe.destroy_node()


def test_states_published_late_carry_the_time_they_describe(ros_context):
    """
    In real time a state is stamped with the node time the pacing maps it to.

    A plant process descheduled for 0.1 s catches up in a burst of publishes;
    stamped at sending, that burst would bunch ~0.1 s of motion at one time and
    every speed measured across it would come out short.
    """
    node = realtime_chain(ros_context)
    try:
        drive = RealTimeDriver(node, ['joint_1', 'joint_2'])
        node._advance(200)                           # integrator at 0.2 s
        for wall in (0.2, 0.3, 0.2 + MAX_LAG - 1e-3):
            drive.wall = wall                        # on time, then 0.1 s / ~MAX_LAG behind
            ns = node._stamp().sec * 1_000_000_000 + node._stamp().nanosec
            assert (ns - drive.BASE_NS) * 1e-9 == pytest.approx(0.2, abs=1e-9), wall
        drive.wall = 0.19                            # never stamped ahead of the clock
        ns = node._stamp().sec * 1_000_000_000 + node._stamp().nanosec
        assert (ns - drive.BASE_NS) * 1e-9 == pytest.approx(0.19, abs=1e-9)
    finally:
        node.destroy_node()
