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

"""plant_sim's /diagnostics level and message: the most serious condition wins."""

from diagnostic_msgs.msg import DiagnosticStatus

from rectifier_ros.nodes.plant_diagnostics import plant_status

CLEAN = {'fault': '', 'recovery': '', 'refusal': '', 'last_drop': '', 'lockstep_timeout': None,
         'dropped': {'non_finite': 0, 'unknown_joint': 0, 'wrong_joint_count': 0}}


def status(**changes):
    return plant_status(**{**CLEAN, **changes})


def test_running_when_nothing_is_wrong():
    assert status() == (DiagnosticStatus.OK, 'running')


def test_each_condition_alone_and_the_order_of_seriousness():
    fault = 'state not finite after a reset'
    assert status(fault=fault, recovery='reset', refusal='too fast') == (
        DiagnosticStatus.ERROR, fault)
    assert status(recovery='reset to the last finite state', refusal='too fast') == (
        DiagnosticStatus.WARN, 'reset to the last finite state')
    assert status(refusal='stream at 120 rad/s', lockstep_timeout=2.0) == (
        DiagnosticStatus.WARN, 'stream at 120 rad/s')
    other_model = status(dropped={**CLEAN['dropped'], 'wrong_joint_count': 3,
                                  'non_finite': 1}, last_drop='35 joints, expected 17')
    assert other_model == (DiagnosticStatus.WARN,
                           'joint_commands of another model dropped (35 joints, expected 17)')
    assert status(dropped={**CLEAN['dropped'], 'non_finite': 1}) == (
        DiagnosticStatus.WARN, 'malformed commands dropped')
    level, message = status(lockstep_timeout=2.0)
    assert level == DiagnosticStatus.WARN and message.startswith(
        'lockstep released: no command for 2.0 s of wall time')
