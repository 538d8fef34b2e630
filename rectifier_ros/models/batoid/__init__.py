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
The flapping-wing (batoid) rectifier of chapter 4.

Model family ``batoid`` (see :mod:`rectifier_ros.models.registry`):
``PARAMETERS`` and ``build(params) -> ModelBundle``.  Modules: ``data``
(tables), ``grids``, ``geometry`` (normals, curvature, B), ``mass``,
``rotation``, ``mechanics`` (energy, fluid force, bilinearization),
``build`` (assembly, reductions), ``analyses`` (modes, basic, observed and
optimal gaits).
"""

from .build import build
from .params import PARAMETERS

__all__ = ['PARAMETERS', 'build']
