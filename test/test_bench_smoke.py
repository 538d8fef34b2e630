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
Smoke test of the benchmark suite: ``bench/suite.py --quick`` runs and writes its JSON.

Only that it runs end to end (planner, plant, service, stream and memory
sections, node processes started and stopped) and that the report is well
formed with the expected keys: no timing is asserted (the machine is shared).
"""

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SECTIONS = ('planner', 'plant', 'service', 'stream', 'memory')


@pytest.fixture(scope='module')
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp('bench') / 'quick.json'
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([ROOT] + [p for p in env.get('PYTHONPATH', '').split(
        os.pathsep) if p])
    proc = subprocess.run([sys.executable, os.path.join(ROOT, 'bench', 'suite.py'), '--quick',
                           '--out', str(out)], env=env, cwd=ROOT, capture_output=True,
                          text=True, timeout=240)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert f'JSON written to {out}' in proc.stdout
    with open(out) as f:
        return json.load(f)


def test_report_has_every_section_without_errors(report):
    assert report['quick'] is True
    assert report['failed_sections'] == []
    for name in SECTIONS:
        assert name in report['sections'], name
        assert 'error' not in report['sections'][name], report['sections'][name]
    for key in ('platform', 'cpus', 'load_average', 'numpy', 'ros_domain_id'):
        assert key in report['machine']
    assert len(report['machine_end']['load_average']) == 3


def test_sections_carry_their_figures(report):
    s = report['sections']
    cases = {c['case']: c for c in s['planner']['extra']['cases']}
    assert {'leech/power', 'random_36/power'} <= set(cases)
    for c in cases.values():
        assert c['status'] == 'ok' and c['global_search_s'] > 0 and c['frequency_evaluations']
    plant = {r['dynamics']: r for r in s['plant']['in_process']}
    assert set(plant) == {'nonlinear', 'bilinear'}
    for r in plant.values():
        assert r['n'] == 18 and r['rhs_numpy_us'] > 0 and r['step_numpy_us'] > 0
    svc = s['service']
    assert svc['failures'] == 0 and svc['latency_ms']['count'] == 20
    assert {'p50', 'p99', 'max'} <= set(svc['latency_ms'])
    assert svc['throughput_sequential_per_s'] > 0 and svc['peak_rss_mb'] > 0
    results = {r['executor']: r for r in s['stream']['results']}
    assert set(results) == {'events', 'single'}
    for r in results.values():
        assert r['rate_hz_nominal'] == 500 and r['messages'] > 10
        for key in ('rate_hz', 'period_p50_ms', 'period_p99_ms', 'period_max_ms',
                    'latency_p50_ms', 'latency_p99_ms', 'over_1_5x_fraction',
                    'cpu_share_oscillator', 'cpu_share_plant'):
            assert isinstance(r[key], float), key
    assert s['stream']['best_executor'] in ('events', 'single')
    assert {'gait_planner', 'plant_sim', 'cpg_oscillator_events'} <= set(s['memory'])


def test_targets_are_rows_with_a_verdict(report):
    rows = report['targets']
    assert rows
    for row in rows:
        assert set(row) == {'target', 'limit', 'measured', 'unit', 'met', 'note'}
        assert row['met'] in (True, False, None)
    names = ' '.join(r['target'] for r in rows)
    for part in ('leech global search', 'plan_gait', 'oscillator 500 Hz', 'peak RSS',
                 'plant'):
        assert part in names, part
