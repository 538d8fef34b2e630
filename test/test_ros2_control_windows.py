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

The windows come from the real oscillator node on simulated time (ticks of 10 ms, and
1 ms with points off the tick grid) driven by the leech's power gait from the solver, through
a gait change, a scale change, a stop and a start, and, without ROS, from the CPG and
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
    return run_script(ctx, [(('gait', gait), seconds_each) for gait in gaits], rate_hz)


def run_script(ctx, steps, rate_hz=100.0, window=WINDOW):
    """
    Drive a CpgOscillator on /clock through ``steps``; return the windows and arrivals (ns).

    Each step is ``(action, seconds)``: the action (``('gait', gait)``, ``('params',
    {name: value})`` or ``('service', 'start' | 'stop')``) is made between two ticks, then
    simulated time advances ``seconds`` on the tick grid (1 / rate_hz).
    """
    import rclpy
    from rclpy.parameter import Parameter
    from rectifier_ros.nodes.cpg_oscillator import CpgOscillator
    from rectifier_ros.nodes.messages import gait_to_trajectory, time_msg
    from rectifier_ros.nodes.ros_util import CLOCK_QOS, LATCHED_QOS
    from rosgraph_msgs.msg import Clock
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger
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
        Parameter('window_duration', value=window), Parameter('transition_time', value=0.5),
        Parameter('output', value='joint_state,joint_trajectory'),
        Parameter('clock_timeout', value=60.0)])  # a slow machine must not trip the watchdog
    executor.add_node(osc)
    tick = round(NS / rate_hz)

    def spin_until(pred, timeout=5.0):
        deadline = time.monotonic() + timeout
        while not pred():
            assert time.monotonic() < deadline, 'timed out'
            executor.spin_once(timeout_sec=0.005)

    def act(kind, value):
        if kind == 'gait':
            before = osc.counters['gaits_accepted']
            gait_pub.publish(gait_to_trajectory(value, 64))
            spin_until(lambda: osc.counters['gaits_accepted'] > before)
        elif kind == 'params':
            results = osc.set_parameters([Parameter(k, value=v) for k, v in value.items()])
            assert all(r.successful for r in results), results
        else:
            client = aux.create_client(Trigger, f'cpg_oscillator/{value}')
            assert client.wait_for_service(timeout_sec=5.0)
            future = client.call_async(Trigger.Request())
            spin_until(future.done)
            assert future.result().success, future.result().message
            aux.destroy_client(client)

    try:
        clock_pub.publish(Clock(clock=time_msg(now[0])))
        spin_until(lambda: osc.get_clock().now().nanoseconds >= now[0])
        for (kind, value), seconds in steps:
            act(kind, value)
            for _ in range(int(round(seconds * NS / tick))):
                now[0] += tick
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


def switch_steps(windows, latency):
    """Largest (position, velocity) step at each switch to a window ``latency`` after arrival."""
    steps = []
    for (old, _), (new, arrival) in zip(windows, windows[1:]):
        a, b = Spline(old), Spline(new)
        t_switch = arrival / NS + latency
        (pa, va), (pb, vb) = a(t_switch), b(t_switch)
        steps.append((np.abs(pa - pb).max(), np.abs(va - vb).max()))
    return np.array(steps)


@pytest.fixture(scope='module')
def leech_shape():
    from rectifier_ros.scenarios import load_scenario
    result = load_scenario('leech').plan(objective='shape_rate')
    assert result.status == 'ok'
    return result.gait


#: Each change made between two ticks after 1.27 s of the leech's power gait (settled:
#: transition_time 0.5 s), with the largest frequency scale it reaches.
CHANGES = {
    'gait': (lambda shape: [(('gait', shape), 1.27)], 1.0),
    'scale': (lambda shape: [(('params', {'amplitude_scale': 0.6, 'frequency_scale': 1.2}),
                              1.27)], 1.2),
    'stop': (lambda shape: [(('service', 'stop'), 1.27)], 1.0),
    'start': (lambda shape: [(('service', 'stop'), 1.27), (('service', 'start'), 1.27)], 1.0),
}


@pytest.fixture(scope='module', params=sorted(CHANGES))
def change_windows(request, leech_power, leech_shape):
    import rclpy
    script, freq_scale = CHANGES[request.param]
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    try:
        windows = run_script(ctx, [(('gait', leech_power), 1.27)] + script(leech_shape))
    finally:
        rclpy.try_shutdown(context=ctx)
    return request.param, windows, freq_scale


@pytest.mark.parametrize('latency', [0.0, 0.005, 0.01])
def test_a_change_is_in_the_next_window_without_a_step(change_windows, leech_power,
                                                       leech_shape, latency):
    # A gait, scale, stop or start change takes effect one tick after the next window's
    # start (window_duration 1 s, 100 Hz): every switch, also the first after the change,
    # taken up to one tick after the window's stamp, is within twice the Hermite error of
    # the fastest, largest of the gaits involved (the steady-state bound).
    kind, windows, freq_scale = change_windows
    joints = list(leech_power.joint_names)
    for msg, arrival in windows:
        assert accept(msg, joints, arrival, True) == []
    amps = np.maximum(np.abs(leech_power.phi_hat), np.abs(leech_shape.phi_hat))
    omega = max(leech_power.omega, leech_shape.omega) * freq_scale
    pos_tol, vel_tol = hermite_bounds(amps, omega, TICK / NS)
    steps = switch_steps(windows, latency)
    assert steps[:, 0].max() <= 2 * pos_tol + 1e-12, (kind, steps[:, 0].max(), pos_tol)
    assert steps[:, 1].max() <= 2 * vel_tol + 1e-9, (kind, steps[:, 1].max(), vel_tol)


def test_a_change_sends_a_window_at_the_next_tick_and_moves_the_motion(change_windows):
    # The change is in a window sent at the first tick after it (not up to
    # window_duration / 2 later), and the motion after it differs from the promised one.
    kind, windows, _ = change_windows
    stamps = np.array([stamp_ns(m.header.stamp) for m, _ in windows])
    early = np.flatnonzero(np.diff(stamps) < WINDOW / 2 * NS)
    n_changes = len(CHANGES[kind][0](None))
    changed_at = [NS + round(1.27 * (k + 1) * NS) for k in range(n_changes)]
    np.testing.assert_array_equal(stamps[early + 1], np.array(changed_at) + TICK)
    for k in early:
        old, new = Spline(windows[k][0]), Spline(windows[k + 1][0])
        t_late = new.t0 + 0.4
        assert np.abs(old(t_late)[0] - new(t_late)[0]).max() > 1e-3, kind


def test_a_gait_change_at_1khz_with_incommensurate_knots_has_no_step(ros_context,
                                                                     leech_power,
                                                                     leech_shape):
    # Point spacing 1.8 ms on a 1 ms tick: the change waits one spacing (the window's first
    # segment), so a switch up to that late lies where both windows interpolate the same
    # motion on different knots: within twice the Hermite error at that spacing.
    duration = 0.9013
    windows = run_script(ros_context, [(('gait', leech_power), 0.6),
                                       (('gait', leech_shape), 0.35)],
                         rate_hz=1000.0, window=duration)
    h = duration / 500
    assert duration_s(windows[0][0].points[1].time_from_start) == pytest.approx(h, abs=1e-9)
    stamps = np.array([stamp_ns(m.header.stamp) for m, _ in windows])
    assert np.sum(np.diff(stamps) < duration / 2 * NS) == 1  # the window sent at the change
    amps = np.maximum(np.abs(leech_power.phi_hat), np.abs(leech_shape.phi_hat))
    pos_tol, vel_tol = hermite_bounds(amps, max(leech_power.omega, leech_shape.omega), h)
    for latency in (0.0, 0.4 * h, 0.999 * h):
        steps = switch_steps(windows, latency)
        assert steps[:, 0].max() <= 2 * pos_tol + 1e-12, (latency, steps[:, 0].max(), pos_tol)
        assert steps[:, 1].max() <= 2 * vel_tol + 1e-9, (latency, steps[:, 1].max(), vel_tol)


def test_a_scheduled_change_is_previewed_as_it_is_played(leech_power, leech_shape):
    # Without ROS: a gait queued for a later time is in the preview exactly as step() then
    # plays it: the old motion before that time, the gait set at once at that time after it.
    from rectifier_ros.core.cpg import CPG, GaitTarget
    dt, delay = 0.01, 0.0375
    cpgs = [CPG(17, transition_time=0.5) for _ in range(4)]
    for cpg in cpgs:
        cpg.set_gait(GaitTarget.from_gait(leech_power))
        cpg.start()
        cpg.step(1.0)
    queued, played, at_once, unchanged = cpgs
    for cpg in (queued, played):
        cpg.set_gait(GaitTarget.from_gait(leech_shape), at=cpg.time + delay)
    assert queued.pending_changes == (pytest.approx(1.0 + delay),)
    offsets = np.arange(101) * dt
    window = queued.preview(offsets)
    assert queued.pending_changes and queued.time == 1.0  # the preview left no trace
    got = [played.step(dt if k else 0.0) for k in range(101)]
    assert not played.pending_changes
    np.testing.assert_allclose([g.position for g in got], window.position, rtol=0, atol=1e-12)
    np.testing.assert_allclose([g.velocity for g in got], window.velocity, rtol=0, atol=1e-10)
    before = unchanged.preview(offsets[:4])
    np.testing.assert_allclose(window.position[:4], before.position, rtol=0, atol=1e-12)
    at_once.step(delay)
    at_once.set_gait(GaitTarget.from_gait(leech_shape))
    after = at_once.preview(offsets[4:] - delay)
    np.testing.assert_allclose(window.position[4:], after.position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(window.velocity[4:], after.velocity, rtol=0, atol=1e-10)
    assert np.abs(window.position[-1] - unchanged.preview([1.0]).position[0]).max() > 1e-2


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


def test_the_oscillator_appends_the_stop_when_asked_and_the_default_controller_accepts(
        ros_context, leech_power):
    from rectifier_ros.nodes.window_stop import append_stop
    joints = list(leech_power.joint_names)
    decel = 200.0
    windows = run_script(ros_context, [(('params', {'window_stop_deceleration': decel}), 0.0),
                                       (('gait', leech_power), 2.0)])
    assert len(windows) >= 3
    for msg, arrival in windows:
        assert accept(msg, joints, arrival) == []  # the default settings
        np.testing.assert_allclose(msg.points[-1].velocities, 0.0, atol=0)
        moving = type(msg)(joint_names=msg.joint_names, header=msg.header,
                           points=msg.points[:-1])
        assert accept(moving, joints, arrival) == ['non-zero velocity at the last point']
        again = append_stop(moving, decel)
        np.testing.assert_array_equal(again.points[-1].positions, msg.points[-1].positions)
