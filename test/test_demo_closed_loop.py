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

"""The closed loop of the three nodes: planner -> oscillator -> plant, measured on odom."""

import json
import os
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
from rectifier_ros.testing import dds
from rectifier_ros.testing.load import Load

ROOT = Path(__file__).resolve().parents[1]


def run_demo(*args, timeout=240):
    env = dds.keep_local(dict(os.environ))
    env['PYTHONPATH'] = str(ROOT) + os.pathsep + env.get('PYTHONPATH', '')
    proc = subprocess.run([sys.executable, '-m', 'rectifier_ros.nodes.demo', '--json', *args],
                          capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert 'Traceback' not in proc.stderr
    return json.loads(proc.stdout)


PERIODS = 12


@pytest.fixture(scope='module')
def one_executor(tmp_path_factory):
    """Run the demo's bilinear closed loop in one executor (figures written)."""
    out_dir = tmp_path_factory.mktemp('demo_one_executor')
    return run_demo('--dynamics', 'bilinear', '--periods', str(PERIODS), '--out', str(out_dir))


@pytest.mark.parametrize('processes', [False, True])
def test_bilinear_closed_loop_reaches_planned_speed(processes, one_executor):
    """
    One executor, or three processes (as ros2 run starts them) under a CPU hog: within 5 %.

    5 % covers the averaging error of (3.3)-(4.10) (the offline bilinear
    simulation is 0.9 % fast) plus the servo's tracking and command latency.
    Both run on the plant's simulated clock in lockstep with the commands
    (core/lockstep.py), so every period of the window is undisturbed by
    construction: no stamp gap in the command or odometry stream, no wait for
    a command that ran out of its wall-time bound in the window.  The three processes then
    move as the one executor does, to 1 % (the README's multi-process
    simulated-time recipe), with a busy loop on one of the two cores
    meanwhile.  The heading is unactuated and unstable at this speed
    (+11.7 1/s); on the simulated clock the lateral speed is repeatable and
    bounded by 15 % of the target.
    """
    if processes:
        with Load(cpu_core=0) as load:
            out = run_demo('--dynamics', 'bilinear', '--periods', str(PERIODS), '--out', '',
                           '--processes')
            assert load.alive, 'the CPU hog ended before the run'
    else:
        out = one_executor
    assert out['processes'] is processes
    assert out['scenario'] == 'leech' and out['objective'] == 'power'
    assert out['frequency'] == pytest.approx(20.51, abs=0.05)     # body form (docs/ros.md)
    assert out['window'][1] - out['window'][0] == pytest.approx(PERIODS * out['period'])
    report = {k: out[k] for k in ('speed_achieved', 'speed_target', 'lateral_speed_achieved',
                                  'periods_disturbed', 'stalled_time', 'stream_gap_max',
                                  'lockstep', 'lockstep_timeouts_in_window', 'wall_time')}
    assert out['clock'].startswith('simulated')
    assert out['periods_undisturbed'] == PERIODS and not out['periods_disturbed'], report
    assert out['stalled_time'] == 0.0, report
    assert out['lockstep_timeouts_in_window'] == 0, report
    assert out['lockstep']['lockstep_waits'] > 0, report
    assert out['speed_achieved'] == pytest.approx(out['speed_target'], rel=0.05), report
    assert abs(out['lateral_speed_achieved']) < 0.15 * abs(out['speed_target']), report
    if processes:
        assert out['speed_achieved'] == pytest.approx(one_executor['speed_achieved'],
                                                      rel=0.01), report
    print('closed loop figures', json.dumps(report))
    for path in out['figures']:
        assert Path(path).is_file() and Path(path).stat().st_size > 10_000


def test_stalled_time_counts_gaps_of_the_window_only():
    from rectifier_ros.nodes.demo import stalled_time
    stamps = np.arange(0.0, 2.0, 0.005)
    arrival = stamps + 0.001
    arrival[200:] += 0.2                 # a 0.2 s stall at t = 1 s
    times = np.column_stack((stamps, arrival))
    lost, longest = stalled_time(times, 0.5, 1.5, 0.005)
    assert lost == pytest.approx(0.2 + 0.005 - 0.015)
    assert longest == pytest.approx(0.205)
    assert stalled_time(times, 0.0, 0.9, 0.005) == (pytest.approx(0.0), pytest.approx(0.005))
    # No message in the window: all of it stood still.
    assert stalled_time(times, 5.0, 6.0, 0.005) == (1.0, 1.0)


def test_a_gap_disturbs_its_period_and_the_re_engage_after_it():
    from rectifier_ros.nodes.demo import stream_gaps, undisturbed_speed
    stamps = np.arange(0.0, 3.0, 0.005)
    arrival = stamps + 0.001
    arrival[300:] += 0.1                 # a 0.1 s stall after the message stamped 1.495 s
    gaps = stream_gaps(np.column_stack((stamps, arrival)), 0.0, 2.0, 0.005)
    assert gaps.shape == (1, 2) and gaps[0] == pytest.approx([1.495, 0.105])
    # Travel at 0.2 m/s, except that the stall halts it for 0.2 s (the hold and re-engage).
    t = np.arange(0.0, 3.0, 0.001)
    x = 0.2 * (t - np.clip(t - 1.495, 0.0, 0.2))
    samples = np.column_stack((t, x, 0 * t))
    speed, n, hit = undisturbed_speed(samples, 0.0, 0.25, 8, gaps)
    # [1.495, 1.495 + 2 x 0.105 + 0.25] touches periods 5 (1.25-1.5) to 7 (1.75-2.0).
    assert hit == [5, 6, 7] and n == 5
    assert speed == pytest.approx(0.2, rel=1e-9)
    assert undisturbed_speed(samples, 0.0, 0.25, 8, ())[1:] == (8, [])
    assert np.isnan(undisturbed_speed(samples, 0.0, 0.25, 1, [[0.0, 1.0]])[0])


def test_nonlinear_closed_loop_in_expected_band(tmp_path):
    """
    The full nonlinear chain, open loop, swims slower than the bilinear prediction (3.2.2).

    The band is the offline prescribed-shape nonlinear simulation (-0.121 m/s,
    77 % of the target) +- 5 %: the nonlinearity, not the ROS loop, sets it.
    """
    out = run_demo('--periods', '8', '--out', '', '--no-regulate')
    assert out['dynamics'] == 'nonlinear'
    ratio = out['speed_achieved'] / out['speed_target']
    assert 0.72 < ratio < 0.82, out
    assert out['speed_bilinear_simulation'] == pytest.approx(out['speed_target'], rel=0.02)
