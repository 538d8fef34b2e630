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
    rectifier-gait figures cownose_rect --frequency 0 --max-amplitude 0 --out out/
    rectifier-gait batoid-report atlantic_rect --tip-bound 0.03 --out out/

Exit status 0 on ``ok``; 1 for infeasible / unbounded / boundary outcomes;
2 for invalid input (the reason goes to stderr, and into the JSON).
"""

import argparse
import importlib
import json
import os
import sys

import yaml

from .commands import EXIT_INVALID
from .core.errors import RectifierValueError
from .core.jsonable import jsonable
from .core.threads import limit_blas_threads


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


def _emit(args, payload, text):
    if args.json:
        print(json.dumps(jsonable(payload), indent=None if args.compact else 2))
    else:
        print(text)


class _Output:
    """The writer a subcommand prints through (see :mod:`rectifier_ros.commands`)."""

    def __init__(self, args):
        self.args = args

    def emit(self, payload, text):
        """Print ``payload`` as one JSON object under ``--json``, else ``text``."""
        _emit(self.args, payload, text)

    @staticmethod
    def dumps(obj):
        """Render ``obj`` as one line of JSON (non-finite numbers as null)."""
        return json.dumps(jsonable(obj))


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


def _add_refine(p):
    p.add_argument('--refine', choices=('none', 'nonlinear'), default='none',
                   help='nonlinear: refine the bilinear optimum on the nonlinear link chain '
                        '(same objective, nonlinear speed = target; docs/refinement.md)')


def _add_plan(sub):
    p = sub.add_parser('plan', help='plan the optimal gait')
    _common(p)
    p.add_argument('--plot', metavar='DIR', help='write figures to DIR')
    _add_refine(p)
    p.add_argument('--yaw-rate', type=float, help='average yaw rate (rad/s, counter-clockwise '
                   '> 0): a turning gait of the body-frame link chain')
    p.set_defaults(run='gait.plan')


def _add_simulate(sub):
    p = sub.add_parser('simulate', help='plan and simulate the gait')
    _common(p)
    p.add_argument('--dynamics', choices=('bilinear', 'nonlinear'), default='bilinear')
    p.add_argument('--input', choices=('torque', 'shape'), default='torque')
    p.add_argument('--periods', type=int, default=20)
    p.add_argument('--dt', type=float, default=None, help='fixed step (s); default automatic')
    p.add_argument('--method', default=None,
                   help="'rk4' or a solve_ivp method (RK45, LSODA, BDF); default: the model's")
    p.add_argument('--plot', metavar='DIR', help='write figures to DIR')
    _add_refine(p)
    p.add_argument('--yaw-rate', type=float, help='average yaw rate (rad/s, counter-clockwise '
                   '> 0): simulate a turning gait in the body frame')
    p.set_defaults(run='gait.simulate')


def _add_modes(sub):
    p = sub.add_parser('modes', help='undamped natural modes')
    _common(p, planning=False)
    p.add_argument('--count', type=int, default=10)
    p.set_defaults(run='analysis.modes')


def _add_basic(sub):
    p = sub.add_parser('basic', help='basic gait (2.8)')
    _common(p, planning=False)
    p.add_argument('--frequency', type=float, help='frequency (rad/s)')
    p.add_argument('--weight', help="amplitude weighting name (e.g. 'curvature')")
    p.set_defaults(run='analysis.basic')


def _add_figures(sub):
    p = sub.add_parser(
        'figures', help='write the standard figures',
        description='Plan the gait and write its figures; for a batoid scenario, the '
        'normalized cost-versus-frequency curves of the five objectives, the amplitude and '
        'phase contours of their optimal gaits and the optimal, basic and observed gaits '
        'side by side.')
    _common(p)
    p.add_argument('--out', default='out', help='output directory')
    p.set_defaults(run='gait.figures')


def _add_batoid_report(sub):
    p = sub.add_parser(
        'batoid-report', help='every analysis of section 4.2 for a batoid scenario',
        description='Natural modes, the basic gait, the observed gait (4.10) and its minimum '
        'perturbation (Lemma 5), the optimal gait of each objective at the observed and at '
        'the globally optimal frequency, optionally the tip-bounded gait (3.2) and solver '
        'timings; with --out, the figures of each.')
    _common(p, planning=False)
    p.add_argument('--out', metavar='DIR', help='write figures to DIR')
    p.add_argument('--tip-bound', type=float, help='tip amplitude bound (m), e.g. 0.03')
    p.add_argument('--tip-objective', default='actuation_rate',
                   help='objective of the tip-bounded gait (default: actuation_rate)')
    p.add_argument('--objectives', nargs='+', metavar='OBJECTIVE',
                   help='objectives to optimize (default: every objective of the batoid '
                   'analyses)')
    p.add_argument('--bench', action='store_true', help='time build and solves (CPU s)')
    p.set_defaults(run='batoid_report.command')


def _add_sweep(sub):
    p = sub.add_parser('sweep', help='plan a grid or Latin hypercube of parameter values')
    _common(p, planning=False)
    p.add_argument('--grid', action='append', metavar='NAME=V1,V2,...',
                   help='values of a parameter (repeatable: the Cartesian product); with '
                        '--samples: NAME=LO:HI ranges')
    p.add_argument('--samples', type=int, help='Latin hypercube of N cases over the ranges')
    p.add_argument('--seed', type=int, default=0, help='seed of the Latin hypercube')
    p.add_argument('--objective', help='objective for every case (or sweep it with --grid)')
    p.add_argument('--refine', choices=('none',), default='none',
                   help='refinement of each plan (none: the bilinear optimum)')
    p.add_argument('--executor', default='local', metavar='local|dask[://SCHEDULER]')
    p.add_argument('--workers', type=int, default=os.cpu_count() or 1,
                   help='local processes, or LocalCluster workers for --executor dask')
    p.add_argument('--out', required=True, help='result table (.parquet or .csv)')
    p.add_argument('--resume', action='store_true', help='skip the cases already in --out')
    p.add_argument('--plot', metavar='DIR', help='write the sweep figure to DIR')
    p.set_defaults(run='sweep.command')


#: One function per subcommand, each adding its parser; ``run`` names the implementation
#: (``<module of rectifier_ros.commands>.<function>``), imported only when it runs.
SUBCOMMANDS = (_add_plan, _add_simulate, _add_modes, _add_basic, _add_figures,
               _add_batoid_report, _add_sweep)


def build_parser():
    """Return the argument parser of ``rectifier-gait``."""
    parser = _Parser(prog='rectifier-gait', description=__doc__.split('\n\n')[0])
    sub = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def _implementation(run):
    module, _, name = run.rpartition('.')
    return getattr(importlib.import_module(f'.commands.{module}', __package__), name)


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
        args.overrides = _overrides(args)
        scenario = load_scenario(args.scenario, args.overrides)
        return _implementation(args.run)(args, scenario, _Output(args))
    except RectifierValueError as exc:
        if getattr(args, 'json', False):
            print(json.dumps({'status': 'invalid', 'message': str(exc)}))
        print(f'rectifier-gait: error: {exc}', file=sys.stderr)
        return EXIT_INVALID


if __name__ == '__main__':
    sys.exit(main())
