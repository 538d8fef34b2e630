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

"""The model-analysis subcommands: ``modes`` (natural modes) and ``basic`` (basic gait (2.8))."""

from . import EXIT_OK
from .gait import actuator_unit, gait_text


def modes(args, scenario, output):
    """Undamped natural modes."""
    from ..core.analysis import natural_modes
    found = natural_modes(scenario.model, count=args.count)
    payload = {'scenario': scenario.name, 'status': 'ok', 'message': '',
               'frequencies': [float(x) for x in found.frequencies],
               'rigid_modes_skipped': found.rigid}
    text = f'{scenario.name}: natural frequencies (rad/s), {found.rigid} rigid modes skipped\n'
    text += '\n'.join(f'  {i + 1:>3}  {w:.6g}' for i, w in enumerate(found.frequencies))
    output.emit(payload, text)
    return EXIT_OK


def basic(args, scenario, output):
    """Print the basic gait (2.8) at a frequency (default: the scenario's or 1 rad/s)."""
    from ..core.analysis import basic_gait
    omega = args.frequency or scenario.planning['frequency'] or 1.0
    if scenario.family == 'batoid':
        # Section 4.2.2: the body translates along y only (no rotation, no heave).
        from ..models.batoid import analyses
        _, found, metrics = analyses.basic(scenario.model_parameters, omega)
        payload = {'scenario': scenario.name, 'status': 'ok', 'message': 'basic gait (2.8)',
                   'thrust_ratio': found.thrust_ratio, **found.gait.summary(),
                   'metrics': metrics}
        output.emit(payload, f'{scenario.name}: basic gait at {omega:g} rad/s, thrust ratio '
                    f'{found.thrust_ratio:.6g}, metrics {output.dumps(metrics)}')
        return EXIT_OK
    info = scenario.bundle.info
    weight = args.weight if args.weight else info.get('basic_weight')
    subspace = info.get('basic_subspace')
    direction = 1.0 if scenario.planning['speed'] > 0 else -1.0
    found = basic_gait(scenario.model, omega, weight=weight, subspace=subspace,
                       direction=direction)
    payload = {'scenario': scenario.name, 'status': 'ok', 'message': 'basic gait (2.8)',
               'thrust_ratio': found.thrust_ratio, **found.gait.summary()}
    text = (f'{scenario.name}: basic gait at {omega:g} rad/s, thrust ratio '
            f'{found.thrust_ratio:.6g}\n' + gait_text(payload, actuator_unit(scenario)))
    output.emit(payload, text)
    return EXIT_OK
