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
The ``--refine`` option of ``rectifier-gait plan`` and ``simulate``.

``--refine nonlinear`` refines the scenario's bilinear optimum on its
nonlinear link chain (:func:`.refine.refine_gait`, with the scenario's planner
as the re-planned baseline).  The JSON then carries the refined gait's fields
and ``refine``, ``speed_nonlinear``, ``cost_bilinear_optimum``,
``cost_speed_corrected``, ``cost`` (the refined gait's, on the nonlinear
motion), ``refine_iterations``, ``refine_time`` and the full figures under
``refinement``.  A subcommand calls :func:`add_argument` on its parser,
:func:`from_args` after planning and :func:`apply` on its payload, and exits
by the payload's ``status``.  A refinement that fails sets ``status`` to
``refine_failed`` with its message and keeps the bilinear gait's fields; a
plan without an optimum (``boundary``, ...) keeps its status and is not refined.
"""

from ..core.errors import RectifierValueError
from ..refine.refine import refine_gait, RefineResult

#: ``status`` of a payload whose refinement failed (the bilinear result stays).
REFINE_FAILED = 'refine_failed'


def from_args(args, scenario, result):
    """Return the RefineResult that ``args.refine`` asks for (None for ``none``)."""
    if getattr(args, 'refine', 'none') == 'none':
        return None
    return refine_scenario(scenario, result)


def refine_scenario(scenario, result):
    """Refine the bilinear optimum ``result.gait`` of a scenario; return a RefineResult."""
    if result.status != 'ok' or result.gait is None:
        return RefineResult('skipped', f'no bilinear optimum to refine (status {result.status})',
                            bilinear=result.gait)
    plant = scenario.bundle.nonlinear
    if plant is None or not hasattr(plant, 'chain'):
        raise RectifierValueError(f'model {scenario.family!r} has no nonlinear link chain '
                                  'dynamics; --refine nonlinear needs one')
    kw = scenario.solve_kwargs()

    def replan(speed):
        planned = scenario.plan(speed=speed)
        if planned.gait is None or planned.status != 'ok':
            raise RectifierValueError(f're-planning at {speed:g} m/s: {planned.message}')
        return planned.gait
    return refine_gait(plant, scenario.model, result.gait, objective=kw['objective'],
                       speed=kw['speed'], replan=replan, max_amplitude=kw.get('max_amplitude'),
                       amplitude_measure=kw.get('amplitude_measure', 'shape_norm'))


def apply(payload, refined):
    """
    Add the refinement to a ``plan``/``simulate`` payload (in place) and return it.

    ``refined`` None means ``--refine none``.
    """
    if refined is None:
        payload['refine'] = 'none'
        return payload
    payload['refine'] = 'nonlinear'
    payload['refinement'] = refined.summary()
    if refined.status == 'skipped':
        return payload
    if refined.status == 'ok':
        payload.update(refined.gait.summary())
        payload['status'] = 'ok'
        payload['message'] = refined.message
    else:
        payload['status'] = REFINE_FAILED
        payload['message'] = refined.message
    payload.update({
        'speed_nonlinear': refined.speed_nonlinear,
        'cost_bilinear_optimum': refined.cost_bilinear_optimum,
        'cost_speed_corrected': refined.cost_speed_corrected,
        'cost': refined.cost if refined.status == 'ok' else payload.get('cost'),
        'refine_iterations': refined.iterations,
        'refine_time': refined.refine_time,
    })
    return payload


def text(refined):
    """Human-readable lines of a refinement."""
    if refined is None:
        return ''
    r = refined
    lines = [f'refine      {r.status}: {r.message}']
    if r.status == 'ok':
        lines.append(f'            nonlinear speed {r.speed_nonlinear:.6g} m/s; cost {r.cost:.6g} '
                     f'vs speed-corrected {r.cost_speed_corrected:.6g} '
                     f'({r.speed_corrected_by}, ratio {r.cost_ratio:.4f}); bilinear optimum '
                     f'{r.cost_bilinear_optimum:.6g} at {r.speed_bilinear_optimum:.6g} m/s; '
                     f'{r.iterations} SQP iterations, {r.refine_time:.3g} s')
    return '\n'.join(lines)
