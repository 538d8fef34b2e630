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
The model parameters of the nodes: one model for the planner, the oscillator and the plant.

Every node declares the same model parameters and resolves them the same way, so one
params file gives all three nodes one model:

1. ``scenario`` (read-only): a shipped scenario name or the path of a scenario YAML whose
   values become the declared defaults (a bare model family name without a shipped file
   of that name stands for the family's schema defaults);
2. ``model`` (read-only): the model family; its parameters are declared as
   ``<model>.<name>`` (the family block of the params file);
3. explicit values (``--params-file``, ``-p``, ``parameter_overrides``) win over both.

:func:`build_bundle` turns the values into the model through
:func:`rectifier_ros.scenarios.family_parameters` (``<family>.nominal_speed`` 0 follows
``speed``), the resolution the CLI's scenario loader uses too.
"""

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .ros_util import declare_spec
from ..core.errors import InvalidArgumentError, RectifierValueError
from ..models import registry
from ..scenarios import family_parameters, find_scenario, PLANNING_PARAMETERS
from ..scenarios import read_parameters

_PLANNING = {s.name: s for s in PLANNING_PARAMETERS}
#: ``model`` as the planner and the plant declare it (read-only).
MODEL = replace(_PLANNING['model'], description=(
    'model family; its parameters are declared as <model>.<name> (the family block of the '
    'params file)'))
#: ``speed`` as the oscillator and the plant declare it (read-only): only the model uses it.
SPEED = replace(_PLANNING['speed'], description=(
    "the planner's target speed (m/s) of the params file; the nominal speed of the model "
    '(<model>.nominal_speed = 0 follows it, as in the planner)'))


@dataclass(frozen=True)
class ModelSource:
    """Where a node's model comes from: scenario file (or None), family ('' = none)."""

    scenario: str
    path: Path
    family: str
    defaults: dict


def scenario_defaults(scenario):
    """
    Return ``(path, flat values)`` of a scenario name or path ('' = ``(None, {})``).

    A name that is no shipped scenario but a model family gives ``(None, {'model': name})``.
    """
    scenario = scenario.strip()
    if not scenario:
        return None, {}
    try:
        path = find_scenario(scenario)
    except InvalidArgumentError:
        if scenario in registry.FAMILIES:
            return None, {'model': scenario}
        raise
    return path, read_parameters(path)


def declare_default(node, spec, defaults, path, name=None, **kwargs):
    """Declare ``spec`` (as ``name``) with the scenario's value as default; return its value."""
    name = spec.name if name is None else name
    try:
        default = spec.check(defaults.get(name, spec.default))
    except RectifierValueError as exc:
        raise InvalidArgumentError(f'scenario file {path}: {name}: {exc}') from None
    return declare_spec(node, spec, name=name, default=default, **kwargs)


def declare_model_parameters(node, scenario_spec, model_spec, read_only_family=False):
    """
    Declare ``scenario``, ``model`` and the family block ``<model>.*`` on ``node``.

    ``model_spec.choices`` may include ``''`` (no model: only the oscillator allows it).
    Returns the :class:`ModelSource`; explicit values of unknown ``<model>.`` names are
    logged as ignored.
    """
    scenario = declare_spec(node, scenario_spec, read_only=True)
    path, defaults = scenario_defaults(scenario)
    family = declare_default(node, model_spec, defaults, path, read_only=True)
    if family not in registry.FAMILIES:
        if family == '' and '' in (model_spec.choices or ()):
            return ModelSource(scenario, path, '', defaults)
        registry.family_module(family)          # raises with the known families
    for spec in registry.family_module(family).PARAMETERS:
        declare_default(node, spec, defaults, path, name=f'{family}.{spec.name}',
                        read_only=read_only_family)
    overrides = getattr(node, '_parameter_overrides', {})
    unknown = sorted(n for n in overrides
                     if n.startswith(f'{family}.') and not node.has_parameter(n))
    if unknown:
        node.get_logger().warning(f'ignoring unknown {family} parameters: ' + ', '.join(unknown))
    return ModelSource(scenario, path, family, defaults)


def family_values(family, values):
    """Return the bare ``{name: value}`` of the family block in flat ``values``."""
    module = registry.family_module(family)
    # A read-only empty array stays unset and reads as None: the schema default ([]).
    return {s.name: values[f'{family}.{s.name}'] for s in module.PARAMETERS
            if values.get(f'{family}.{s.name}') is not None}


def resolve(family, values, speed):
    """Return the resolved family parameters of flat node ``values`` (see the module doc)."""
    return family_parameters(family, family_values(family, values), speed)


def build_bundle(family, params):
    """Build the ModelBundle of resolved ``params``; raise InvalidArgumentError with a reason."""
    try:
        return registry.build_model(family, params)
    except RectifierValueError as exc:
        raise type(exc)(f'{family}: {exc}') from None
    except np.linalg.LinAlgError as exc:
        raise InvalidArgumentError(f'{family}: model cannot be built: {exc}') from None


def freeze(value):
    """Return a hashable copy of a parameter value (lists become tuples)."""
    if isinstance(value, (str, bytes)):
        return value
    try:
        return tuple(value)
    except TypeError:
        return value


def bundle_key(family, params):
    """Hashable key of a resolved parameter set (for caches of built models)."""
    return family, tuple(sorted((k, freeze(v)) for k, v in params.items()))
