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
Lockstep of a plant that owns the clock with the commands it follows (no ROS).

A plant publishing ``/clock`` as fast as it integrates (``real_time_factor``
0) would outrun a controller in another process: the controller's timers
fire on that clock, so its commands arrive later and later in simulated time
the faster the plant runs and the more loaded the machine is.  In lockstep
the plant starts a publish interval at integrator time :math:`t` only while

.. math::  t < s + k\,\hat\Delta - \tfrac12\,dt

where :math:`s` is the newest command's time (its stamp, on the plant's
clock), :math:`\hat\Delta` the stream's command interval (the smallest
spacing of the last :data:`SPACINGS` command times) and :math:`k \ge 1` the
lead.  Otherwise it waits: the stepping tick returns and is retried when a
command arrives, for at most ``timeout`` seconds of wall time; then it steps
on without commands (released) until the next command arrives.

No deadlock: a controller on the plant's clock whose timer fired at
:math:`s` fires again at its next period, at most :math:`\Delta` later; until
then :math:`t < s + \Delta \le s + k\hat\Delta` when :math:`\hat\Delta =
\Delta` (its period is a whole number of publish intervals, so it fires on a
published clock value), so the plant can always publish the clock the
controller waits for.  With :math:`k = 1` and the command interval equal to
the publish interval the plant steps exactly one interval per command: the
command for time :math:`s` is in before the plant steps past :math:`s`,
whatever the machine's load.

Free running (as fast as the plant integrates, the clock still published so
that the controller's timers fire) while no stamped stream is in force: at
start-up, until two commands have given the interval; after the command
timeout or a reset; and after a wait ran out (the controller stalled, died or
lowered its rate; the spacings are forgotten then).  Commands whose stamps
are not on the plant's clock (zero, or further than the stream's skew bound)
do not drive the lockstep.
"""

#: Number of recent command spacings whose minimum is the command interval.
SPACINGS = 8


class Lockstep:
    """
    The lockstep rule (module docstring) and its counters.

    Parameters
    ----------
    lead : float
        :math:`k`, in command intervals (at least 1).
    timeout : float
        Longest wait for a command (wall s), then step on without commands.
    dt : float
        Integrator step (s): the tolerance of the comparison is half of it.
    max_interval : float
        Spacings longer than this (s) are not a command interval (the command
        timeout: the stream had stopped).

    """

    def __init__(self, lead=1.0, timeout=5.0, dt=1e-3, max_interval=0.5):
        """Configure the rule (see the class docstring); no stream yet."""
        self.configure(lead, timeout, dt, max_interval)
        self.waits = 0
        self.timeouts = 0
        self.wall_waited = 0.0
        self.longest_wait = 0.0
        #: The interval in force when the last wait ran out (s).
        self.last_interval = 0.0
        self.clear()

    def configure(self, lead, timeout, dt, max_interval):
        """Change the settings; the stream's state is kept."""
        self.lead, self.timeout = max(1.0, float(lead)), float(timeout)
        self.dt, self.max_interval = float(dt), float(max_interval)

    def clear(self):
        """Forget the stream (start-up, reset, timeout): free running until two commands."""
        self.newest = None
        self._spacings = []
        self.waiting_since = None
        self.released = False

    @property
    def interval(self):
        """Return the command interval in seconds, or None while it is unknown."""
        return min(self._spacings) if self._spacings else None

    @property
    def limit(self):
        """Return the time the plant may not start a publish interval at (None: free)."""
        if self.newest is None or not self._spacings or self.released:
            return None
        return self.newest + self.lead * self.interval

    def command(self, t_c):
        """Take in the time ``t_c`` (integrator s) of a command stamped on the plant's clock."""
        t_c = float(t_c)
        if self.newest is not None and t_c < self.newest - 0.5 * self.dt:
            self.clear()                  # the clock went back (a reset): a new stream
        if self.newest is not None and t_c > self.newest + 0.5 * self.dt:
            spacing = t_c - self.newest
            if spacing <= self.max_interval:
                self._spacings = (self._spacings + [spacing])[-SPACINGS:]
        if self.newest is None or t_c > self.newest:
            self.newest = t_c
        self.released = False

    def allows(self, t, wall, active=True):
        """
        Return whether the plant at integrator time ``t`` may start a publish interval.

        ``wall`` is the wall clock (s) and ``active`` whether a command is in
        force (a stream that timed out is forgotten).  A wait longer than
        ``timeout`` releases the plant (counted in :attr:`timeouts`).
        """
        if not active and self.newest is not None:
            self.clear()
        limit = self.limit
        if limit is None or t < limit - 0.5 * self.dt:
            self._end_wait(wall)
            return True
        if self.waiting_since is None:
            self.waiting_since = float(wall)
            self.waits += 1
            return False
        if wall - self.waiting_since <= self.timeout:
            return False
        self.timeouts += 1
        self.last_interval = self.interval
        self._end_wait(wall)
        self._spacings = []
        self.released = True
        return True

    @property
    def waiting(self):
        """Whether the plant is waiting for a command."""
        return self.waiting_since is not None

    def _end_wait(self, wall):
        if self.waiting_since is not None:
            waited = max(float(wall) - self.waiting_since, 0.0)
            self.wall_waited += waited
            self.longest_wait = max(self.longest_wait, waited)
            self.waiting_since = None

    @property
    def state(self):
        """Return the state: free (no stream), released (a wait ran out), waiting, lockstep."""
        if self.released:
            return 'released'
        if self.limit is None:
            return 'free'
        return 'waiting' if self.waiting else 'lockstep'

    def statistics(self):
        """JSON-able state and counters (what /diagnostics reports)."""
        return {'lockstep_state': self.state, 'lockstep_waits': self.waits,
                'lockstep_timeouts': self.timeouts, 'lockstep_wall_waited': self.wall_waited,
                'lockstep_longest_wait': self.longest_wait,
                'lockstep_interval': self.interval or 0.0}
