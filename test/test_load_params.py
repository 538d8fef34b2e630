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
Load: 100 parameter updates per second for 10 s while the oscillator streams.

``cpg_oscillator`` (100 Hz) and ``gait_planner`` run as separate processes on
config/leech.yaml (harness: faults_util.py; no plant: the oscillator's deadline is what
is measured; the planner at ``nice 10``, see PLANNER_NICE).  The test process sends
``set_parameters`` requests on a fixed 10 ms grid, alternating between the oscillator
(``amplitude_scale``, ``frequency_scale``) and the planner (``speed``, each accepted
value re-planned, rate-limited and coalesced by the planner), about 10 % of them
invalid: out of the declared range (rejected by rclpy), or accepted by the range but
not by the node (``frequency_scale`` leaving fewer than 4
commands per period; ``speed`` 0).  Checked:

* every request answered; each one accepted exactly when it is valid, every rejection
  with a reason; afterwards each parameter holds the last accepted value and the nodes
  act on it (the planner plans the last speed, the oscillator targets the last gait's
  frequency times the last ``frequency_scale``);
* the stream during the load: rate >= 95 % of 100 Hz (the benchmark's bound), no stamp
  gap above 0.4 s, no NaN, and no joint beyond the largest planned amplitude times the
  largest accepted ``amplitude_scale`` (the CPG's critically damped states stay inside
  the hull of their targets, so random target changes cannot overshoot);
* no plan failure, no crash, clean SIGTERM; the oscillator's RSS growth is printed.

``RECTIFIER_LOAD_RATE`` / ``RECTIFIER_LOAD_SECONDS`` / ``RECTIFIER_LOAD_PLANNER_NICE``
change the load (longer or heavier runs); the defaults are the suite's.
"""

import os
import random
import re
import signal
import time

from faults_util import (gait_of, GAP_BOUND, MIN_RATE_HZ, OSCILLATOR_PARAMS, report,
                         stream_figures, TRANSITION, wait_for)
import numpy as np
import psutil
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import qos_profile_parameters
from rectifier_ros.testing.processes import START_TIMEOUT

RATE = float(os.environ.get('RECTIFIER_LOAD_RATE', '100'))
SECONDS = float(os.environ.get('RECTIFIER_LOAD_SECONDS', '10'))
#: The planner is a background solver: run it at a lower priority than the 100 Hz stream,
#: as a deployment would (``nice``).  At equal priority on two shared cores the planner's
#: work (a model build per accepted speed, a re-plan every 0.2 s) costs the oscillator a
#: few per cent of its ticks, which brings the rate to the 95 % bound (bench/RESULTS.md).
PLANNER_NICE = int(os.environ.get('RECTIFIER_LOAD_PLANNER_NICE', '10'))
#: Ticks per period the oscillator needs (cpg_oscillator.MIN_TICKS_PER_PERIOD) at 100 Hz.
TOP_OMEGA = 2 * np.pi * OSCILLATOR_PARAMS['rate_hz'] / 4


def draw_update(rng, k):
    """Return ``(node, name, value, valid)`` of the ``k``-th update."""
    bad = rng.random() < 0.1
    if k % 2:
        if bad:
            return 'gait_planner', 'speed', rng.choice([0.0, 150.0, -150.0]), False
        return 'gait_planner', 'speed', rng.uniform(-0.2, -0.12), True
    if (k // 2) % 2:
        if bad:
            return 'cpg_oscillator', 'amplitude_scale', rng.choice([-0.1, 5.5]), False
        return 'cpg_oscillator', 'amplitude_scale', rng.uniform(0.5, 1.5), True
    if bad:
        # 25: outside the declared range [0.05, 20]; 12: in range, but the leech gaits
        # (17.3-27.5 rad/s over these speeds) x 12 exceed 2 pi 100 / 4 rad/s.
        return 'cpg_oscillator', 'frequency_scale', rng.choice([25.0, 12.0]), False
    return 'cpg_oscillator', 'frequency_scale', rng.uniform(0.7, 1.4), True


def get_parameter(m, node, name):
    """Read one parameter of ``node`` through its get_parameters service."""
    response = m.call(GetParameters, f'{node}/get_parameters', GetParameters.Request(
        names=[name]))
    return parameter_value_to_python(response.values[0])


def test_hundred_parameter_updates_per_second_while_streaming(loop):
    m = loop.monitor
    osc = loop.start('cpg_oscillator')
    loop.start('gait_planner', nice=PLANNER_NICE)
    loop.wait(lambda: m.gaits and len(m.commands), START_TIMEOUT, 'the gait and commands')
    loop.settle(TRANSITION + 1.0)
    # The parameter services' own depth (rclpy's parameter clients use it too): with the
    # services' default depth of 10 the client's reader drops answers that arrive in a burst
    # faster than the monitor thread takes them, and those calls never complete.
    clients = {name: m.node.create_client(SetParameters, f'{name}/set_parameters',
                                          qos_profile=qos_profile_parameters)
               for name in ('cpg_oscillator', 'gait_planner')}
    loop.wait(lambda: all(c.service_is_ready() for c in clients.values()), START_TIMEOUT,
              'the parameter services')
    rss0 = psutil.Process(osc.proc.pid).memory_info().rss
    rng = random.Random(6)
    sent = []
    count = int(RATE * SECONDS)
    t0 = time.monotonic()
    for k in range(count):
        delay = t0 + k / RATE - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        node, name, value, valid = draw_update(rng, k)
        request = SetParameters.Request(
            parameters=[Parameter(name, value=float(value)).to_parameter_msg()])
        sent.append((node, name, value, valid, clients[node].call_async(request)))
    t1 = time.monotonic()
    loop.check_alive()
    # 120 s: on a machine loaded by other test runs the answers can take over 60 s.
    wait_for(lambda: all(f.done() for *_, f in sent), 120.0, 'every parameter answer')
    t_answered = time.monotonic() - t1
    rss1 = psutil.Process(osc.proc.pid).memory_info().rss

    wrong = []
    for node, name, value, valid, future in sent:
        result = future.result().results[0]
        if result.successful != valid or (not result.successful and not result.reason):
            wrong.append((node, name, value, valid, result.successful, result.reason))
    assert not wrong, wrong[:10]
    reasons = sorted({re.sub(r'-?[0-9][0-9.e+-]*', '#', f.result().results[0].reason)
                      for *_, f in sent if not f.result().results[0].successful})

    # Nothing lost: the last accepted value of each parameter holds and is acted on.
    last = {}
    for node, name, value, valid, _ in sent:
        if valid:
            last[(node, name)] = value
    for (node, name), value in last.items():
        assert get_parameter(m, node, name) == value, (node, name)
    speed = last[('gait_planner', 'speed')]
    planner = loop.wait(lambda: (d := m.last_diagnostics('gait_planner', t1)) and float(
        d['speed_target']) == speed and d, 20.0, 'the plan of the last speed')
    assert planner['plan_failures'] == '0' and planner['last_outcome'] == 'ok', planner
    scale = last[('cpg_oscillator', 'frequency_scale')]

    def targets_last_gait():
        d = m.last_diagnostics('cpg_oscillator', time.monotonic() - 1.0)
        omega = gait_of(m.gaits[-1][1]).omega
        return d and abs(float(d['target_frequency']) - omega * scale) <= 1e-9 * omega
    loop.wait(targets_last_gait, 20.0, 'the oscillator on the last gait and scale')

    rows = m.commands.between(t0, t1)
    fig = stream_figures(rows)
    _, positions = np.array([r[1] for r in rows]), np.array([r[2] for r in rows])
    amp_scale = max(v for n, p, v, ok, _ in sent if ok and p == 'amplitude_scale')
    amp_scale = max(amp_scale, 1.0)
    gaits = [gait_of(msg) for _, msg in list(m.gaits)]
    # The validity drawn for frequency_scale holds for every gait planned meanwhile.
    assert all(g.omega * 1.4 < TOP_OMEGA < g.omega * 12.0 for g in gaits)
    envelope = amp_scale * max(np.abs(g.phi_hat).max() for g in gaits)
    offsets = max(np.abs(g.offset).max() for g in gaits)
    peak = float(np.abs(positions).max())
    osc_diag = m.last_diagnostics('cpg_oscillator')
    for name in ('gait_planner', 'cpg_oscillator'):
        loop.stop(name, signal.SIGTERM)
    report('load_params', updates=count, seconds=t1 - t0, answered_after_s=t_answered,
           accepted=sum(ok for *_, ok, _ in sent), rejected=sum(not ok for *_, ok, _ in sent),
           rejection_reasons=reasons, stream=fig, gaits_received=len(gaits),
           peak_position=peak, envelope=envelope + offsets,
           oscillator_period_p99_ms=float(osc_diag['period_p99_ms']),
           oscillator_rss_growth_kib=(rss1 - rss0) / 1024)
    assert fig['finite'], 'NaN or Inf in the commands'
    assert fig['rate_hz'] >= MIN_RATE_HZ, fig
    assert fig['max_gap'] <= GAP_BOUND, fig
    assert fig['count'] >= MIN_RATE_HZ * (t1 - t0) * 0.98, fig
    assert peak <= (envelope + offsets) * (1 + 1e-9), (peak, envelope)
