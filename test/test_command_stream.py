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
CommandStream and Pacing (core.command_stream) on a fake clock, with the joint servo and stepper.

The rig runs the path of plant_sim in shape mode behind the servo: commands
stamped on a node clock are placed through the real-time pacing, the servo
follows the stream's reference, the stepper integrates one tick at a time;
the clock is a number the test advances, so nothing depends on the machine.
"""

import math

import numpy as np
import pytest
from rectifier_ros.core.command_stream import CommandStream, MAX_LAG
from rectifier_ros.core.command_stream import MAX_STAMP_SKEW, Pacing
from rectifier_ros.core.model import BilinearRectifier
from rectifier_ros.core.plant import BilinearPlant
from rectifier_ros.core.reference import HeldReference
from rectifier_ros.core.servo import JointServo, servo_gains
from rectifier_ros.core.stepper import PlantStepper

BASE_NS = 1_700_000_000 * 1_000_000_000


def chain_model():
    """Three shape variables, two actuators phi = B^T theta (a 3-link chain's joints)."""
    B = np.array([[1.0, 0.0], [-1.0, 1.0], [0.0, -1.0]])
    lam = np.array([[0.0, 0.4, 0.1], [-0.4, 0.0, 0.4], [-0.1, -0.4, 0.0]])
    return BilinearRectifier(J=0.01 * np.eye(3), D=np.eye(3), K=np.zeros((3, 3)), B=B,
                             Lambda=lam[None], Q0=[[1.0]], m=0.5,
                             actuator_names=('joint_1', 'joint_2'), name='test chain')


class Rig:
    """
    The chain in shape mode behind a 200 rad/s servo, streamed in real time on a fake clock.

    Commands are stamped (node clock, ns) with the time their values hold and
    delivered ``delay`` s later on the wall clock ``self.wall``; :meth:`tick`
    integrates one 10 ms tick (the integrator time leads, the wall clock
    follows it), switching at the command timeout as plant_sim does.
    """

    def __init__(self, omega=20.0, amplitude=(0.3, -0.25), dt=1e-3, timeout=0.5,
                 engage_time=0.5):
        model = chain_model()
        self.plant = plant = BilinearPlant(model)
        kp, kd = servo_gains(model.J, plant.B, model.D, 200.0, 1.0)
        rest = plant.B.T @ plant.eta
        self.servo = JointServo(plant.B, kp, kd, plant.n, HeldReference(rest))
        self.stepper = PlantStepper(plant, dt, 'torque')
        self.steps_per_tick = 10
        self.pacing = Pacing(1.0)
        self.pacing.anchor(0.0, 0.0)
        self.wall = 0.0
        self.timeouts = 0
        self.commands = CommandStream(
            rest, dt, self.steps_per_tick * dt, timeout, engage_time, mode='shape',
            time_base='paced', pacing=self.pacing, clock=self.clock, feedforward=True)
        self.omega, self.amp = omega, np.asarray(amplitude, dtype=float)
        self.send_velocity = True

    def clock(self):
        return self.wall, BASE_NS + int(round(self.wall * 1e9))

    def stream(self, t):
        """Return the position and velocity the stream commands for time ``t``."""
        rot = np.exp(1j * (self.omega * t + np.array([0.0, 1.2])))
        return (self.amp * rot).real, (1j * self.omega * self.amp * rot).real

    def command(self, t, delay=0.002):
        """Deliver the stream's command for time ``t``, ``delay`` s after it was sent."""
        p, v = self.stream(t)
        self.wall = max(self.wall, t + delay)
        self.servo.reference = self.commands.command(
            self.stepper.t, BASE_NS + int(round(t * 1e9)), position=p,
            velocity=v if self.send_velocity else None)

    @property
    def reference(self):
        return self.commands.reference

    def tick(self):
        """Step one tick; return the joint positions phi = B^T theta."""
        steps = self.steps_per_tick
        while steps > 0:
            k = self.commands.steps_before_timeout(self.stepper.t, steps)
            if k == 0:
                self.timeouts += 1
                self.commands.expire(self.stepper.t)
                self.servo.reference = self.commands.reference
                continue
            self.stepper.step(control=self.servo, n=k)
            steps -= k
        self.wall = max(self.wall, self.stepper.t)
        return self.plant.B.T @ self.stepper.theta

    def follow(self, t, count, spacing=0.01):
        """Deliver ``count`` commands from ``t`` on, one per tick; return the next time."""
        for _ in range(count):
            self.command(t)
            t += spacing
            self.tick()
        return t

    def reach(self, horizon=0.03):
        """Largest |reference position| over the next ``horizon`` s."""
        t = self.stepper.t
        return max(float(np.abs(self.reference.position(t + dt)).max())
                   for dt in np.linspace(0.0, horizon, 7))


def smoothstep(tau, blend):
    """Return the engage's fade alpha = 3 s^2 - 2 s^3, s = tau / blend clipped to [0, 1]."""
    s = np.clip(tau / blend, 0.0, 1.0)[:, None]
    return (3.0 - 2.0 * s) * s * s


# -- placing commands ----------------------------------------------------------------------
def test_command_time_in_each_time_base():
    wall = [10.0]
    now = [BASE_NS + 10_000_000_000]
    pacing = Pacing(2.0)
    pacing.anchor(9.0, 3.0)          # integrator time 3 s due at wall 9 s: 5 s due at 10 s
    cs = CommandStream([0.0], 1e-3, 0.01, 0.5, 0.5, time_base='paced', pacing=pacing,
                       clock=lambda: (wall[0], now[0]))
    # A command 0.1 s old on the node clock is valid 0.2 s of integrator time ago.
    assert cs.command_time(now[0] - 100_000_000, 5.0, wall[0], now[0]) == pytest.approx(4.8)
    assert cs.command_time(0, 5.0, wall[0], now[0]) == 5.0            # no stamp
    old = now[0] - int(1e9 * (MAX_STAMP_SKEW + 0.1) / 2.0)
    assert cs.command_time(old, 5.0, wall[0], now[0]) == 5.0          # too far off
    cs.configure(1e-3, 0.01, 0.5, 0.5, time_base='integrator')
    assert cs.command_time(4_900_000_000, 5.0) == pytest.approx(4.9)
    assert cs.command_time(3_900_000_000, 5.0) == 5.0            # more than 1 s off
    cs.configure(1e-3, 0.01, 0.5, 0.5, time_base='arrival')
    assert cs.command_time(4_900_000_000, 5.0) == 5.0


def test_pacing_re_anchors_after_an_overrun_and_counts_the_lost_time():
    pacing = Pacing(1.0)
    pacing.anchor(0.0, 0.0)
    assert pacing.keep_pace(0.2, 0.0) == pytest.approx(0.2)
    assert pacing.behind(0.2, 0.1) == pytest.approx(0.1)
    assert pacing.behind(0.2, 0.3) == 0.0                  # never ahead
    assert pacing.keep_pace(0.4, 0.1) is None              # 0.3 s behind > MAX_LAG
    assert (pacing.overruns, pacing.epoch) == (1, 1)
    assert pacing.time_lost == pytest.approx(0.3)
    assert pacing.due(0.5) == pytest.approx(0.2)           # re-anchored at (0.4, 0.1)
    assert pacing.behind(10.0, 0.0) == MAX_LAG


def test_torque_stream_holds_the_effort_until_the_timeout():
    cs = CommandStream([0.0, 0.0], 1e-3, 0.01, 0.05, 0.5, mode='torque')
    assert cs.u is None and not cs.active
    assert cs.steps_before_timeout(0.0, 100) == 100
    cs.command(1.0, 0, effort=[0.5, -0.5])
    np.testing.assert_array_equal(cs.u, [0.5, -0.5])
    assert cs.steps_before_timeout(1.0, 100) == 50         # 50 ms of 1 ms steps
    assert cs.steps_before_timeout(1.0499, 100) == 1
    assert cs.steps_before_timeout(1.06, 100) == 0
    cs.expire(1.05)
    assert cs.u is None and not cs.active


def test_shape_stream_tracks_a_steady_stream():
    # 100 Hz commands with velocities, delivered 2 ms late: the reference is the stream
    # up to the second-order extrapolation over at most 12 ms (A omega^3 s^3 / 6 = 1e-3).
    rig = Rig()
    t = rig.follow(0.0, 150)
    err = []
    for _ in range(50):
        rig.command(t)
        t += 0.01
        for dt in np.linspace(0.0, 0.01, 5):
            tt = rig.stepper.t + dt
            err.append(float(np.abs(rig.reference.position(tt) - rig.stream(tt)[0]).max()))
        rig.tick()
    assert max(err) < 2e-3, max(err)


# -- engage, stalls, re-anchors -------------------------------------------------------------
@pytest.mark.parametrize('pause, burst', [(1.0, 1), (1.0, 3), (0.3, 1), (0.3, 3)])
def test_restarted_stream_is_engaged_whatever_the_pause_and_burst(pause, burst):
    """
    A stream that resumes after a pause is joined smoothly, over engage_time (or the pause).

    100 Hz commands, the stream stops for ``pause`` s -- past the 0.5 s timeout, or short
    of it -- and resumes where it would be by then (full speed, 6 rad/s).  ``burst``
    commands of the resumed stream arrive before the integrator steps again (one tick is
    late).  Exactly, the plant follows the fade held + alpha (stream - held) from its held
    shape into the moving stream, alpha the smoothstep over engage_time (after a timeout)
    or over the pause (shorter).
    """
    rig = Rig()
    t = rig.follow(0.0, 150)                  # 1.5 s of the stream: tracked
    t_last = t - 0.01
    for _ in range(int(round(pause / 0.01))):
        held = rig.tick()
    t = t0 = rig.stepper.t                    # the stream went on meanwhile
    assert rig.timeouts == (1 if pause > 0.5 else 0)
    positions, commanded = [], []
    for k in range(100):
        for _ in range(burst if k == 0 else 1):
            rig.command(t)
            t += 0.01
        positions.append(rig.tick())
        commanded.append(rig.reference.position(rig.stepper.t))
    times = t0 + 0.01 * np.arange(1, 101)
    blend = 0.5 if pause > 0.5 else min(0.5, t0 - t_last)
    p0, _ = rig.stream(t0)
    stream = np.array([rig.stream(x)[0] for x in times])
    want = held + smoothstep(times - t0, blend) * (stream - held)
    assert np.abs(held - p0).max() > 0.1
    # The reference follows the law up to the extrapolation of the commands (the first of
    # a resumed stream to first order: omega^2 A (10 ms)^2 / 2 = 6e-3 rad); the joints lag
    # it by the servo's error (poles at -200 1/s: 9e-3 rad in steady tracking at 6 rad/s).
    # Every joint of the reference stays between the held shape and the stream.
    lo, hi = np.minimum(held, stream), np.maximum(held, stream)
    assert np.all(np.array(commanded) >= lo - 0.01) and np.all(np.array(commanded) <= hi + 0.01)
    ref_err = np.abs(np.array(commanded) - want).max(axis=1)
    assert ref_err.max() < 0.01, (ref_err.max(), int(ref_err.argmax()))
    err = np.abs(np.array(positions) - want).max(axis=1)
    assert err.max() < 0.03, (err.max(), int(err.argmax()))


@pytest.mark.parametrize('velocity', [True, False], ids=['position+velocity', 'position'])
def test_commands_at_nearly_the_same_time_are_not_differenced(velocity):
    """
    Two commands whose integrator times nearly coincide give no runaway reference.

    A re-anchor of the pacing between two commands can map the second to just after the
    first; differencing their velocities (or positions) over that interval would give
    accelerations of ~1e6 rad/s^2.  Here the pacing is shifted so that the next command
    lands 1e-6 s after the previous one: the reference must stay within the stream's range.
    """
    rig = Rig()
    rig.send_velocity = velocity
    t = rig.follow(0.0, 100)
    t_prev = rig.commands._last[1]
    # The next command (stamped t, delivered 2 ms later) maps to t_prev + 1e-6.
    rig.pacing.anchor(t + 0.002, t_prev + 1e-6 + 0.002)
    rig.command(t)
    assert rig.reach() < 1.5 * 0.3, rig.reach()
    for _ in range(50):
        t += 0.01
        rig.command(t)
        rig.tick()
    assert np.all(np.isfinite(rig.stepper.theta))
    assert np.abs(rig.plant.B.T @ rig.stepper.theta).max() < 1.0


def test_a_stall_during_the_engage_does_not_hasten_it():
    """
    A stream that stalls just after it was joined still reaches the plant over engage_time.

    The stream is at rest: after a timeout it is joined, stalls for 60 ms 30 ms into the
    engage, and resumes.  The engage under way is kept (it lasts longer than the pause), so
    the joints follow the one fade over 0.5 s.
    """
    rig = Rig()
    rig.follow(0.0, 100)
    for _ in range(100):
        held = rig.tick()
    rig.amp = np.zeros(2)                    # the restarted stream: at rest, at 0
    t0 = rig.stepper.t
    positions = []
    for k in range(100):
        if not 3 <= k < 9:
            rig.command(rig.stepper.t)
        positions.append(rig.tick())
    times = t0 + 0.01 * np.arange(1, 101)
    want = (1.0 - smoothstep(times - t0, 0.5)) * held
    assert np.abs(held).max() > 0.1
    err = np.abs(np.array(positions) - want).max()
    assert err < 0.01 * np.abs(held).max(), err


@pytest.mark.parametrize('stall', [0.2, 0.35])
def test_commands_queued_during_a_stall_give_no_runaway_reference(stall):
    """
    A burst of old commands after the plant was descheduled keeps the reference in range.

    After a stall the commands queued meanwhile arrive at once, up to ``stall`` old;
    extrapolated (position, velocity and the differenced acceleration) across their whole
    age, a quadratic extrapolation of the sinusoid over a third of a period is several rad
    off.  Here the integrator catches up ``stall`` s on the last command (0.35 s: past
    MAX_LAG, the pacing re-anchors instead), then the commands of the stall arrive in order.
    """
    rig = Rig()
    t = rig.follow(0.0, 100)
    if stall > MAX_LAG:              # the first command of the burst re-anchors
        rig.wall += stall
    else:                            # catching up on the held reference
        for _ in range(int(round(stall / 0.01))):
            rig.tick()
    reach = []
    while t < rig.wall:              # the burst: commands stamped during the stall
        rig.command(t, delay=0.0)
        t += 0.01
        reach.append(rig.reach())
    assert max(reach) < 1.5 * 0.3, max(reach)
    assert rig.pacing.overruns == (1 if stall > MAX_LAG else 0)
    t = rig.follow(t, 100)
    assert np.all(np.isfinite(rig.stepper.theta))
    assert np.abs(rig.plant.B.T @ rig.stepper.theta).max() < 1.0


def test_engage_into_a_fast_stream_stays_within_it():
    """
    Joining the leech's 66 rad/s stream from rest keeps the reference within the stream.

    17 joints at 0.5 rad and 66.6 rad/s (a travelling wave): an offset faded out beneath
    the moving stream carried the reference to ~1.45 rad (2.9 A) half a period in; the
    fade stays within [rest, stream] per joint, with speed at most the stream's plus
    1.5 gap / engage_time.
    """
    omega, ell = 66.6, 17
    amp, lag = 0.5, np.linspace(0.0, 2.0 * np.pi, ell, endpoint=False)
    pacing = Pacing(1.0)
    pacing.anchor(0.0, 0.0)
    wall = [0.0]
    cs = CommandStream(np.zeros(ell), 1e-3, 0.01, 0.5, 0.5, time_base='paced',
                       pacing=pacing, clock=lambda: (wall[0], BASE_NS + int(round(wall[0] * 1e9))))
    reach, speed = np.zeros(2), np.zeros(2)       # during the engage, after it
    for k in range(100):
        t_k = 0.01 * k
        wall[0] = t_k + 0.002
        phase = omega * t_k + lag
        ref = cs.command(t_k + 0.002, BASE_NS + int(round(t_k * 1e9)),
                         position=amp * np.cos(phase), velocity=-amp * omega * np.sin(phase))
        i = int(t_k >= 0.5)
        for tt in t_k + 0.002 + np.linspace(0.0, 0.01, 11):
            reach[i] = max(reach[i], float(np.abs(ref.position(tt)).max()))
            speed[i] = max(speed[i], float(np.abs(ref.velocity(tt)).max()))
    # The stream's own reference (its commands extrapolated and blended, 9.4 per period)
    # overshoots A by up to A (omega 10 ms)^3 / 6 = 0.025 rad and more across a blend;
    # the engage adds nothing to its reach, and to its speed at most 1.5 gap / T.
    assert reach[1] < amp + 0.15, reach
    assert reach[0] <= reach[1] + 1e-9, reach
    assert speed[0] <= speed[1] + 1.5 * amp / 0.5, speed


def test_clear_returns_to_rest_and_forgets_the_stream():
    rig = Rig()
    rig.follow(0.0, 20)
    rig.commands.clear()
    assert not rig.commands.active
    np.testing.assert_array_equal(rig.reference.position(rig.stepper.t), [0.0, 0.0])
    assert math.isclose(float(np.abs(rig.reference.velocity(rig.stepper.t)).max()), 0.0)
