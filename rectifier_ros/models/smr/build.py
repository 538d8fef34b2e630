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

"""Build the SMR :class:`~rectifier_ros.models.registry.ModelBundle` from its parameters."""

from .model import smr_model
from ..registry import ModelBundle
from ...core.plant import BilinearPlant


def build(params):
    """Build the SMR model bundle from resolved :data:`PARAMETERS`."""
    model = smr_model(params['mass'], params['friction'], params['actuator_loss'],
                      params['bearing_friction'], params['disk_inertia'])
    plant = BilinearPlant(model)
    plant.dynamics = 'nonlinear'   # (3.9) is exactly bilinear: both dynamics coincide
    return ModelBundle(bilinear=model, nonlinear=plant,
                       info={'family': 'smr', 'actuator_unit': 'm',
                             'note': 'the SMR equations (3.9) are exactly bilinear'})
