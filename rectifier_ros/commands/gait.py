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

"""The gait subcommands: ``plan``, ``simulate`` and ``figures``, and the text of a gait."""

import math

from . import EXIT_OK, EXIT_PROBLEM
from . import refine as refinement
from .progress import busy, wanted
from ..core.errors import RectifierValueError


def gait_text(summary, unit='rad'):
    """Human-readable lines of a gait summary: objective, frequency, cost, joints."""
    lines = []
    if summary.get('frequency') is not None:
        lines.append(f"objective   {summary.get('objective')}")
        lines.append(f"frequency   {summary['frequency']:.6g} rad/s "
                     f"(period {summary['period']:.6g} s)")
        if summary.get('cost') is not None:
            lines.append(f"cost        {summary['cost']:.6g} (cycle average, SI)")
        if summary.get('speed_target') is not None:
            lines.append(f"speed       {summary['speed_predicted']:.6g} m/s predicted, "
                         f"{summary['speed_target']:.6g} target")
        if summary.get('beta') is not None and summary['beta'] != 1:
            lines.append(f"beta        {summary['beta']:.6g}")
        lines.append(f"phase lag   {math.degrees(summary['phase_lag']):.1f} deg head to tail")
        joints = summary.get('joints', [])
        scale, shown = (math.degrees(1.0), 'deg') if unit == 'rad' else (1.0, unit)
        lines.append(f'joint              amplitude [{shown}]   phase [deg]')
        for j in joints:
            lines.append(f"{j['name']:<18} {scale * j['amplitude']:>14.4g} "
                         f"{math.degrees(j['phase']):>13.1f}")
    return '\n'.join(lines)


def actuator_unit(scenario):
    """Return the unit of the scenario's actuator displacements ('rad' unless the model says)."""
    return scenario.bundle.info.get('actuator_unit', 'rad')


def _no_refined_turn(args):
    if getattr(args, 'refine', 'none') != 'none':
        raise RectifierValueError('--yaw-rate plans a bilinear turning gait; '
                                  '--refine nonlinear refines straight gaits only')


def planned(args, scenario):
    """Return ``scenario.plan()``, with an elapsed-time indicator on a terminal."""
    with busy(f'planning {scenario.name}', wanted(args.json)):
        return scenario.plan()


def plan(args, scenario, output):
    """Plan the optimal gait of a scenario (a turning gait with ``--yaw-rate``)."""
    if getattr(args, 'yaw_rate', None) is not None:
        from . import turning
        _no_refined_turn(args)
        return turning.plan(args, scenario, output,
                            lambda p: gait_text(p, actuator_unit(scenario)))
    result = planned(args, scenario)
    payload = {'scenario': scenario.name, **result.summary()}
    refined = refinement.from_args(args, scenario, result)
    refinement.apply(payload, refined)
    metrics = scenario.gait_metrics(result.gait)
    if metrics:
        payload['metrics'] = metrics
    if args.plot:
        from ..plots import gait as plots
        payload['figures'] = plots.plan_figures(scenario, result, args.plot)
    text = f'{scenario.name}: {result.status} -- {result.message}\n'
    text += gait_text(payload, actuator_unit(scenario))
    text = (text + '\n' + refinement.text(refined)).rstrip()
    if payload.get('figures'):
        text += '\nfigures: ' + ', '.join(payload['figures'])
    output.emit(payload, text)
    return EXIT_OK if payload['status'] == 'ok' else EXIT_PROBLEM


def simulate(args, scenario, output):
    """Plan, then simulate the gait on the bilinear or nonlinear dynamics."""
    if getattr(args, 'yaw_rate', None) is not None:
        from . import turning
        _no_refined_turn(args)
        return turning.simulate(args, scenario, output,
                                lambda p: gait_text(p, actuator_unit(scenario)))
    from ..core import simulate as sim
    from ..core.plant import BilinearPlant
    result = planned(args, scenario)
    if result.gait is None:
        payload = {'scenario': scenario.name, **result.summary()}
        output.emit(payload, f'{scenario.name}: {result.status} -- {result.message}')
        return EXIT_PROBLEM
    if args.dynamics == 'nonlinear':
        plant = scenario.bundle.nonlinear
        if plant is None:
            raise RectifierValueError(f'model {scenario.family!r} has no nonlinear dynamics; '
                                      'use --dynamics bilinear')
    else:
        plant = BilinearPlant(scenario.model)
    method = args.method or scenario.bundle.info.get('suggested_method', 'rk4')
    refined = refinement.from_args(args, scenario, result)
    gait = refined.gait if refined is not None and refined.status == 'ok' else result.gait
    run = sim.simulate(plant, gait, periods=args.periods, mode=args.input,
                       dt=args.dt, method=method)
    average = run.average_velocity()
    payload = {'scenario': scenario.name, **result.summary(), 'dynamics': args.dynamics,
               'input': args.input, 'periods': args.periods,
               'speed_average': float(average[0]),
               'velocity_average': [float(x) for x in average]}
    refinement.apply(payload, refined)
    if args.plot:
        from ..plots import gait as plots
        payload['figures'] = plots.simulation_figures(scenario, result, run, args.plot)
    text = (f'{scenario.name}: {result.status} -- {result.message}\n'
            f'{gait_text(payload, actuator_unit(scenario))}\n'
            + (refinement.text(refined) + '\n' if refined is not None else '')
            + f'simulated ({args.dynamics}, {args.input} input, {args.periods} periods): '
            f'average speed {average[0]:.6g} m/s (target {result.gait.speed_target:.6g})')
    output.emit(payload, text)
    return EXIT_OK if payload['status'] == 'ok' else EXIT_PROBLEM


def figures(args, scenario, output):
    """Write the standard figures of a scenario (a batoid's: :mod:`.batoid_figures`)."""
    if scenario.family == 'batoid':
        from .batoid_figures import command
        return command(args, scenario, output)
    from ..plots import gait as plots
    result = scenario.plan()
    paths = plots.plan_figures(scenario, result, args.out)
    payload = {'scenario': scenario.name, 'status': result.status, 'message': result.message,
               'figures': paths}
    output.emit(payload, '\n'.join(paths))
    return EXIT_OK if result.status == 'ok' else EXIT_PROBLEM
