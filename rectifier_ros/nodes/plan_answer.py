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
The JSON text of the ``~/plan_gait`` answer: fields in a fixed order, floats rounded.

:data:`FIELDS` lists every field in the order it is sent, grouped by when it is sent
(README "gait_planner" documents the same table).  ``status`` and ``message`` come first.
Floats are rounded to what their accuracy supports:

* values of the gait (frequency, period, speeds, cost, beta, amplitudes, the searched
  range): 10 significant digits, the relative tolerance of the frequency search
  (:data:`~rectifier_ros.core.search.OMEGA_RTOL` = 1e-10) from which they are evaluated;
* phases (``phase_lag``, ``joints[].phase``): 1e-6 rad, the phase error of a joint whose
  amplitude is 1e-4 of the largest one when the amplitudes carry a relative error of 1e-10;
* ``solve_time`` and ``refine_time``: 1e-6 s;
* inputs (``speed_target``, ``yaw_rate_target``, ``amplitude_check.bound``) are sent as given.
"""

import json
import math

from ..core.jsonable import jsonable

#: ``(when, field names)`` in the order sent.
FIELDS = (
    ('every answer', ('status', 'message', 'trigger', 'published', 'latched_gait')),
    ('the solver ran', ('model', 'scenario', 'refine', 'solve_time', 'n_evaluations',
                        'frequency_range', 'boundary', 'trend')),
    ('the solver returned a gait', ('objective', 'frequency', 'period', 'speed_target',
                                    'speed_predicted', 'cost', 'beta', 'phase_lag',
                                    'shape_amplitude', 'joints')),
    ('the turning planner returned a gait', ('frame', 'yaw_rate_target', 'yaw_rate_predicted',
                                             'curvature', 'turn_speed_predicted',
                                             'turn_plan_speed', 'lateral_speed_predicted')),
    ('the refinement ran', ('refine_status', 'speed_nonlinear', 'cost_bilinear_optimum',
                            'cost_speed_corrected', 'refine_iterations', 'refine_time')),
    ('the amplitude check ran (ok, amplitude)', ('amplitude_check',
                                                 'max_actuator_amplitude')),
    ('ok', ('samples_per_cycle',)),
)
ORDER = tuple(name for _, names in FIELDS for name in names)
SIGNIFICANT_DIGITS = 10
#: Decimals kept of phases (rad) and of the solve time (s).
PHASE_DECIMALS = 6
TIME_DECIMALS = 6


def significant(x, digits=SIGNIFICANT_DIGITS):
    """Round a float to ``digits`` significant digits (None and non-floats unchanged)."""
    if not isinstance(x, float) or not math.isfinite(x) or x == 0.0:
        return x
    return float(f'{x:.{digits - 1}e}')


def decimals(x, places):
    """Return a float rounded to ``places`` places after the point; others unchanged."""
    if not isinstance(x, float) or not math.isfinite(x):
        return x
    return round(x, places)


def _round_joint(joint):
    out = dict(joint)
    if 'amplitude' in out:
        out['amplitude'] = significant(out['amplitude'])
    if 'phase' in out:
        out['phase'] = decimals(out['phase'], PHASE_DECIMALS)
    return out


def rounded(name, value):
    """Return the value of field ``name`` rounded as the module docstring says."""
    if name == 'phase_lag':
        return decimals(value, PHASE_DECIMALS)
    if name in ('solve_time', 'refine_time'):
        return decimals(value, TIME_DECIMALS)
    if name == 'joints' and isinstance(value, list):
        return [_round_joint(j) if isinstance(j, dict) else j for j in value]
    if name == 'amplitude_check' and isinstance(value, dict):
        return {k: v if k == 'bound' else significant(v) for k, v in value.items()}
    if name in ('speed_target', 'yaw_rate_target'):
        return value                    # the commanded value itself, exact
    if name == 'frequency_range' and isinstance(value, list):
        return [significant(v) for v in value]
    return significant(value)


def answer_text(payload):
    """
    Return the strict JSON text of a plan outcome's ``payload``.

    Fields in :data:`ORDER` (any other field after them, sorted by name), floats rounded,
    non-finite numbers as null.
    """
    clean = jsonable(payload)
    names = [n for n in ORDER if n in clean] + sorted(set(clean) - set(ORDER))
    return json.dumps({n: rounded(n, clean[n]) for n in names}, allow_nan=False)
