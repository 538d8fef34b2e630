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
Cases of a sweep: the Cartesian product of value lists, or a Latin hypercube over ranges.

A case is a dict ``name -> value`` of scenario overrides (the names ``--set`` accepts:
planning parameters such as ``speed`` or ``objective``, or the family's model parameters).
"""

import math

import numpy as np
import yaml

from ..core.errors import RectifierValueError


def _name_value(item, option):
    name, sep, value = item.partition('=')
    name = name.strip()
    if not sep or not name or not value.strip():
        raise RectifierValueError(f'{option} expects NAME=VALUE, got {item!r}')
    return name, value


def _scalar(text, option, name):
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        raise RectifierValueError(f'{option} {name}: cannot parse {text!r}') from None
    if isinstance(value, (list, dict)) or value is None:
        raise RectifierValueError(f'{option} {name}: {text!r} is not a single value')
    return value


def parse_grid(items):
    """``['n_links=12,18', 'speed=-0.1,-0.2']`` -> ``{'n_links': [12, 18], ...}`` (ordered)."""
    grid = {}
    for item in items or ():
        name, values = _name_value(item, '--grid')
        if name in grid:
            raise RectifierValueError(f'--grid {name} given twice')
        grid[name] = [_scalar(v.strip(), '--grid', name) for v in values.split(',')]
    return grid


def parse_ranges(items):
    """``['stiffness=0.1:1']`` -> ``{'stiffness': (0.1, 1.0)}``; integer bounds stay integers."""
    ranges = {}
    for item in items or ():
        name, text = _name_value(item, '--samples range')
        lo_text, sep, hi_text = text.partition(':')
        if not sep:
            raise RectifierValueError(f'range {name} expects LO:HI, got {text!r}')
        lo, hi = (_scalar(t.strip(), 'range', name) for t in (lo_text, hi_text))
        if isinstance(lo, bool) or isinstance(hi, bool) or not all(
                isinstance(v, (int, float)) and math.isfinite(v) for v in (lo, hi)):
            raise RectifierValueError(f'range {name}: LO and HI must be finite numbers')
        if not lo < hi:
            raise RectifierValueError(f'range {name}: LO must be below HI, got {text!r}')
        ranges[name] = (lo, hi)
    return ranges


def cartesian(grid):
    """Every combination of the grid's values, the last name varying fastest."""
    if not grid:
        return [{}]
    names = list(grid)
    index = np.indices([len(grid[n]) for n in names]).reshape(len(names), -1).T
    return [{n: grid[n][k] for n, k in zip(names, row)} for row in index]


def latin_hypercube(ranges, samples, seed=0):
    """
    Return ``samples`` cases, one in each of ``samples`` equal strata of every range.

    Latin hypercube sampling (McKay, Beckman and Conover 1979).

    Each range is cut into ``samples`` equal intervals; a random permutation per
    parameter assigns one interval to each case and the point is uniform inside it
    (scipy.stats.qmc.LatinHypercube, seeded: the same cases on every run).  A range with
    integer bounds gives integers (the rounded point).
    """
    from scipy.stats import qmc
    samples = int(samples)
    if samples < 1:
        raise RectifierValueError(f'--samples must be at least 1, got {samples}')
    if not ranges:
        raise RectifierValueError('--samples needs at least one NAME=LO:HI range')
    names = list(ranges)
    unit = qmc.LatinHypercube(d=len(names), seed=seed).random(samples)
    cases = []
    for row in unit:
        case = {}
        for name, u in zip(names, row):
            lo, hi = ranges[name]
            x = lo + float(u) * (hi - lo)
            case[name] = int(round(x)) if isinstance(lo, int) and isinstance(hi, int) else x
        cases.append(case)
    return cases
