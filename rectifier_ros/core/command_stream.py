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


r"""
From a stream of timed joint commands to the reference the plant follows (no ROS).

A command is a stamp, the instant it arrives (the integrator time ``t`` and
the injected clock), and plain arrays: positions :math:`\phi_c`, velocities
:math:`\dot\phi_c`, efforts.  :class:`CommandStream` places each command at
the integrator time its stamp denotes, extrapolates it, blends successive
commands, engages a stream that starts or resumes, and holds or zeroes the
input when the stream stops; :class:`Pacing` maps the wall clock to the
integrator time real-time stepping is due at.

Placing a command (``time_base``):

* ``'integrator'``: the stamp is integrator time (the plant owns /clock);
* ``'paced'`` (real time): the command's age on the node clock is taken back
  from the integrator time the pacing is due at now, so that commands which
  arrive between two stepping ticks keep their spacing;
* ``'arrival'`` (as fast as possible): valid at its arrival ``t``;

and at ``t`` whenever the stamp is zero or more than :data:`MAX_STAMP_SKEW`
off.  In shape mode each command becomes a :class:`HeldReference`
(second order when velocities are sent: the acceleration is differenced
from successive velocities, the harmonic's frequency that of the latest
commands, :func:`~rectifier_ros.core.stream_frequency.harmonic_frequency`)
over the delivery delay plus two command intervals.  A command valid after
the integrator's time and after the previous one (the integrator lags its
pacing: commands queued while it stood still, or during its catch-up) is
followed at its own time, joined by a Hermite segment
(:class:`SplicedReference`), when the previous command was followed at its
own time too and the segment spans at most a quarter period; any other is
blended into the reference over one command interval
(:class:`BlendedReference`), so is the first command after an overrun.  A
stream that starts (after start-up, a reset or a timeout) is joined over
``engage_time``, one that resumes after the plant held its shape (a pause
longer than the extrapolation, or an integrator that ran past the
extrapolation before the next command came in) over the pause, at most
``engage_time``: a :class:`CrossFade` from the reference held then into the
stream, which moves on beneath it (an engage under way is kept unless the
new one lasts longer; inside a newer one it goes on joining the stream).
The reference stays between the held shape and the
stream, and its velocity within the two velocities plus
``1.5 gap / engage_time``.  In torque mode the effort is the input, held
until ``timeout`` after the last command.
"""

from collections import deque
import math

import numpy as np

from .errors import InvalidArgumentError
from .reference import BlendedReference, CrossFade, HeldReference, SplicedReference
from .stream_frequency import harmonic_frequency

MODES = ('torque', 'shape')
TIME_BASES = ('integrator', 'paced', 'arrival')
#: Falling behind real_time_factor by more than this (simulated s) re-anchors the pacing.
MAX_LAG = 0.25
#: A command stamp further than this (s of integrator time) from the integrator's time is
#: taken as valid at its arrival (another clock, or a stale stamp).
MAX_STAMP_SKEW = 1.0
#: A command that starts or resumes the stream (or is out of order) is placed at most this
#: far (s) ahead of the integrator; it is extrapolated back to the integrator's time from
#: there.  One of a continuous run is followed at its own time (a SplicedReference).
MAX_AHEAD = 0.03
#: A command queued during a stall is extrapolated across at most this much of its
#: delay (s) behind the integrator, plus two command intervals, and held from there.
MAX_EXTRAPOLATION = 0.03
#: Commands (the last pairs) the frequency of the extrapolation is taken from.
LOCAL_COMMANDS = 3
#: Window (s) over which the stream's frequency estimate takes its peaks.
FREQUENCY_MEMORY = 0.5
#: A refused stream is accepted again once its frequency is below this fraction of the bound.
FREQUENCY_HYSTERESIS = 0.9


def held_at(t, phi, phi_dot, t_c, hold, u_ff, phi_ddot, omega=0.0):
    """
    Return the HeldReference of a command valid at ``t_c``, expanded about ``t``.

    A command ahead of the integrator (``t_c > t``: the integrator waits for its
    next tick) is re-expanded about ``t``, the same harmonic (or quadratic), so
    that it is extrapolated back to the integrator's time instead of held until
    ``t_c``.
    """
    return HeldReference(phi, phi_dot, t_c, hold, u_ff, phi_ddot, omega).expanded_about(t)


class Pacing:
    r"""
    Real-time pacing: the integrator time due at a wall time.

    :math:`t_{due}(w) = t_a + \rho\,(w - w_a)` from the anchor
    :math:`(w_a, t_a)` at the real-time factor :math:`\rho`.  An integrator
    that lags by more than :data:`MAX_LAG` is an overrun: the pacing is
    re-anchored to it and the lag is lost (:attr:`time_lost`); command times
    before and after a re-anchor are not comparable (:attr:`epoch` counts them).
    """

    def __init__(self, rtf=1.0):
        self.rtf = float(rtf)
        self.wall = 0.0
        self.t = 0.0
        self.overruns = 0
        self.time_lost = 0.0
        self.epoch = 0

    def anchor(self, wall, t):
        """Anchor the pacing: integrator time ``t`` is due at wall time ``wall``."""
        self.wall, self.t = float(wall), float(t)

    def due(self, wall):
        """Return the integrator time due at ``wall``."""
        return self.t + self.rtf * (wall - self.wall)

    def keep_pace(self, wall, t):
        """
        Return the integrator time due at ``wall`` for an integrator at ``t``.

        None after an overrun (the integrator lagged by more than MAX_LAG):
        the pacing is then re-anchored to ``(wall, t)``.
        """
        target = self.due(wall)
        if target - t <= MAX_LAG:
            return target
        self.overruns += 1
        self.time_lost += target - t
        self.epoch += 1
        self.anchor(wall, t)
        return None

    def behind(self, wall, t):
        """Return how long (wall s, at most MAX_LAG / rtf) the integrator at ``t`` lags."""
        return min(max((self.due(wall) - t) / self.rtf, 0.0), MAX_LAG / self.rtf)


class CommandStream:
    """
    The reference (shape mode) or input (torque mode) a stream of joint commands defines.

    Parameters
    ----------
    rest : (l,) array_like
        Actuator position held before the first command (the nominal posture).
    dt : float
        Integrator step (s): nothing is differenced over less.
    tick : float
        Integrator time stepped per stepping tick (s).
    timeout : float
        Hold the last command this long (s, integrator time), then zero the
        input (torque) or hold the shape (shape).
    engage_time : float
        Shape mode: join a stream that starts over this time (s).
    mode : {'torque', 'shape'}
    time_base : {'integrator', 'paced', 'arrival'}
        What a command's stamp denotes (see the module docstring).
    pacing : Pacing, optional
        The real-time pacing (time base ``'paced'``).
    clock : callable, optional
        ``clock() -> (wall s, node-clock ns)``, read when a command arrives
        (time base ``'paced'``): the injected clock.
    feedforward : bool
        Shape mode: pass the commanded effort on as the reference's ``u_ff``.
    max_frequency : float, optional
        Shape mode: refuse a stream whose frequency exceeds this (rad/s; the
        plant cannot follow it).  The frequency of a stream that sends
        velocities is estimated as ``max |phi_ddot| / max |phi_dot|`` (norms
        over the joints, peaks over the last FREQUENCY_MEMORY s), exact for a
        harmonic stream (the acceleration is differenced over the command
        interval, low by sinc(omega interval / 2), which is divided out).  A refused stream is held
        where it is (:attr:`refusal` says why) and engaged again once its
        frequency is below FREQUENCY_HYSTERESIS of the bound.  Also refused:
        fewer than four commands per period (``omega interval > pi / 2``).

    """

    def __init__(self, rest, dt, tick, timeout, engage_time, mode='shape',
                 time_base='arrival', pacing=None, clock=None, feedforward=False,
                 max_frequency=None):
        self.configure(dt, tick, timeout, engage_time, mode, time_base, pacing, clock,
                       feedforward, max_frequency)
        self.refused = 0
        self.clear(rest)

    def configure(self, dt, tick, timeout, engage_time, mode='shape', time_base='arrival',
                  pacing=None, clock=None, feedforward=False, max_frequency=None):
        """Change the settings; the stream's state is kept (:meth:`clear` resets it)."""
        if mode not in MODES:
            raise InvalidArgumentError(f"`mode` must be 'torque' or 'shape', got {mode!r}")
        if time_base not in TIME_BASES:
            raise InvalidArgumentError(f'`time_base` must be one of {", ".join(TIME_BASES)}, '
                                       f'got {time_base!r}')
        if time_base == 'paced' and (pacing is None or clock is None):
            raise InvalidArgumentError("time base 'paced' needs a pacing and a clock")
        self.dt, self.tick = float(dt), float(tick)
        self.timeout, self.engage_time = float(timeout), float(engage_time)
        self.mode, self.time_base = mode, time_base
        self.pacing, self.clock = pacing, clock
        self.feedforward = bool(feedforward)
        self.max_frequency = None if max_frequency is None else float(max_frequency)

    def clear(self, rest=None):
        """Forget every command: hold ``rest`` (default: the last rest position), no input."""
        if rest is not None:
            self.rest = np.array(rest, dtype=float)
        self.u = None                   # torque mode: the input, None = zero
        self.t_cmd = None               # time of the last command (None: no stream)
        self._last = None               # (phi, t_c, phi_dot sent, hold) of the last command
        self._epoch = None if self.pacing is None else self.pacing.epoch
        self._last_late = None          # delay of the last command behind the integrator
        self._draining = False          # taking in commands queued during a stall
        self._stream = None
        self._engages = []              # the engage (last) and those under way inside it
        self._at_own_time = False       # the last command is followed at its own time
        self._peaks = deque()           # (t_c, |phi_ddot|, |phi_dot|) of the recent commands
        self._recent = deque(maxlen=LOCAL_COMMANDS)   # (t_c, phi, phi_dot) of a continuous run
        self.frequency = 0.0            # the stream's frequency estimate (rad/s)
        self.refusal = ''               # why the stream is refused ('' = it is not)
        self.reference = HeldReference(self.rest)

    def hold(self, position):
        """Forget the stream and hold ``position`` (the plant's, after a recovery)."""
        refusal = self.refusal
        self.clear()
        self.refusal = refusal
        self.reference = HeldReference(np.array(position, dtype=float))

    @property
    def active(self):
        """Return whether a command is in force (not timed out)."""
        return self.t_cmd is not None

    def steps_before_timeout(self, t, steps):
        """
        Return how many of ``steps`` integrator steps from ``t`` run before the timeout.

        0 when the timeout has passed (call :meth:`expire`), ``steps`` when no
        command is in force; otherwise at least one.
        """
        if self.t_cmd is None:
            return steps
        left = self.t_cmd + self.timeout - t
        if left < 0:
            return 0
        return min(steps, max(1, int(math.ceil(left / self.dt - 1e-9))))

    def expire(self, t):
        """End the stream at ``t``: zero the input (torque) or hold the shape (shape)."""
        self.t_cmd = None
        if self.mode == 'torque':
            self.u = None
            return
        self.reference = self.reference.stopped(t)
        self._stream = None
        self._engages = []
        self._last = None

    def command_time(self, stamp_ns, t, wall=None, now_ns=None):
        """
        Return the integrator time a command stamped ``stamp_ns`` (node clock, ns) is valid at.

        ``t`` is the integrator time at its arrival, ``(wall, now_ns)`` the
        injected clock read then (time base ``'paced'``).
        """
        if stamp_ns <= 0:
            return t
        if self.time_base == 'integrator':
            t_c = stamp_ns * 1e-9
        elif self.time_base == 'paced':
            t_c = self.pacing.due(wall) - self.pacing.rtf * (now_ns - stamp_ns) * 1e-9
        else:
            return t
        return t_c if abs(t_c - t) <= MAX_STAMP_SKEW else t

    def command(self, t, stamp_ns, position=None, velocity=None, effort=None):
        """
        Take in one command arriving at integrator time ``t``; return the reference or input.

        ``position`` is needed in shape mode, ``effort`` in torque mode (both
        (l,) arrays in actuator order, finite); ``velocity`` is optional.
        """
        wall = now_ns = None
        if self.time_base == 'paced':
            wall, now_ns = self.clock()
            # A command that finds the integrator behind by more than MAX_LAG (the process
            # stood still; the commands queued meanwhile arrive before the next tick)
            # re-anchors the pacing first, as that tick would: placed through the old
            # pacing they would lie up to the whole lag ahead of the integrator.
            self.pacing.keep_pace(wall, t)
        t_c = self.command_time(stamp_ns, t, wall, now_ns)
        if self.mode == 'torque':
            self.u, self.t_cmd = np.array(effort, dtype=float), min(t_c, t)
            return self.u
        self._place(t, t_c, np.array(position, dtype=float),
                    None if velocity is None else np.array(velocity, dtype=float),
                    None if effort is None else np.array(effort, dtype=float))
        return self.reference

    def _refuse(self, t, t_c, phi_ddot, velocity, interval):
        """Update the frequency estimate; return whether the stream is refused."""
        if velocity is None:
            return False
        peaks = self._peaks
        while peaks and (peaks[0][0] < t_c - FREQUENCY_MEMORY or peaks[0][0] > t_c):
            peaks.popleft()
        peaks.append((t_c, 0.0 if phi_ddot is None else float(np.linalg.norm(phi_ddot)),
                      float(np.linalg.norm(velocity))))
        acc = max(p[1] for p in peaks)
        vel = max(p[2] for p in peaks)
        ratio = acc / vel if vel > 0 else 0.0
        # The differenced acceleration is low by sinc(w d / 2) (d: the interval).
        omega = ratio
        for _ in range(3 if interval is not None else 0):
            x = 0.5 * omega * interval
            omega = ratio * x / math.sin(x) if 0.0 < x < 0.5 * math.pi else omega
        self.frequency = omega
        if self.max_frequency is None:
            return False
        bound = self.max_frequency
        if interval is not None:
            bound = min(bound, 0.5 * math.pi / interval)
        limit = bound * (FREQUENCY_HYSTERESIS if self.refusal else 1.0)
        if self.frequency > limit:
            if not self.refusal:
                self.refused += 1
                self._stream = None
                self._engages = []
                self.reference = self.reference.stopped(t)
            self.refusal = (f'refusing the command stream: its frequency ~'
                            f'{self.frequency:.4g} rad/s exceeds {bound:.4g} rad/s, what '
                            'the plant follows (half the servo bandwidth, and four '
                            'commands per period)')
            return True
        self.refusal = ''
        return False

    @property
    def _engage(self):
        """Return the engage in force (the newest fade), or None."""
        return self._engages[-1] if self._engages else None

    def _extrapolation_frequency(self):
        """
        Return the frequency a command is extrapolated with (rad/s).

        That of the harmonic through the latest commands
        (:func:`~rectifier_ros.core.stream_frequency.harmonic_frequency`,
        exact for a harmonic stream, a command interval behind a stream whose
        frequency changes); the peak estimate :attr:`frequency` when they do
        not determine it.  The peaks lag a falling frequency by up to
        FREQUENCY_MEMORY: with them, a regulated gait trimmed from 85 to 72 rad/s
        is extrapolated at 85 rad/s, 0.05 rad off a 0.5 rad stream 10 ms out.
        """
        recent = self._recent
        if len(recent) < 2:
            return self.frequency
        local = harmonic_frequency([r[0] for r in recent], [r[1] for r in recent],
                                   [r[2] for r in recent])
        return self.frequency if local is None else local

    def _place(self, t, t_c, phi, velocity, effort):
        """Make the command ``phi`` valid at ``t_c`` the reference from ``t`` on."""
        dt, timeout, tick = self.dt, self.timeout, self.tick
        epoch = None if self.pacing is None else self.pacing.epoch
        if epoch != self._epoch:          # the pacing was re-anchored since the last one
            self._last = self._last_late = None
            self._epoch = epoch
        last = self._last
        interval = None
        if last is not None and t_c > last[1]:
            interval = t_c - last[1]
        # A stream that starts is engaged, and so is one that resumes after the plant held
        # its shape, over that pause: this command comes after the previous one's
        # extrapolation ran out (a gap in the stream, across which nothing is
        # differenced), or the integrator ran past the previous command's extrapolation
        # before this one came in (it caught up on the held shape after a stall; the
        # stream itself goes on).  Blended in over one command interval, the stream's
        # motion meanwhile would be a jump of up to 2 A (a velocity of 3 A / interval).
        # After an overrun (the pacing re-anchored: nothing to difference against) the
        # command is blended in over one interval from the reference in force, not
        # engaged over the skipped time (docs/reliability.md: that overshot in processes).
        starting = self.t_cmd is None or self._stream is None
        pause = None
        if not starting and interval is not None and interval > last[3]:
            pause = interval
        gap = pause is not None
        if not (starting or gap) and last is not None and t > last[1] + last[3] + 0.5 * dt:
            pause = t - last[1]
        resumed = pause is not None
        # Differences only over at least one integrator step: two commands whose times
        # nearly coincide (an overrun re-anchored the pacing between them) would give
        # velocities and accelerations of noise / 1e-6 s.
        recent = (interval is not None and not gap
                  and dt <= interval <= max(timeout, dt))
        phi_ddot = None
        if velocity is not None:
            phi_dot = velocity
            if recent and last[2] is not None:
                phi_ddot = (phi_dot - last[2]) / interval
        elif recent:
            phi_dot = (phi - last[0]) / interval
        else:
            phi_dot = np.zeros_like(phi)
        if self._refuse(t, t_c, phi_ddot, velocity, interval):
            self._last = (phi, t_c, velocity, math.inf)
            self.t_cmd = min(t_c, t)
            return
        # The latest commands of a continuous run give the frequency of the extrapolation.
        if recent and velocity is not None and last[2] is not None:
            self._recent.append((t_c, phi, velocity))
        else:
            self._recent.clear()
            if velocity is not None:
                self._recent.append((t_c, phi, velocity))
        # A stream with a frequency is extrapolated as a harmonic of it, its acceleration
        # at the command taken from the two velocities: for a harmonic of frequency w,
        # v(t - d) = cos(w d) v(t) - sin(w d) a(t) / w (the difference quotient is the
        # acceleration half an interval earlier: w d / 2 of phase late).
        omega = self._extrapolation_frequency() if phi_ddot is not None else 0.0
        if omega > 0.0 and omega * interval < 0.5 * math.pi:
            wd = omega * interval
            phi_ddot = omega * (math.cos(wd) * phi_dot - last[2]) / math.sin(wd)
        else:
            omega = 0.0
        # Extrapolate at the commanded velocity across the delivery delay plus two
        # command intervals (a late or lost command), or two ticks (the integrator steps
        # that far before it takes the next command in), never beyond the timeout.
        # Commands queued while the process stood still (the delay jumps by more than two
        # intervals, then drains) are stale, with newer ones behind them: they are
        # extrapolated across at most MAX_EXTRAPOLATION of it, since a Taylor
        # extrapolation over a good part of a period is several rad off.  A steady
        # delivery delay, however long, is extrapolated across.
        spacing = interval if interval is not None else tick
        late = max(t - t_c, 0.0)
        previous, self._last_late = self._last_late, late
        if late <= MAX_EXTRAPOLATION:
            self._draining = False
        elif previous is None or late > previous + 2.0 * max(spacing, tick):
            self._draining = True
        if self._draining:
            late = MAX_EXTRAPOLATION
        hold = min(timeout, late + 2.0 * max(spacing, tick))
        u_ff = effort if self.feedforward else None
        self._last = (phi, t_c, velocity, hold)
        self.t_cmd = min(t_c, t)
        # A command of a continuous run valid after the integrator's time and after the
        # previous command (the integrator lags its pacing: commands that came in while
        # it was descheduled, or during its catch-up) is followed at its own time, joined
        # from the reference at the later of the two by a Hermite segment, so that the
        # integrator steps through the commands as they were sent; moved to at most
        # MAX_AHEAD ahead instead, each would shift the stream by the rest of its lead.
        # Only after a command followed at its own time (after a shifted one the
        # reference is off the stream by the shift, which the segment would cross in one
        # interval), and over at most a quarter period (where the segment is the stream).
        joined = t if last is None else max(t, last[1])
        if (not (starting or resumed) and interval is not None and t_c - joined >= dt
                and self._at_own_time and omega * (t_c - joined) <= 0.5 * math.pi):
            self._stream = SplicedReference(
                HeldReference(phi, phi_dot, t_c, hold, u_ff, phi_ddot, omega), self._stream,
                joined, t)
            self._at_own_time = True
        else:
            self._at_own_time = t_c <= t + MAX_AHEAD
            fresh = held_at(t, phi, phi_dot, min(t_c, t + MAX_AHEAD), hold, u_ff, phi_ddot,
                            omega)
            # Successive commands blend into each other over one command interval; a
            # stream that starts is joined over engage_time (one that resumes: over its
            # pause, at most engage_time) by a fade from the reference held now into the
            # stream, which moves on beneath it.  Position and velocity stay continuous
            # and the velocity is the rate of the path followed.
            if starting or resumed:
                blend = self.engage_time if starting else min(self.engage_time, pause)
                blend = max(blend, dt)
                engage = self._engage
                if engage is None or t >= engage.end or engage.end < t + blend:
                    # A new fade from the reference now (an engage under way is kept when
                    # it lasts at least as long: it then joins the new stream on its own
                    # schedule).  One under way inside the new fade goes on joining the
                    # stream too, not the reference the stream had now.
                    under_way = engage is not None and t < engage.end
                    self._engages = self._engages if under_way else []
                    self._engages.append(CrossFade(fresh, self.reference, t, blend))
                self._stream = fresh
            else:
                self._stream = BlendedReference(fresh, self._stream, t, max(spacing, dt))
        self.reference = self._stream
        if self._engage is not None:
            if t < self._engage.end:
                for engage in self._engages:
                    engage.new = self._stream
                    engage.u_ff = self._stream.u_ff
                self.reference = self._engage
            else:
                self._engages = []
