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
The simple mechanical rectifier (disk-mass system, section 3.2.1) as a model family.

Model family ``smr`` (see :mod:`rectifier_ros.models.registry`):
``PARAMETERS`` and ``build(params) -> ModelBundle``.  Modules: :mod:`.model`
(equation (3.9) as a bilinear rectifier), :mod:`.closed_form` (the optimal
gaits of Lemma 4), :mod:`.params` (the parameter schema), :mod:`.build`
(parameters -> bundle).
"""

from .build import build
from .closed_form import closed_form
from .model import ROTATION, smr_model
from .params import PARAMETERS

__all__ = ['PARAMETERS', 'ROTATION', 'build', 'closed_form', 'smr_model']
