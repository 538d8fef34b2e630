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
What the demo measures on the streams: average speeds, and the gaps of a stream.

Used by :mod:`.demo` (which the tests import them from).
"""

import numpy as np


def average_speed(samples, t_start, t_end):
    """Average velocity (x, y) between two times from the recorded positions."""
    arr = np.asarray(samples)
    t = arr[:, 0]
    x = np.interp([t_start, t_end], t, arr[:, 1])
    y = np.interp([t_start, t_end], t, arr[:, 2])
    dt = t_end - t_start
    return (x[1] - x[0]) / dt, (y[1] - y[0]) / dt


def stream_gaps(times, t_start, t_end, interval, slack=3.0):
    """
    Return the gaps of a stream between two stamps: (stamp before the gap, length), (k, 2).

    ``times`` are (stamp, arrival) pairs in arrival order.  Over the messages
    stamped in ``[t_start, t_end]``, a gap is a pause between two arrivals
    longer than ``slack`` times the nominal ``interval``.  On the wall clock a
    stalled node (oscillator or plant descheduled, or DDS delivery held up)
    shows as such a gap whichever clock its stamps follow: a plant catching up
    publishes late.  On simulated time pass (stamp, stamp) pairs: a gap is then
    simulated time the plant stepped without a command (or did not publish).
    No message in the window is one gap over all of it.
    """
    arr = np.asarray(times, dtype=float).reshape(-1, 2)
    inside = arr[(arr[:, 0] >= t_start) & (arr[:, 0] <= t_end)]
    if inside.shape[0] < 2:
        return np.array([[t_start, t_end - t_start]])
    pause = np.diff(inside[:, 1])
    long_ = pause > slack * interval
    return np.column_stack((inside[:-1, 0][long_], pause[long_]))


def stalled_time(times, t_start, t_end, interval, slack=3.0):
    """Return the time a stream stood still in a window (gap excess) and its longest pause."""
    arr = np.asarray(times, dtype=float).reshape(-1, 2)
    inside = arr[(arr[:, 0] >= t_start) & (arr[:, 0] <= t_end), 1]
    if inside.size < 2:
        return float(t_end - t_start), float(t_end - t_start)
    gaps = stream_gaps(times, t_start, t_end, interval, slack)
    return (float(np.sum(gaps[:, 1] - slack * interval)),
            float(np.max(np.diff(inside), initial=0.0)))


def undisturbed_speed(samples, t_start, period, periods, gaps):
    """
    Average x speed over the whole periods of a window that no stream gap disturbed.

    A gap of length g stamped at s disturbs [s, s + 2 g + period]: the plant holds
    its shape through the pause, then engages the resumed stream over as long again
    (a stalled oscillator costs about twice its stall in travel, measured).  Returns
    (speed, number of undisturbed periods, indices of the disturbed ones); the
    speed is nan when every period was disturbed.
    """
    arr = np.asarray(samples)
    edges = t_start + period * np.arange(periods + 1)
    x = np.interp(edges, arr[:, 0], arr[:, 1])
    gaps = np.asarray(gaps, dtype=float).reshape(-1, 2)
    lo, hi = gaps[:, 0], gaps[:, 0] + 2.0 * gaps[:, 1] + period
    hit = [bool(np.any((lo < edges[k + 1]) & (hi > edges[k]))) for k in range(periods)]
    keep = ~np.array(hit, dtype=bool)
    n = int(np.sum(keep))
    speed = float(np.sum(np.diff(x)[keep]) / (n * period)) if n else float('nan')
    return speed, n, [k for k in range(periods) if hit[k]]
