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
``rectifier-gait``: plan, simulate and analyse gaits from the command line (no ROS).

Subcommands share the scenario files of ``config/``::

    rectifier-gait plan leech --objective power --json
    rectifier-gait simulate leech --dynamics nonlinear --periods 10
    rectifier-gait modes atlantic_rect --count 10
    rectifier-gait basic cownose_rect --frequency 7.85
    rectifier-gait figures leech --out out/

Exit status 0 on ``ok``; 1 for infeasible / unbounded / boundary outcomes;
2 for invalid input (the reason goes to stderr, and into the JSON).
"""

import argparse
import json
import math
import sys

import numpy as np
import yaml

from .core.errors import RectifierValueError
from .core.threads import limit_blas_threads
from .refine import cli as refine_cli

EXIT_OK, EXIT_PROBLEM, EXIT_INVALID = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad arguments in one line with exit status 2."""

    def error(self, message):
        self.exit(EXIT_INVALID, f'{self.prog}: error: {message}\n')


def _parse_set(items):
    out = {}
    for item in items or ():
        name, sep, value = item.partition('=')
        if not sep or not name:
            raise RectifierValueError(f'--set expects NAME=VALUE, got {item!r}')
        try:
            out[name.strip()] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise RectifierValueError(f'--set {name}: cannot parse value {value!r}') from None
    return out


def _overrides(args):
    o = _parse_set(getattr(args, 'set', None))
    if getattr(args, 'objective', None):
        o['objective'] = args.objective
    if getattr(args, 'speed', None) is not None:
        o['speed'] = args.speed
    freq = getattr(args, 'frequency', None)
    if freq is not None:
        o['frequency'] = freq
    rng = getattr(args, 'frequency_range', None)
    if rng is not None:
        o['frequency'] = 0.0
        o['frequency_min'], o['frequency_max'] = rng
    if getattr(args, 'max_amplitude', None) is not None:
        o['max_amplitude'] = args.max_amplitude
    if getattr(args, 'amplitude_measure', None):
        o['amplitude_measure'] = args.amplitude_measure
    return o


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _emit(args, payload, text):
    if args.json:
        print(json.dumps(_jsonable(payload), indent=None if args.compact else 2))
    else:
        print(text)


def _gait_text(summary, unit='rad'):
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


def _unit(scenario):
    return scenario.bundle.info.get('actuator_unit', 'rad')


def cmd_plan(args, scenario):
    """Plan the optimal gait of a scenario."""
    result = scenario.plan()
    payload = {'scenario': scenario.name, **result.summary()}
    refined = refine_cli.from_args(args, scenario, result)
    refine_cli.apply(payload, refined)
    metrics = scenario.gait_metrics(result.gait)
    if metrics:
        payload['metrics'] = metrics
    if args.plot:
        from . import plots
        payload['figures'] = plots.plan_figures(scenario, result, args.plot)
    text = f'{scenario.name}: {result.status} -- {result.message}\n'
    text += _gait_text(payload, _unit(scenario))
    text = (text + '\n' + refine_cli.text(refined)).rstrip()
    if payload.get('figures'):
        text += '\nfigures: ' + ', '.join(payload['figures'])
    _emit(args, payload, text)
    return EXIT_OK if payload['status'] == 'ok' else EXIT_PROBLEM


def cmd_simulate(args, scenario):
    """Plan, then simulate the gait on the bilinear or nonlinear dynamics."""
    from .core import simulate as sim
    from .core.plant import BilinearPlant
    result = scenario.plan()
    if result.gait is None:
        payload = {'scenario': scenario.name, **result.summary()}
        _emit(args, payload, f'{scenario.name}: {result.status} -- {result.message}')
        return EXIT_PROBLEM
    if args.dynamics == 'nonlinear':
        plant = scenario.bundle.nonlinear
        if plant is None:
            raise RectifierValueError(f'model {scenario.family!r} has no nonlinear dynamics; '
                                      'use --dynamics bilinear')
    else:
        plant = BilinearPlant(scenario.model)
    method = args.method or scenario.bundle.info.get('suggested_method', 'rk4')
    refined = refine_cli.from_args(args, scenario, result)
    gait = refined.gait if refined is not None and refined.status == 'ok' else result.gait
    run = sim.simulate(plant, gait, periods=args.periods, mode=args.input,
                       dt=args.dt, method=method)
    average = run.average_velocity()
    payload = {'scenario': scenario.name, **result.summary(), 'dynamics': args.dynamics,
               'input': args.input, 'periods': args.periods,
               'speed_average': float(average[0]),
               'velocity_average': [float(x) for x in average]}
    refine_cli.apply(payload, refined)
    if args.plot:
        from . import plots
        payload['figures'] = plots.simulation_figures(scenario, result, run, args.plot)
    gait_text = _gait_text(payload, _unit(scenario))
    text = (f'{scenario.name}: {result.status} -- {result.message}\n{gait_text}\n'
            + (refine_cli.text(refined) + '\n' if refined is not None else '')
            + f'simulated ({args.dynamics}, {args.input} input, {args.periods} periods): '
            f'average speed {average[0]:.6g} m/s (target {result.gait.speed_target:.6g})')
    _emit(args, payload, text)
    return EXIT_OK if payload['status'] == 'ok' else EXIT_PROBLEM


def cmd_modes(args, scenario):
    """Undamped natural modes."""
    from .core.analysis import natural_modes
    modes = natural_modes(scenario.model, count=args.count)
    payload = {'scenario': scenario.name, 'status': 'ok', 'message': '',
               'frequencies': [float(x) for x in modes.frequencies],
               'rigid_modes_skipped': modes.rigid}
    text = f'{scenario.name}: natural frequencies (rad/s), {modes.rigid} rigid modes skipped\n'
    text += '\n'.join(f'  {i + 1:>3}  {w:.6g}' for i, w in enumerate(modes.frequencies))
    _emit(args, payload, text)
    return EXIT_OK


def cmd_basic(args, scenario):
    """Print the basic gait (2.8) at a frequency (default: the scenario's or 1 rad/s)."""
    from .core.analysis import basic_gait
    omega = args.frequency or scenario.planning['frequency'] or 1.0
    if scenario.family == 'batoid':
        # Section 4.2.2: the body translates along y only (no rotation, no heave).
        from .models.batoid import analyses
        _, basic, metrics = analyses.basic(scenario.model_parameters, omega)
        payload = {'scenario': scenario.name, 'status': 'ok', 'message': 'basic gait (2.8)',
                   'thrust_ratio': basic.thrust_ratio, **basic.gait.summary(),
                   'metrics': metrics}
        _emit(args, payload, f'{scenario.name}: basic gait at {omega:g} rad/s, thrust ratio '
              f'{basic.thrust_ratio:.6g}, metrics {json.dumps(_jsonable(metrics))}')
        return EXIT_OK
    info = scenario.bundle.info
    weight = args.weight if args.weight else info.get('basic_weight')
    subspace = info.get('basic_subspace')
    direction = 1.0 if scenario.planning['speed'] > 0 else -1.0
    basic = basic_gait(scenario.model, omega, weight=weight, subspace=subspace,
                       direction=direction)
    payload = {'scenario': scenario.name, 'status': 'ok', 'message': 'basic gait (2.8)',
               'thrust_ratio': basic.thrust_ratio, **basic.gait.summary()}
    text = (f'{scenario.name}: basic gait at {omega:g} rad/s, thrust ratio '
            f'{basic.thrust_ratio:.6g}\n' + _gait_text(payload, _unit(scenario)))
    _emit(args, payload, text)
    return EXIT_OK


def cmd_figures(args, scenario):
    """Write the standard figures of a scenario."""
    from . import plots
    result = scenario.plan()
    paths = plots.plan_figures(scenario, result, args.out)
    payload = {'scenario': scenario.name, 'status': result.status, 'message': result.message,
               'figures': paths}
    _emit(args, payload, '\n'.join(paths))
    return EXIT_OK if result.status == 'ok' else EXIT_PROBLEM


def _common(p, planning=True):
    p.add_argument('scenario', help='shipped scenario name or path to a parameter file')
    p.add_argument('--set', action='append', metavar='NAME=VALUE',
                   help='override a scenario parameter (repeatable), e.g. n_links=36')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument('--compact', action='store_true', help='one-line JSON')
    if planning:
        p.add_argument('--objective', help='objective name (power, torque, shape_rate, ...)')
        p.add_argument('--speed', type=float, help='target average speed (m/s, signed)')
        p.add_argument('--frequency', type=float, help='imposed frequency (rad/s)')
        p.add_argument('--frequency-range', type=float, nargs=2, metavar=('LO', 'HI'),
                       help='frequency search range (rad/s)')
        p.add_argument('--max-amplitude', type=float, help='amplitude bound (via beta)')
        p.add_argument('--amplitude-measure',
                       choices=('shape_norm', 'shape_max', 'actuator_max', 'actuator_norm', 'tip'))


def build_parser():
    """Return the argument parser of ``rectifier-gait``."""
    parser = _Parser(prog='rectifier-gait', description=__doc__.split('\n\n')[0])
    sub = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    p = sub.add_parser('plan', help='plan the optimal gait')
    _common(p)
    p.add_argument('--plot', metavar='DIR', help='write figures to DIR')
    refine_cli.add_argument(p)
    p.set_defaults(func=cmd_plan)
    p = sub.add_parser('simulate', help='plan and simulate the gait')
    _common(p)
    p.add_argument('--dynamics', choices=('bilinear', 'nonlinear'), default='bilinear')
    p.add_argument('--input', choices=('torque', 'shape'), default='torque')
    p.add_argument('--periods', type=int, default=20)
    p.add_argument('--dt', type=float, default=None, help='fixed step (s); default automatic')
    p.add_argument('--method', default=None,
                   help="'rk4' or a solve_ivp method (RK45, LSODA, BDF); default: the model's")
    p.add_argument('--plot', metavar='DIR', help='write figures to DIR')
    refine_cli.add_argument(p)
    p.set_defaults(func=cmd_simulate)
    p = sub.add_parser('modes', help='undamped natural modes')
    _common(p, planning=False)
    p.add_argument('--count', type=int, default=10)
    p.set_defaults(func=cmd_modes)
    p = sub.add_parser('basic', help='basic gait (2.8)')
    _common(p, planning=False)
    p.add_argument('--frequency', type=float, help='frequency (rad/s)')
    p.add_argument('--weight', help="amplitude weighting name (e.g. 'curvature')")
    p.set_defaults(func=cmd_basic)
    p = sub.add_parser('figures', help='write the standard figures')
    _common(p)
    p.add_argument('--out', default='out', help='output directory')
    p.set_defaults(func=cmd_figures)
    return parser


def main(argv=None):
    """Entry point of ``rectifier-gait``."""
    limit_blas_threads(1)
    parser = build_parser()
    args = parser.parse_args(argv)
    from .scenarios import load_scenario
    try:
        if getattr(args, 'periods', 1) < 1:
            raise RectifierValueError('--periods must be at least 1')
        if getattr(args, 'count', 1) < 1:
            raise RectifierValueError('--count must be at least 1')
        scenario = load_scenario(args.scenario, _overrides(args))
        return args.func(args, scenario)
    except RectifierValueError as exc:
        if getattr(args, 'json', False):
            print(json.dumps({'status': 'invalid', 'message': str(exc)}))
        print(f'rectifier-gait: error: {exc}', file=sys.stderr)
        return EXIT_INVALID


if __name__ == '__main__':
    sys.exit(main())
