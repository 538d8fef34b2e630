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
rectifier_demo with the twist regulator on the nonlinear leech: speed and twist targets.

One executor on the plant's simulated clock in lockstep with the commands; the planner
plans in a worker thread, so the first periods of a step may still play the previous gait.
Settling is counted in whole played periods (maxima of the first joint's command) from
the end of the fade-in, or from the step's command.
"""

from pathlib import Path

import pytest

from test_demo_closed_loop import run_demo


def test_regulated_speed_within_2_percent_after_at_most_10_periods():
    out = run_demo('--periods', '6', '--out', '')
    assert out['regulated'] and out['regulator_state'] == 'regulating', out
    assert out['speed_achieved'] == pytest.approx(out['speed_target'], rel=0.02), out
    assert out['settle_periods'] is not None and out['settle_periods'] <= 10, out
    # The open loop swims at 0.77 of the target: the regulator's factor makes up for it.
    assert 1.25 < out['frequency_scale'] < 1.40, out
    assert out['regulator_saturated'] == 'no'


@pytest.mark.timeout(900)
def test_speed_steps_each_settle_within_2_percent_without_a_jump():
    out = run_demo('--periods', '2', '--transient-periods', '2', '--out', '',
                   '--speed-steps=-0.157,-0.10,-0.20', '--step-periods', '12', '--timeout',
                   '850', timeout=880)
    assert [s['speed_target'] for s in out['steps']] == [-0.157, -0.10, -0.20]
    for step in out['steps']:
        assert step['periods'] == 12, step
        assert step['speed_achieved'] == pytest.approx(step['speed_target'], rel=0.02), step
        assert step['settle_periods'] is not None and step['settle_periods'] <= 10, step
        # No jump: every command step is what the commanded velocities explain, to the
        # trapezoidal rule's O(dt^3) (2e-4 rad at 27 rad/s and 5 ms).
        assert step['max_joint_jump'] < 0.01 * step['max_joint_step'], step


@pytest.mark.timeout(900)
def test_twist_steps_straight_left_right(tmp_path):
    out = run_demo('--periods', '2', '--transient-periods', '2', '--out', '', '--twist-steps',
                   '0.157:0,0.157:0.5,0.157:-0.5,0.157:0', '--step-periods', '12',
                   '--plot', str(tmp_path), '--timeout', '850', timeout=880)
    for step in out['steps']:
        assert step['speed_achieved'] == pytest.approx(step['speed_target'], rel=0.03), step
        if step['yaw_rate_target']:
            assert step['yaw_rate_achieved'] == pytest.approx(step['yaw_rate_target'],
                                                              rel=0.05), step
        else:
            assert step['heading_drift_per_10_periods'] < 0.05, step
        assert step['settle_periods'] is not None and step['settle_periods'] <= 10, step
        assert step['max_joint_jump'] < 0.01 * step['max_joint_step'], step
    # Counter-clockwise is a positive yaw rate (REP 103).
    assert out['steps'][1]['yaw_rate_achieved'] > 0 > out['steps'][2]['yaw_rate_achieved']
    figure = Path(out['figures'][0])
    assert figure.is_file() and figure.stat().st_size > 10_000
