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
The shape of the model families and the direction of imports around them.

Every family in the registry is a subpackage ``models/<family>/`` whose
``PARAMETERS`` come from ``params.py`` and ``build`` from ``build.py``; no
module of ``core/`` or ``models/`` imports plots, the command line or rclpy,
and ``plots/`` imports no command line.  Imports are read from the source
(relative imports resolved), so a lazy import inside a function counts too.
"""

import ast
import importlib
from pathlib import Path

import pytest

from rectifier_ros.models.registry import FAMILIES

PACKAGE = Path(__file__).resolve().parent.parent / 'rectifier_ros'


def _imports(path):
    """Absolute names of every module ``path`` imports (relative imports resolved)."""
    parts = ('rectifier_ros',) + path.relative_to(PACKAGE).with_suffix('').parts
    package = parts[:-1]            # a module's package; for __init__, the package itself
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else ()
            module = '.'.join(base + ((node.module,) if node.module else ()))
            names.add(module)
            names.update(f'{module}.{alias.name}' for alias in node.names)
    return names


def _modules(folder):
    return sorted((PACKAGE / folder).rglob('*.py'))


def test_resolver_reads_relative_imports():
    names = _imports(PACKAGE / 'plots' / 'batoid.py')
    assert 'rectifier_ros.models.batoid.analyses' in names
    assert 'rectifier_ros.plots.figure' in names


@pytest.mark.parametrize('folder,forbidden', [
    ('core', ('rectifier_ros.models', 'rectifier_ros.plots', 'rectifier_ros.cli',
              'rectifier_ros.commands', 'rectifier_ros.nodes', 'rclpy')),
    ('models', ('rectifier_ros.plots', 'rectifier_ros.cli', 'rectifier_ros.commands',
                'rectifier_ros.scenarios', 'rectifier_ros.nodes', 'rclpy')),
    ('plots', ('rectifier_ros.cli', 'rectifier_ros.commands', 'rectifier_ros.nodes', 'rclpy')),
])
def test_lower_layers_do_not_import_upper_ones(folder, forbidden):
    offending = {}
    for path in _modules(folder):
        bad = sorted(n for n in _imports(path)
                     if any(n == f or n.startswith(f + '.') for f in forbidden))
        if bad:
            offending[str(path.relative_to(PACKAGE))] = bad
    assert not offending


@pytest.mark.parametrize('family', sorted(FAMILIES))
def test_every_family_has_the_same_shape(family):
    folder = PACKAGE / 'models' / family
    assert (folder / '__init__.py').is_file()
    module = importlib.import_module(FAMILIES[family])
    assert module.__name__ == f'rectifier_ros.models.{family}'
    params = importlib.import_module(f'{module.__name__}.params')
    build = importlib.import_module(f'{module.__name__}.build')
    assert module.PARAMETERS is params.PARAMETERS
    assert module.build is build.build
