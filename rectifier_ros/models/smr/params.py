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

"""The parameter schema of the SMR family (the ``smr.*`` parameters): (3.9)'s constants."""

from ..registry import ParameterSpec

PARAMETERS = (
    ParameterSpec('mass', 0.1, 'point mass m (kg)', min=1e-12),
    ParameterSpec('friction', 1.0, 'mass-disk friction coefficient c (N s/m)', min=1e-12),
    ParameterSpec('actuator_loss', 0.5, 'actuation loss d of the mass motion (N s/m)', min=0.0),
    ParameterSpec('bearing_friction', 0.2, 'disk bearing friction a (N m s)', min=1e-12),
    ParameterSpec('disk_inertia', 1.0, 'disk moment of inertia J (kg m^2)', min=1e-12),
)
