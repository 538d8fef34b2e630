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
What the ``gait_planner`` reports on ``/diagnostics``: level, message and key/value pairs.

* the counters (plans, failures, superseded plans, cmd_vel ignored / rejected, ...);
* the last plan attempt: ``last_outcome``, ``last_trigger``, ``last_reason``,
  ``solve_time`` and, if it refined, ``last_<field>`` for the refinement's figures;
* the latched gait: ``frequency``, ``period``, ``speed_target``, ``yaw_rate_target``
  (model axes), ``cost``, the plan's fields of :data:`LATCHED_KEYS` and the REP 103
  ``gait_target_*`` twist it was planned for;
* the parameters ``speed_parameter``, ``yaw_rate_parameter``, ``refine`` and the
  worker's state ``planning`` (``idle``, ``running`` or ``waiting``).
"""

from diagnostic_msgs.msg import DiagnosticStatus

from .plan_job import REFINE_FIELDS

#: Fields of the latched gait's plan repeated on /diagnostics.
LATCHED_KEYS = ('speed_predicted', 'yaw_rate_predicted', 'curvature', 'frame', 'refine',
                'speed_nonlinear', 'cost_bilinear_optimum', 'cost_speed_corrected',
                'refine_iterations', 'refine_time')


def latched_fields(summary, twist):
    """Return the diagnostics fields of a published plan (its summary, its REP 103 twist)."""
    fields = {k: summary[k] for k in LATCHED_KEYS if k in summary}
    fields.update(gait_target_linear_x=twist[0], gait_target_linear_y=twist[1],
                  gait_target_angular_z=twist[2])
    return fields


def diagnostic_status(counts, last, gait, target, latched, parameters, family, state):
    """
    Return ``(level, message, values)`` of the planner's status.

    ``last`` is the last :class:`~rectifier_ros.core.plan_worker.PlanOutcome` (or None),
    ``gait`` the latched gait (or None), ``target`` its ``(speed, yaw_rate)``,
    ``latched`` its :func:`latched_fields`, ``parameters`` the node's values,
    ``state`` the worker's.
    """
    values = dict(counts)
    if last is None:
        level, message = DiagnosticStatus.OK, 'no plan yet'
    else:
        p = last.payload
        values.update(last_outcome=last.status, last_trigger=p.get('trigger'),
                      last_reason=p.get('message', ''), solve_time=p.get('solve_time'))
        values.update({f'last_{k}': p[k] for k in REFINE_FIELDS if k in p})
        if last.ok:
            level, message = DiagnosticStatus.OK, 'gait published'
        elif gait is not None:
            level = DiagnosticStatus.WARN
            message = f'last plan {last.status}; previous gait still latched'
        else:
            level, message = DiagnosticStatus.ERROR, f'last plan {last.status}; no gait'
    if gait is not None:
        values.update(frequency=gait.omega, period=gait.period, speed_target=target[0],
                      yaw_rate_target=target[1], cost=gait.cost)
        values.update(latched)
    values.update(model=family, speed_parameter=parameters['speed'],
                  yaw_rate_parameter=parameters['yaw_rate'], refine=parameters['refine'],
                  planning=state)
    return level, message, values
