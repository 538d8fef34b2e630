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
Nonlinear refinement of optimal gaits (ROS-free): see :mod:`.refine`.

* :mod:`.chain`: the link chain (2.3) with prescribed actuated joints, body frame;
* :mod:`.fourier`: Fourier collocation, harmonic costs, complex-step derivatives;
* :mod:`.collocation`: the periodic steady state and its exact derivatives;
* :mod:`.symmetry`: posture symmetry and which constraints it implies;
* :mod:`.baselines`: periodic motions of gaits, the speed-corrected baselines;
* :mod:`.optimize`: the SQP problem; :mod:`.refine`: continuation and result;
* :mod:`.servo_check`: a gait's speed on the plant behind plant_sim's joint servo.
"""

from .refine import refine_gait, RefineResult

__all__ = ['refine_gait', 'RefineResult']
