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
Scenario files: ROS 2 ``--params-file`` YAML shared by the nodes and the CLI.

A scenario file holds one ``/**: ros__parameters:`` block (any node-name
key is accepted) with the planning parameters of :data:`PLANNING_PARAMETERS`
at the top level and the model family's parameters nested under the family
name (``link_chain: {n_links: 18}`` is the ROS parameter
``link_chain.n_links``).  Other nested blocks (``oscillator``, ``plant``)
are kept in :attr:`Scenario.parameters` for the nodes.
"""

from dataclasses import dataclass, field
import os
from pathlib import Path
import sys

import yaml

from .core.errors import InvalidArgumentError
from .core.objectives import OBJECTIVES
from .core.solver import AMPLITUDE_MEASURES, solve_optimal_gait
from .models import registry
from .models.registry import ParameterSpec

PLANNING_PARAMETERS = (
    ParameterSpec('scenario', '', 'scenario name (informational)'),
    ParameterSpec('model', 'link_chain', 'model family', choices=tuple(registry.FAMILIES)),
    ParameterSpec('objective', 'power',
                  'objective name, or a weighted sum such as "power+0.1*torque"'),
    ParameterSpec('speed', -0.157, 'target average speed along the first axis (m/s, signed, '
                  'nonzero)', min=-100.0, max=100.0),
    ParameterSpec('frequency', 0.0, 'imposed frequency (rad/s); 0 = optimize', min=0.0,
                  max=1e6),
    ParameterSpec('frequency_min', 0.0, 'lower end of the frequency search (rad/s); 0 = auto',
                  min=0.0, max=1e6),
    ParameterSpec('frequency_max', 0.0, 'upper end of the frequency search (rad/s); 0 = auto',
                  min=0.0, max=1e6),
    ParameterSpec('max_amplitude', 0.0, 'amplitude bound enforced through beta (3.2); 0 = none',
                  min=0.0, max=1e6),
    ParameterSpec('amplitude_measure', 'shape_norm', 'what max_amplitude bounds ("tip": the '
                  'batoid wing-tip amplitude in m)', choices=AMPLITUDE_MEASURES + ('tip',)),
    ParameterSpec('samples_per_cycle', 64, 'samples of one period in the gait message',
                  min=3, max=100000),
)


#: The source tree's config directory (the last place searched).
_SOURCE_CONFIG = Path(__file__).resolve().parent.parent / 'config'
#: Real paths of the directories and files looked up, by path (a few per process).
_REAL_PATHS = {}


def _real_path(path):
    """Return ``os.path.realpath(path)``, resolved once per process and path."""
    key = os.fspath(path)
    real = _REAL_PATHS.get(key)
    if real is None:
        real = _REAL_PATHS[key] = os.path.realpath(key)
    return real


def config_dirs():
    """Directories searched for shipped scenarios, in order."""
    dirs = []
    env = os.environ.get('RECTIFIER_ROS_CONFIG')
    if env:
        dirs.append(Path(env))
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(Path(get_package_share_directory('rectifier_ros')) / 'config')
    except Exception:  # noqa: B902 - not installed through ament: fall back below
        pass
    dirs.append(Path(sys.prefix) / 'share' / 'rectifier_ros' / 'config')
    dirs.append(_SOURCE_CONFIG)
    seen, out = set(), []
    for d in dirs:
        if d.is_dir() and _real_path(d) not in seen:
            seen.add(_real_path(d))
            out.append(d)
    return out


def available_scenarios():
    """Names of the shipped scenarios."""
    names = set()
    for d in config_dirs():
        names.update(p.stem for p in d.glob('*.yaml'))
    return sorted(names)


def find_scenario(name_or_path):
    """Resolve a scenario name or a path to a YAML file."""
    p = Path(str(name_or_path)).expanduser()
    if p.suffix in ('.yaml', '.yml') or os.sep in str(name_or_path):
        if p.is_file():
            return p
        raise InvalidArgumentError(f'scenario file not found: {p}')
    for d in config_dirs():
        candidate = d / f'{name_or_path}.yaml'
        if candidate.is_file():
            return candidate
    raise InvalidArgumentError(
        f'unknown scenario {name_or_path!r}; shipped: {", ".join(available_scenarios())}')


def flatten(tree, prefix=''):
    """Flatten nested dicts to ROS-style dotted parameter names."""
    out = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            out.update(flatten(value, name + '.'))
        else:
            out[name] = value
    return out


#: The C YAML loader when PyYAML was built with libyaml (about 10x faster), else the Python one.
_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)
#: Parsed params files by (path, modification time, size): a sweep loads one file per case.
_PARSED = {}


def read_parameters(path):
    """
    Read the ros__parameters of a params file as flat dotted names.

    A file is parsed once per version (its path, modification time and size);
    the caller gets its own copy of the result.
    """
    try:
        stat = os.stat(path)
        key = (_real_path(path), stat.st_mtime_ns, stat.st_size)
        if key not in _PARSED:
            with open(path, encoding='utf-8') as fh:
                _PARSED[key] = _flat_parameters(path, yaml.load(fh, Loader=_LOADER))
    except (OSError, yaml.YAMLError) as exc:
        raise InvalidArgumentError(f'cannot read scenario {path}: {exc}') from None
    return {k: list(v) if isinstance(v, list) else v for k, v in _PARSED[key].items()}


def _flat_parameters(path, doc):
    if not isinstance(doc, dict) or not doc:
        raise InvalidArgumentError(f'{path}: expected "<node>: ros__parameters: ..." mapping')
    params = {}
    for node_key, block in doc.items():
        if not isinstance(block, dict) or 'ros__parameters' not in block:
            raise InvalidArgumentError(f'{path}: {node_key!r} has no ros__parameters')
        params.update(flatten(block['ros__parameters'] or {}))
    return params


@dataclass(eq=False)
class Scenario:
    """A loaded scenario: planning options, model family parameters, the built model."""

    name: str
    path: Path
    family: str
    planning: dict
    model_parameters: dict
    parameters: dict = field(default_factory=dict)
    _bundle: object = None

    @property
    def bundle(self):
        """Return the :class:`~rectifier_ros.models.registry.ModelBundle` (built on first use)."""
        if self._bundle is None:
            self._bundle = registry.build_model(self.family, self.model_parameters)
        return self._bundle

    @property
    def model(self):
        """Return the bilinear rectifier of the scenario."""
        return self.bundle.bilinear

    def solve_kwargs(self):
        """Return the keyword arguments of :func:`solve_optimal_gait` for this scenario."""
        kw = solve_kwargs(self.planning)
        measure = kw.get('amplitude_measure')
        if measure is not None and measure not in AMPLITUDE_MEASURES:
            family_measures = self.bundle.extras.get('amplitude_measures', {})
            if measure not in family_measures:
                raise InvalidArgumentError(
                    f'amplitude_measure {measure!r} is not defined for model {self.family!r}')
            kw['amplitude_measure'] = family_measures[measure]
        return kw

    def gait_metrics(self, gait):
        """Return family-specific metrics of a gait (e.g. the batoid's tip amplitude), or {}."""
        fn = self.bundle.extras.get('gait_metrics')
        return {} if fn is None or gait is None else fn(gait)

    def plan(self, **overrides):
        """Solve the scenario's optimal gait problem; returns a GaitResult."""
        kw = self.solve_kwargs()
        kw.update(overrides)
        return solve_optimal_gait(self.model, **kw)


def solve_kwargs(planning):
    """Translate planning parameters into :func:`solve_optimal_gait` arguments."""
    kw = {'objective': planning['objective'], 'speed': planning['speed']}
    if planning['frequency'] > 0:
        kw['frequency'] = planning['frequency']
    elif planning['frequency_min'] > 0 or planning['frequency_max'] > 0:
        if not (planning['frequency_min'] > 0 and planning['frequency_max'] > 0):
            raise InvalidArgumentError('frequency_min and frequency_max must both be set '
                                       '(> 0) or both be 0 (automatic range)')
        kw['frequency_range'] = (planning['frequency_min'], planning['frequency_max'])
    if planning['max_amplitude'] > 0:
        kw['max_amplitude'] = planning['max_amplitude']
        kw['amplitude_measure'] = planning['amplitude_measure']
    return kw


def check_planning(values):
    """Check planning parameters (all of :data:`PLANNING_PARAMETERS`) as a whole."""
    specs = {s.name: s for s in PLANNING_PARAMETERS}
    out = {name: specs[name].check(values.get(name, specs[name].default)) for name in specs}
    if out['speed'] == 0:
        raise InvalidArgumentError('speed must be nonzero')
    from .core.objectives import make_objective
    make_objective(out['objective'])
    solve_kwargs(out)
    return out


def split_parameters(params, family=None):
    """Split flat parameters into (planning, family parameters, other)."""
    planning_names = {s.name for s in PLANNING_PARAMETERS}
    family = family or params.get('model', 'link_chain')
    prefix = f'{family}.'
    planning = {k: v for k, v in params.items() if k in planning_names}
    model_params = {k[len(prefix):]: v for k, v in params.items() if k.startswith(prefix)}
    other = {k: v for k, v in params.items()
             if k not in planning_names and not k.startswith(prefix)}
    return planning, model_params, other


def family_parameters(family, params, speed):
    """
    Resolve the parameters of model ``family`` the way every node and the CLI do.

    ``params`` maps bare family names (``n_links``) to values (missing ones
    take the schema defaults).  A family with a ``nominal_speed`` parameter
    gets ``speed`` (the planning target) there when it is absent or 0 ("not
    given", its documented meaning).  Raises :class:`InvalidModelError` with
    the reason (unknown names, wrong types, out of range).
    """
    module = registry.family_module(family)
    params = dict(params)
    names = {s.name for s in module.PARAMETERS}
    if 'nominal_speed' in names and not params.get('nominal_speed'):
        params['nominal_speed'] = speed
    return registry.resolve_parameters(family, params)


def load_scenario(name_or_path, overrides=None):
    """
    Load a scenario, applying ``overrides`` ({name: value}).

    Override names are planning names, dotted family names
    (``link_chain.n_links``) or bare family names (``n_links``).  Raises
    :class:`InvalidArgumentError` / :class:`InvalidModelError` with a reason.
    """
    path = find_scenario(name_or_path)
    params = read_parameters(path)
    overrides = dict(overrides or {})
    family = str(overrides.get('model', params.get('model', 'link_chain')))
    module = registry.family_module(family)
    family_names = {s.name for s in module.PARAMETERS}
    planning_names = {s.name for s in PLANNING_PARAMETERS}
    for key, value in overrides.items():
        if key in planning_names or key.startswith(f'{family}.') or '.' in key:
            params[key] = value
        elif key in family_names:
            params[f'{family}.{key}'] = value
        else:
            raise InvalidArgumentError(
                f'unknown parameter {key!r}; planning: {", ".join(sorted(planning_names))}; '
                f'{family}: {", ".join(sorted(family_names))}')
    planning, model_params, other = split_parameters(params, family)
    planning = check_planning(planning)
    model_params = family_parameters(family, model_params, planning['speed'])
    name = planning['scenario'] or path.stem
    return Scenario(name=name, path=path, family=family, planning=planning,
                    model_parameters=model_params, parameters=other)


def list_objectives():
    """Names accepted by ``objective``."""
    return list(OBJECTIVES)
