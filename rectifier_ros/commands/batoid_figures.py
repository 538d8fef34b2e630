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
``rectifier-gait figures`` for a batoid scenario: the figures a biologist compares with.

``rectifier-gait figures SCENARIO --out DIR [--objective O] [--frequency W |
--frequency-range LO HI] [--max-amplitude A] [--json]`` writes, for one ray,
the normalized cost-versus-frequency curves of the five objectives, the
amplitude and phase contours of their optimal gaits, and the optimal gait of
``objective`` beside the basic and the observed gait
(:func:`rectifier_ros.models.batoid.figure_data.figure_set`, drawn by
:func:`rectifier_ros.plots.batoid.comparison_figures`).  The planning
parameters mean what they mean for ``plan``: ``frequency`` > 0 imposes
omega, otherwise ``frequency_min``..``frequency_max`` is searched (both 0:
0.3 to 300 rad/s); ``max_amplitude`` > 0 bounds the tip amplitude (it must be
``amplitude_measure: tip``); the cost curves span the search range, ten
frequencies per decade.
"""

import numpy as np

from . import EXIT_OK, EXIT_PROBLEM
from ..core.errors import RectifierValueError
from ..models.batoid import figure_data

#: Frequencies per decade of the cost curves.
CURVE_POINTS_PER_DECADE = 10


def search_options(planning):
    """
    Return ``(frequency or None, frequency_range, max_tip or None)`` of the planning parameters.

    Raises :class:`RectifierValueError` for an amplitude bound that is not a
    tip bound (the figures bound the wing tip only).
    """
    frequency = planning['frequency'] if planning['frequency'] > 0 else None
    if planning['frequency_min'] > 0 and planning['frequency_max'] > 0:
        frequency_range = (float(planning['frequency_min']), float(planning['frequency_max']))
    else:
        frequency_range = figure_data.DEFAULT_RANGE
    max_tip = None
    if planning['max_amplitude'] > 0:
        if planning['amplitude_measure'] != 'tip':
            raise RectifierValueError(
                'batoid figures bound the tip amplitude only: use --amplitude-measure tip '
                f"(got {planning['amplitude_measure']!r}) or --max-amplitude 0")
        max_tip = float(planning['max_amplitude'])
    return frequency, frequency_range, max_tip


def curve_frequencies(frequency_range, per_decade=CURVE_POINTS_PER_DECADE):
    """Log-spaced frequencies over ``frequency_range``, ``per_decade`` per decade (ends kept)."""
    lo, hi = frequency_range
    count = int(round(per_decade * np.log10(hi / lo))) + 1
    return np.geomspace(lo, hi, max(count, 2))


def _gait_summary(entry, keys=('status', 'frequency', 'tip_amplitude', 'phase_lag', 'beta')):
    return {k: entry[k] for k in keys if k in entry}


def command(args, scenario, output):
    """Write the comparison figures of a batoid scenario; print the figure paths."""
    planning = scenario.planning
    frequency, frequency_range, max_tip = search_options(planning)
    objective = planning['objective']
    bundle = scenario.bundle
    data = figure_data.figure_set(bundle, objective, max_tip,
                                  curve_frequencies(frequency_range), frequency,
                                  frequency_range, planning['speed'])
    from ..plots import batoid as plots
    paths = plots.comparison_figures(bundle, data, args.out, scenario.name)
    optimal = data['comparison']['optimal']
    status = optimal['status']
    if 'frequency' in optimal:
        message = (f"minimum {objective} at {optimal['frequency']:.4g} rad/s, tip "
                   f"{100 * optimal['tip_amplitude']:.2f} cm, lag {optimal['phase_lag']:.2f} rad")
    else:
        message = f'no {objective} gait ({status})'
    payload = {
        'scenario': scenario.name, 'status': status, 'message': message,
        'objective': objective, 'frequency': frequency, 'frequency_range': frequency_range,
        'max_tip': max_tip, 'figures': paths,
        'cost_minimum': data['cost_curves']['minimum'],
        'optimal': {obj: {'status': e['status']} if 'metrics' not in e
                    else _gait_summary(e['metrics']) for obj, e in data['optimal'].items()},
        # the basic gait's shape does not depend on omega: no frequency for it
        'comparison': {kind: _gait_summary(e) if kind != 'basic' else
                       _gait_summary(e, ('tip_amplitude', 'phase_lag'))
                       for kind, e in data['comparison'].items()},
    }
    lines = [f'{scenario.name}: {status} -- {message}']
    for obj, row in payload['optimal'].items():
        if 'frequency' in row:
            lines.append(f"  min {obj:<15} {row['frequency']:>8.4g} rad/s  tip "
                         f"{100 * row['tip_amplitude']:6.2f} cm  lag {row['phase_lag']:5.2f} rad"
                         f"  {row['status']}")
        else:
            lines.append(f"  min {obj:<15} {row['status']}")
    lines += paths
    output.emit(payload, '\n'.join(lines))
    return EXIT_OK if status == 'ok' else EXIT_PROBLEM
