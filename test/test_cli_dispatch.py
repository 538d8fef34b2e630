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

"""``rectifier-gait``: every subcommand reaches its implementation; results and exit codes."""

import json

import pytest

from rectifier_ros import cli
from rectifier_ros.models.smr import closed_form
from rectifier_ros.scenarios import load_scenario


def _subparsers():
    parser = cli.build_parser()
    action = next(a for a in parser._actions if a.dest == 'command')
    return action.choices


def test_every_subcommand_names_a_callable_implementation():
    choices = _subparsers()
    assert {'plan', 'simulate', 'modes', 'basic', 'figures', 'batoid-report'} <= set(choices)
    for name, sub in choices.items():
        run = sub.get_default('run')
        assert callable(cli._implementation(run)), name


def test_plan_reports_the_closed_form_gait(capsys):
    # Lemma 4 (power): the refined global optimum is exact far below 1e-8 (relative).
    rc = cli.main(['plan', 'smr', '--json', '--compact'])
    out = json.loads(capsys.readouterr().out)
    p = load_scenario('smr').model_parameters
    expected = closed_form('power', out['speed_target'], p['friction'], p['actuator_loss'],
                           p['bearing_friction'])
    assert rc == 0 and out['status'] == 'ok'
    assert out['frequency'] == pytest.approx(expected['omega'], rel=1e-8)
    assert out['cost'] == pytest.approx(expected['cost'], rel=1e-8)


def test_invalid_input_exits_2_with_a_reason(capsys):
    assert cli.main(['plan', 'smr', '--set', 'mass=-1', '--json']) == 2
    captured = capsys.readouterr()
    assert json.loads(captured.out)['status'] == 'invalid'
    assert 'mass' in captured.err
    assert cli.main(['batoid-report', 'smr']) == 2
    assert 'not a batoid scenario' in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        cli.main(['plan'])
    assert exc.value.code == 2
