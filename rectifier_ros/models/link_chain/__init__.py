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

r"""
The link chain rectifier (section 3.2.2, appendix 6.2) as a model family.

Model family ``link_chain`` (see :mod:`rectifier_ros.models.registry`):
``PARAMETERS`` and ``build(params) -> ModelBundle``.  Modules:

* :mod:`.model`: :class:`LinkChain` (per-link parameters, the matrices of
  appendix 6.2, link positions for plots);
* :mod:`.plant`: :class:`LinkChainPlant`, the fully nonlinear equations of
  motion (2.3) as a fast :class:`~rectifier_ros.core.plant.Plant`;
* :mod:`.bilinear`: the bilinear rectifier (2.6) at any posture, the literal
  appendix formulas and the straight-posture shortcut;
* :mod:`.posture`: nominal postures and stiffness from (2.5);
* :mod:`.body_frame`: the chain reduced by SE(2) (heading, joint-angle shape,
  body velocity) and its nonlinear plant; :mod:`.body_bilinear`: its bilinear
  rectifier (2.6) with p = 3 at any posture (``frame: body``);
* :mod:`.turning`: turning gaits (curved posture by a root find on the yaw rate);
* :mod:`.params`: the parameter schema; :mod:`.build`: parameters -> bundle.
"""

from .bilinear import appendix_matrices, bilinear_matrices, bilinearize, straight_matrices
from .body_bilinear import body_bilinearize
from .body_frame import BodyFrame, BodyFramePlant, world_path
from .build import build, posture_from_parameters
from .model import joint_matrices, LinkChain
from .params import PARAMETERS
from .plant import actuated_columns, LinkChainPlant
from .posture import (bow_posture, check_posture, nominal_stiffness, POSTURE_RTOL, PostureCheck,
                      straight_posture)

__all__ = [
    'PARAMETERS', 'build', 'LinkChain', 'LinkChainPlant', 'PostureCheck', 'POSTURE_RTOL',
    'appendix_matrices', 'actuated_columns', 'bilinear_matrices', 'bilinearize', 'bow_posture',
    'check_posture', 'joint_matrices', 'nominal_stiffness', 'straight_matrices',
    'straight_posture', 'posture_from_parameters', 'BodyFrame', 'BodyFramePlant',
    'body_bilinearize', 'world_path',
]
