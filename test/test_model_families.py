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
The shape of the model families.

Every family in the registry is a subpackage ``models/<family>/`` whose
``PARAMETERS`` come from ``params.py`` and ``build`` from ``build.py``.  The
direction of imports between layers is checked by ``test_import_graph.py``.
"""

import importlib
from pathlib import Path

import pytest

from rectifier_ros.models.registry import FAMILIES

PACKAGE = Path(__file__).resolve().parent.parent / 'rectifier_ros'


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
