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
Model families and their parameter schemas.

Each model family (``smr``, ``link_chain``, ``batoid``) is a subpackage of
:mod:`rectifier_ros.models` whose ``__init__`` exposes

* ``PARAMETERS`` (from its ``params.py``): a tuple of :class:`ParameterSpec`
  (the schema the planner node declares as ROS parameters under
  ``<family>.<name>`` and the CLI's ``--set`` accepts), and
* ``build(params: dict) -> ModelBundle`` (from its ``build.py``): build the
  model from a complete dict ``{name: value}`` (defaults filled in by
  :func:`resolve_parameters`), raising
  :class:`~rectifier_ros.core.errors.InvalidModelError` with a reason when
  the values do not make a model.

The registry maps the family name to that module, imported lazily.
"""

from dataclasses import dataclass, field
import importlib

from ..core.errors import InvalidModelError

FAMILIES = {
    'smr': 'rectifier_ros.models.smr',
    'link_chain': 'rectifier_ros.models.link_chain',
    'batoid': 'rectifier_ros.models.batoid',
}


@dataclass(frozen=True)
class ParameterSpec:
    """
    One model parameter: name, default (its type is the parameter type), doc, range.

    ``default`` is a float, int, bool, str, or a list of floats / strings
    (an empty list of floats must be written ``[]`` with ``kind='double_array'``).
    """

    name: str
    default: object
    description: str
    min: float = None  # noqa: A003 - the natural field names of a range
    max: float = None  # noqa: A003
    choices: tuple = None
    kind: str = None

    @property
    def type_name(self):
        """One of bool, int, double, string, double_array, string_array."""
        if self.kind:
            return self.kind
        d = self.default
        if isinstance(d, bool):
            return 'bool'
        if isinstance(d, int):
            return 'int'
        if isinstance(d, float):
            return 'double'
        if isinstance(d, str):
            return 'string'
        if isinstance(d, (list, tuple)):
            if d and all(isinstance(x, str) for x in d):
                return 'string_array'
            return 'double_array'
        raise TypeError(f'unsupported default for {self.name}: {d!r}')

    def check(self, value):
        """Coerce ``value`` to this parameter's type and range, or raise InvalidModelError."""
        kind = self.type_name
        try:
            if kind == 'bool':
                if not isinstance(value, bool):
                    raise TypeError
                out = value
            elif kind == 'int':
                if isinstance(value, bool) or int(value) != value:
                    raise TypeError
                out = int(value)
            elif kind == 'double':
                if isinstance(value, bool):
                    raise TypeError
                out = float(value)
            elif kind == 'string':
                if not isinstance(value, str):
                    raise TypeError
                out = value
            elif kind == 'double_array':
                out = [float(x) for x in value]
            else:
                out = [str(x) for x in value]
        except (TypeError, ValueError):
            raise InvalidModelError(
                f'{self.name} must be of type {kind}, got {value!r}') from None
        if kind in ('int', 'double'):
            import math
            if not math.isfinite(out):
                raise InvalidModelError(f'{self.name} must be finite, got {out}')
            if self.min is not None and out < self.min:
                raise InvalidModelError(f'{self.name} = {out} is below its minimum {self.min}')
            if self.max is not None and out > self.max:
                raise InvalidModelError(f'{self.name} = {out} is above its maximum {self.max}')
        if kind == 'double_array':
            import math
            if not all(math.isfinite(x) for x in out):
                raise InvalidModelError(f'{self.name} must contain finite numbers only')
        if self.choices is not None and out not in self.choices:
            raise InvalidModelError(
                f'{self.name} = {out!r} is not one of {", ".join(map(str, self.choices))}')
        return out


@dataclass(frozen=True, eq=False)
class ModelBundle:
    """
    What a model family builds.

    Attributes
    ----------
    bilinear : BilinearRectifier
        The bilinear rectifier (2.6) at the nominal posture and speed.
    nonlinear : Plant or None
        The fully nonlinear plant (2.3), where the family has one.
    info : dict
        JSON-able facts about the model (e.g. nominal-posture residual,
        grid sizes, choices made where the reference is silent).
    extras : dict
        Family-specific objects (e.g. the batoid grid) for analyses and plots.

    """

    bilinear: object
    nonlinear: object = None
    info: dict = field(default_factory=dict)
    extras: dict = field(default_factory=dict)


def family_module(family):
    """Import and return the module of a model family."""
    try:
        path = FAMILIES[family]
    except KeyError:
        raise InvalidModelError(
            f'unknown model {family!r}; expected one of {", ".join(sorted(FAMILIES))}') from None
    return importlib.import_module(path)


def resolve_parameters(family, params=None):
    """
    Fill defaults and check every value against the family's schema.

    Unknown names raise :class:`InvalidModelError` naming them.
    """
    module = family_module(family)
    specs = {spec.name: spec for spec in module.PARAMETERS}
    params = dict(params or {})
    unknown = sorted(set(params) - set(specs))
    if unknown:
        raise InvalidModelError(
            f'unknown {family} parameter(s): {", ".join(unknown)}; '
            f'known: {", ".join(sorted(specs))}')
    out = {}
    for name, spec in specs.items():
        out[name] = spec.check(params[name]) if name in params else spec.check(spec.default)
    return out


def build_model(family, params=None):
    """Build a :class:`ModelBundle` of ``family`` from (partial) parameters."""
    module = family_module(family)
    return module.build(resolve_parameters(family, params))
