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
The three nodes in separate processes at the fast leech gaits, started and reset repeatedly.

The new user's trial: config/leech.yaml with ``speed: -0.4`` / ``-0.5`` (53-67 rad/s,
0.50 rad), the nonlinear plant in shape mode on the wall clock, the oscillator playing
the planned gait open loop (faults_util's defaults). With the speed regulator on, the
stream runs at ~1.3x these frequencies (85-90 rad/s), and on a starved machine the
plant's joints can overshoot it (docs/reliability.md, "Known failures and limits":
open).  The oscillator and the planner come up first and stream at full speed; the plant
then starts (joining the stream at full speed), runs, is reset under the stream, runs on,
and stops; three times.  Every
run: odometry keeps coming (no gap over 0.5 s), the plant's diagnostics report no fault,
no recovery from a non-finite state and no refusal, and its joints stay within the
stream's range.  Multi-process and load-sensitive: run alone.
"""

import math
import signal
import time

from faults_util import Loop, report
import numpy as np
import pytest
from rectifier_ros.testing.processes import START_TIMEOUT
from std_srvs.srv import Trigger

#: Longest odometry gap accepted (s, wall): the plant publishes at 100 Hz.
MAX_GAP = 0.5


def odometry_gaps(rows, t0, t1):
    """Return the longest gap between odometry receipts in [t0, t1] (edges included)."""
    recv = [r[0] for r in rows if t0 <= r[0] <= t1]
    if not recv:
        return math.inf
    return max(np.diff([t0] + recv + [t1]))


def plant_status(loop, since):
    def last():
        d = loop.monitor.last_diagnostics('plant_sim', since)
        return d if d is not None and float(d['time']) > 0.5 else None
    return loop.wait(last, 30.0, 'a /diagnostics status of plant_sim')


@pytest.mark.parametrize('speeds', [(-0.4, -0.5, -0.5)])
def test_plant_started_and_reset_under_fast_gaits_stays_finite(speeds):
    for k, speed in enumerate(speeds):
        loop = Loop()
        m = loop.monitor
        try:
            loop.start('cpg_oscillator')
            loop.start('gait_planner', speed=speed)
            loop.wait(lambda: m.gaits, START_TIMEOUT, 'the latched gait')
            loop.wait(lambda: len(m.commands) > 150, START_TIMEOUT, 'the stream at full speed')
            amp = max(float(np.abs(r[2]).max()) for r in m.commands.rows[-100:])
            assert amp > 0.45, amp
            loop.start('plant_sim', dynamics='nonlinear')
            loop.wait(lambda: len(m.odom) > 10, START_TIMEOUT, 'odometry')
            t_start = m.odom[0][0]
            loop.settle(3.0)
            t_reset = time.monotonic()
            assert m.call(Trigger, 'plant_sim/reset', Trigger.Request()).success
            loop.settle(2.0)
            t_end = time.monotonic()
            diag = plant_status(loop, t_end - 1.0)
            assert diag['fault'] == '', diag
            assert int(diag['commands_recoveries']) == 0, diag['last_recovery']
            assert diag['stream_refusal'] == '', diag
            assert int(diag['commands_resets']) == 1, diag
            gap = odometry_gaps(m.odom, t_start, t_end)
            assert gap < MAX_GAP, (k, speed, gap)
            states = np.array([r[2] for r in m.states.rows if r[0] >= t_start])
            assert np.all(np.isfinite(states))
            report('test_plant_fast_gait_process', run=k, speed=speed,
                   joint_range=np.abs(states).max(), stream_amplitude=amp,
                   ratio=np.abs(states).max() / amp,
                   stream_frequency=float(diag['stream_frequency']),
                   overruns=int(diag['commands_overruns']),
                   time_lost=float(diag['time_lost_to_overruns']))
            assert np.abs(states).max() < 1.3 * amp, (k, speed, np.abs(states).max())
            odom = np.array([r[2:] for r in m.odom if r[0] >= t_start])
            assert np.all(np.isfinite(odom))
            assert odometry_gaps(m.odom, t_reset, t_end) < MAX_GAP
            for name in ('plant_sim', 'cpg_oscillator', 'gait_planner'):
                loop.stop(name, signal.SIGINT)
        finally:
            loop.close()
