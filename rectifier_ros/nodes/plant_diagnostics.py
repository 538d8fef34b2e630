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
The level and message plant_sim reports on ``/diagnostics`` (its values: ``statistics``).

The most serious condition wins: a fault (ERROR: a state the plant could not recover
from), a recovery within the last report (WARN: the state was reset to the last finite
one), a refused stream (WARN: faster than the plant follows), dropped commands of
another model, other dropped commands, a released lockstep; else OK.
"""

from diagnostic_msgs.msg import DiagnosticStatus


def plant_status(fault, recovery, refusal, dropped, last_drop, lockstep_timeout):
    """
    Return ``(level, message)``.

    ``recovery`` is the message of a recovery since the last report (``''`` when none),
    ``refusal`` the stream's refusal (``''``), ``dropped`` the drop counters by reason,
    ``lockstep_timeout`` the lockstep's wall-time timeout when it released (else None).
    """
    if fault:
        return DiagnosticStatus.ERROR, fault
    if recovery:
        return DiagnosticStatus.WARN, recovery
    if refusal:
        return DiagnosticStatus.WARN, refusal
    if dropped.get('wrong_joint_count') or dropped.get('unknown_joint'):
        return DiagnosticStatus.WARN, f'joint_commands of another model dropped ({last_drop})'
    if sum(dropped.values()):
        return DiagnosticStatus.WARN, 'malformed commands dropped'
    if lockstep_timeout is not None:
        return DiagnosticStatus.WARN, (
            f'lockstep released: no command for {lockstep_timeout} s of wall time; '
            'stepping without commands until the next one')
    return DiagnosticStatus.OK, 'running'
