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
The oscillator's ``joint_trajectory`` windows as joint_trajectory_controller (Jazzy) takes them.

``accept`` restates the acceptance rules of the controller's topic interface (its
documentation and ``validate_trajectory_msg``): the message names every controller joint
(``allow_partial_joints_goal: false``) and only those, has points, the last point's
velocities are zero unless ``allow_nonzero_velocity_at_trajectory_end: true``, a non-zero
``header.stamp`` plus the last ``time_from_start`` is not before the controller's clock on
arrival, ``time_from_start`` strictly increases, ``positions`` has one entry per joint and
``velocities`` / ``accelerations`` one or none, ``effort`` is empty without an effort
command interface.  ``spline`` is the controller's interpolation between points: cubic
Hermite on positions + velocities, quintic with accelerations too, linear on positions only,
and the last point held after the end.  A new message replaces the running one when it
arrives; the command then jumps by the difference of the two splines at that instant, which
is what the continuity checks bound.

The windows come from the real oscillator node on simulated time (ticks of 10 ms) driven
by the leech's power gait from the solver, and, without ROS, from the CPG and
``window_to_trajectory`` at 1 kHz where the points' spacing and the windows' start times
are not commensurate.
"""

import math
import time

import numpy as np
import pytest
from scipy.interpolate import BPoly, CubicHermiteSpline

NS = 1_000_000_000
TICK = 10_000_000
WINDOW = 1.0


def stamp_ns(msg_time):
    return msg_time.sec * NS + msg_time.nanosec


def duration_s(d):
    return d.sec + d.nanosec * 1e-9


def accept(msg, joints, now_ns, allow_nonzero_velocity_at_trajectory_end=False,
           effort_interface=False):
    """Reasons the controller would reject ``msg`` on arrival at ``now_ns`` ([] = accepted)."""
    reasons = []
    names = list(msg.joint_names)
    if len(names) != len(joints):
        reasons.append('joint count differs from the controller joints')
    if not names:
        reasons.append('no joint names')
    if not msg.points:
        return reasons + ['no points']
    unknown = [nm for nm in names if nm not in joints]
    if unknown:
        reasons.append(f'unknown joints {unknown}')
    last = msg.points[-1]
    if not allow_nonzero_velocity_at_trajectory_end and any(
            abs(v) > np.finfo(np.float32).eps for v in last.velocities):
        reasons.append('non-zero velocity at the last point')
    start = stamp_ns(msg.header.stamp)
    if start != 0 and start + round(duration_s(last.time_from_start) * NS) < now_ns:
        reasons.append('ends in the past')
    previous = None
    for k, point in enumerate(msg.points):
        t = duration_s(point.time_from_start)
        if previous is not None and t <= previous:
            reasons.append(f'time_from_start not strictly increasing at point {k}')
        previous = t
        if len(point.positions) != len(names):
            reasons.append(f'positions size at point {k}')
        for field in ('velocities', 'accelerations'):
            size = len(getattr(point, field))
            if size not in (0, len(names)):
                reasons.append(f'{field} size at point {k}')
        if point.effort and not effort_interface:
            reasons.append(f'effort at point {k} without an effort command interface')
    return reasons


class Spline:
    """The controller's interpolation of one message, in absolute time (s)."""

    def __init__(self, msg):
        self.t0 = stamp_ns(msg.header.stamp) / NS
        t = np.array([duration_s(p.time_from_start) for p in msg.points]) + self.t0
        pos = np.array([p.positions for p in msg.points])
        vel = np.array([p.velocities for p in msg.points])
        acc = np.array([p.accelerations for p in msg.points])
        self.t, self.last = t, pos[-1]
        if acc.size:
            self.kind = 'quintic'
            self.p = BPoly.from_derivatives(t, np.stack([pos, vel, acc], axis=1))
        elif vel.size:
            self.kind = 'cubic'
            self.p = CubicHermiteSpline(t, pos, vel)
        else:
            self.kind = 'linear'
            self.p = BPoly.from_derivatives(t, pos[:, None, :])
        self.v = self.p.derivative()

    def __call__(self, t):
        """(position, velocity) commanded at time t (inside the window)."""
        assert self.t[0] <= t <= self.t[-1], (t, self.t[0], self.t[-1])
        return self.p(t), self.v(t)


def hermite_bounds(amplitudes, omega, h):
    """
    Largest cubic-Hermite error of a sinusoid sampled every h: position and velocity.

    For f with |f''''| <= M on a segment of length h: |f - p| <= M h^4 / 384 and
    |f' - p'| <= sqrt(3) M h^3 / 216 (the Hermite remainder f''''(xi)/24 (t-a)^2 (t-b)^2
    and its derivative); a joint at amplitude a and frequency omega has M = a omega^4.
    """
    m = np.max(amplitudes) * omega ** 4
    return m * h ** 4 / 384.0, math.sqrt(3.0) * m * h ** 3 / 216.0


# -- the oscillator node on simulated time ---------------------------------------------------


@pytest.fixture(scope='module')
def leech_power():
    from rectifier_ros.scenarios import load_scenario
    result = load_scenario('leech').plan(objective='power')
    assert result.status == 'ok'
    return result.gait


def run_oscillator(ctx, gaits, seconds_each, rate_hz=100.0):
    """Drive a CpgOscillator on /clock; return the windows with their arrival times (ns)."""
    import rclpy
    from rclpy.parameter import Parameter
    from rectifier_ros.nodes.cpg_oscillator import CpgOscillator
    from rectifier_ros.nodes.messages import gait_to_trajectory, time_msg
    from rectifier_ros.nodes.ros_util import CLOCK_QOS, LATCHED_QOS
    from rosgraph_msgs.msg import Clock
    from rclpy.executors import SingleThreadedExecutor
    from trajectory_msgs.msg import JointTrajectory

    executor = SingleThreadedExecutor(context=ctx)
    aux = rclpy.create_node('jtc_probe', context=ctx)
    gait_pub = aux.create_publisher(JointTrajectory, 'gait', LATCHED_QOS)
    clock_pub = aux.create_publisher(Clock, '/clock', CLOCK_QOS)
    windows = []
    now = [NS]
    aux.create_subscription(JointTrajectory, 'joint_trajectory',
                            lambda m: windows.append((m, now[0])), 50)
    executor.add_node(aux)
    osc = CpgOscillator(context=ctx, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('rate_hz', value=rate_hz),
        Parameter('window_duration', value=WINDOW), Parameter('transition_time', value=0.5),
        Parameter('output', value='joint_state,joint_trajectory'),
        Parameter('clock_timeout', value=60.0)])  # a slow machine must not trip the watchdog
    executor.add_node(osc)

    def spin_until(pred, timeout=5.0):
        deadline = time.monotonic() + timeout
        while not pred():
            assert time.monotonic() < deadline, 'timed out'
            executor.spin_once(timeout_sec=0.005)

    try:
        clock_pub.publish(Clock(clock=time_msg(now[0])))
        spin_until(lambda: osc.get_clock().now().nanoseconds >= now[0])
        for gait in gaits:
            before = osc.counters['gaits_accepted']
            gait_pub.publish(gait_to_trajectory(gait, 64))
            spin_until(lambda: osc.counters['gaits_accepted'] > before)
            for _ in range(int(round(seconds_each * NS / TICK))):
                now[0] += TICK
                ticks = osc.counters['ticks']
                clock_pub.publish(Clock(clock=time_msg(now[0])))
                spin_until(lambda: osc.counters['ticks'] > ticks)
                expected = osc.counters['windows']
                spin_until(lambda: len(windows) >= expected)
        return windows
    finally:
        executor.shutdown()
        osc.destroy_node()
        aux.destroy_node()


@pytest.fixture(scope='module')
def steady_windows(leech_power):
    import rclpy
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    try:
        windows = run_oscillator(ctx, [leech_power], 3.0)
    finally:
        rclpy.try_shutdown(context=ctx)
    return windows


def test_every_window_passes_the_controller_with_nonzero_end_velocity_allowed(
        steady_windows, leech_power):
    joints = list(leech_power.joint_names)
    assert len(joints) == 17
    assert len(steady_windows) >= 5  # one every window_duration / 2 over 3 s
    for msg, arrival in steady_windows:
        assert list(msg.joint_names) == joints
        assert accept(msg, joints, arrival, True) == []
        # The end lies at least half a window beyond arrival: a late delivery of up to
        # window_duration / 2 is still accepted and the next window comes before the end.
        end = stamp_ns(msg.header.stamp) + round(duration_s(msg.points[-1].time_from_start)
                                                 * NS)
        assert end - arrival >= WINDOW / 2 * NS
        assert accept(msg, joints, arrival + WINDOW / 2 * NS, True) == []


def test_the_default_controller_rejects_every_window(steady_windows, leech_power):
    # allow_nonzero_velocity_at_trajectory_end defaults to false: the running velocity at the
    # window's end (the leech's power gait moves every joint) makes it refuse each window.
    joints = list(leech_power.joint_names)
    for msg, arrival in steady_windows:
        assert accept(msg, joints, arrival) == ['non-zero velocity at the last point']
    speeds = np.abs([m.points[-1].velocities for m, _ in steady_windows])
    assert speeds.max() > 1.0


@pytest.mark.parametrize('latency', [0.0, 0.02, 0.3])
def test_consecutive_windows_join_without_a_step_at_the_switch(steady_windows, leech_power,
                                                               latency):
    # The controller follows window k until window k+1 arrives (latency after its stamp),
    # then window k+1: both are cubic Hermite splines through samples of the same CPG
    # trajectory, so they differ at the switch by at most twice the Hermite error.
    amps = np.abs(leech_power.phi_hat)
    h = duration_s(steady_windows[0][0].points[1].time_from_start)
    pos_tol, vel_tol = hermite_bounds(amps, leech_power.omega, h)
    worst = np.zeros(2)
    for (old, _), (new, _) in zip(steady_windows, steady_windows[1:]):
        a, b = Spline(old), Spline(new)
        assert a.kind == b.kind == 'cubic'
        t_switch = b.t0 + latency
        (pa, va), (pb, vb) = a(t_switch), b(t_switch)
        worst = np.maximum(worst, [np.abs(pa - pb).max(), np.abs(va - vb).max()])
    assert worst[0] <= 2 * pos_tol + 1e-12, (worst, pos_tol)
    assert worst[1] <= 2 * vel_tol + 1e-9, (worst, vel_tol)


# -- the builders without ROS: incommensurate spacing -----------------------------------------


def builder_windows(gait, rate_hz, duration, seconds, max_points=500):
    """Windows as the oscillator schedules them: every duration / 2, up to max_points."""
    from rectifier_ros.core.cpg import CPG, GaitTarget
    from rectifier_ros.nodes.messages import window_to_trajectory
    cpg = CPG(gait.phi_hat.size, transition_time=0.5)
    cpg.set_gait(GaitTarget.from_gait(gait))
    cpg.start()
    cpg.step(2.0)  # settled: the fade-in is over
    dt = 1.0 / rate_hz
    spacing = max(dt, duration / max_points)
    offsets = np.arange(int(math.floor(duration / spacing + 1e-9)) + 1) * spacing
    out, next_ns = [], None
    for k in range(int(round(seconds * rate_hz))):
        cpg.step(dt)
        now_ns = NS + round((k + 1) * dt * NS)
        if next_ns is None or now_ns >= next_ns:
            win = cpg.preview(offsets)
            out.append(window_to_trajectory(gait.joint_names, now_ns, offsets, win.position,
                                            win.velocity))
            next_ns = now_ns + int(duration * NS / 2)
    return out


def test_windows_at_1khz_with_incommensurate_knots_join_within_the_hermite_error(
        leech_power):
    duration = 0.9013  # spacing 1.8 ms: window starts fall between the previous knots
    windows = builder_windows(leech_power, 1000.0, duration, 3.0)
    joints = list(leech_power.joint_names)
    h = duration / 500
    pos_tol, vel_tol = hermite_bounds(np.abs(leech_power.phi_hat), leech_power.omega, h)
    worst = np.zeros(2)
    for old, new in zip(windows, windows[1:]):
        assert accept(new, joints, stamp_ns(new.header.stamp), True) == []
        a, b = Spline(old), Spline(new)
        knots_a = (a.t - b.t0) / h
        assert np.min(np.abs(knots_a - np.round(knots_a))) > 0.01  # not on a shared grid
        for t in np.linspace(b.t0, a.t[-1], 7):
            (pa, va), (pb, vb) = a(t), b(t)
            worst = np.maximum(worst, [np.abs(pa - pb).max(), np.abs(va - vb).max()])
    assert worst[0] <= 2 * pos_tol and worst[1] <= 2 * vel_tol, (worst, pos_tol, vel_tol)
    # and the bound is not vacuous: the splines do differ, at a fraction of it
    assert worst[0] > 0.01 * pos_tol


@pytest.mark.xfail(strict=True, reason=(
    'the oscillator applies a new gait to the CPG at once, while the controller follows the '
    'window previewed under the old gait until the next window arrives (up to '
    'window_duration / 2 later): the command steps at that switch (leech power -> shape '
    'rate, transition_time 0.5 s: 0.62 rad, 12.9 rad/s)'))
def test_a_gait_change_is_in_the_next_window_without_a_step(ros_context, leech_power):
    # Every switch, also the first after a gait change, within the Hermite error plus a
    # small allowance (1 mrad, 0.1 rad/s).
    from rectifier_ros.scenarios import load_scenario
    shape = load_scenario('leech').plan(objective='shape_rate').gait
    windows = run_oscillator(ros_context, [leech_power, shape], 1.27)
    amps = np.maximum(np.abs(leech_power.phi_hat), np.abs(shape.phi_hat))
    pos_tol, vel_tol = hermite_bounds(amps, max(leech_power.omega, shape.omega), 0.01)
    steps = []
    for (old, _), (new, arrival) in zip(windows, windows[1:]):
        a, b = Spline(old), Spline(new)
        (pa, va), (pb, vb) = a(arrival / NS), b(arrival / NS)
        steps.append((np.abs(pa - pb).max(), np.abs(va - vb).max()))
    steps = np.array(steps)
    assert steps[:, 0].max() <= 2 * pos_tol + 1e-3 and steps[:, 1].max() <= 2 * vel_tol + 0.1, \
        steps


# -- a window that ends at rest --------------------------------------------------------------


def test_a_rest_point_makes_the_default_controller_accept_without_changing_the_motion(
        leech_power):
    from rectifier_ros.nodes.window_stop import append_stop
    joints = list(leech_power.joint_names)
    windows = builder_windows(leech_power, 100.0, WINDOW, 2.0)
    decel = 200.0  # rad/s^2
    for msg in windows:
        plain = Spline(msg)
        stamp = stamp_ns(msg.header.stamp)
        end = plain.t[-1]
        p_end, v_end = plain(end)
        stopped = append_stop(msg, decel)
        assert accept(stopped, joints, stamp) == []  # the default settings
        tail = Spline(stopped)
        # the window's motion is untouched up to its last moving point
        for t in np.linspace(plain.t[0], end, 23):
            np.testing.assert_allclose(tail(t)[0], plain(t)[0], rtol=0, atol=1e-12)
            np.testing.assert_allclose(tail(t)[1], plain(t)[1], rtol=0, atol=1e-9)
        # then a stop at constant deceleration <= decel on every joint
        tau = tail.t[-1] - end
        assert tau == pytest.approx(np.abs(v_end).max() / decel, rel=1e-6)
        for s_ in np.linspace(0.0, tau, 9):
            p, v = tail(end + s_)
            np.testing.assert_allclose(v, v_end * (1 - s_ / tau), atol=1e-6)
            np.testing.assert_allclose(p, p_end + v_end * s_ - v_end * s_ ** 2 / (2 * tau),
                                       atol=1e-9)
        acc = tail.p.derivative(2)(end + 0.5 * tau)
        assert np.abs(acc).max() <= decel * (1 + 1e-6)
        np.testing.assert_allclose(tail(tail.t[-1])[1], 0.0, atol=1e-9)
    # the switch between consecutive windows is where it was: before the tails
    for old, new in zip(windows, windows[1:]):
        assert Spline(new).t0 < Spline(old).t[-2]
