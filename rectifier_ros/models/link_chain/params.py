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

"""The parameter schema of the link chain family (the ``link_chain.*`` parameters)."""

import numpy as np

from .posture import POSTURE_RTOL
from ..registry import ParameterSpec

PARAMETERS = (
    ParameterSpec('n_links', 18, 'number of links n (total mass and length stay fixed)',
                  min=2, max=2000),
    ParameterSpec('mass', 0.0011, 'total mass m (kg); m_i = m/n', min=1e-15),
    ParameterSpec('length', 0.1073, 'total length (m); half-length of a link l_i = length/(2n)',
                  min=1e-12),
    ParameterSpec('cn_per_half_length', 0.8,
                  'normal drag c_n,i = cn_per_half_length * l_i, l_i the HALF-length '
                  '(N s/m^2; appendix 6.2: 0.8)', min=1e-15),
    ParameterSpec('ct_per_half_length', 0.1,
                  'tangential drag c_t,i = ct_per_half_length * l_i, l_i the HALF-length '
                  '(N s/m^2; appendix 6.2: 0.1)', min=0.0),
    ParameterSpec('inertia_rule', 'rod',
                  "link inertia: 'rod' = m_i l_i^2/3 (uniform rod of length 2 l_i), "
                  "'explicit' = link_inertia", choices=('rod', 'explicit')),
    ParameterSpec('link_inertia', 0.0,
                  'inertia of every link about its centre (kg m^2) when inertia_rule is '
                  '"explicit"', min=0.0),
    ParameterSpec('joint_stiffness', [], 'joint stiffness k_i (N m/rad): [] = none, one value '
                  'for all joints, or n-1 values; ignored if stiffness_from_posture',
                  kind='double_array'),
    ParameterSpec('joint_damping', [], 'joint damping d_i (N m s/rad): [] = none, one value '
                  'or n-1 values', kind='double_array'),
    ParameterSpec('posture', 'straight',
                  "nominal posture: 'straight' (eta = 0), 'bow' (eta linear from "
                  "pi - bow_end_angle to bow_end_angle) or 'explicit' (eta)",
                  choices=('straight', 'bow', 'explicit')),
    ParameterSpec('eta', [], "link angles (rad, n values) when posture is 'explicit'",
                  kind='double_array'),
    ParameterSpec('bow_end_angle', 0.068, 'end angle of the bow posture (rad)',
                  min=-np.pi, max=np.pi),
    ParameterSpec('stiffness_from_posture', False,
                  'solve the joint stiffness from the first condition of (2.5) at '
                  'nominal_speed'),
    ParameterSpec('nominal_speed', 0.0,
                  'speed nu (m/s) of v_o = nu e_1 for (2.5); the scenario loader sets it to '
                  'the scenario speed; 0 = not given', min=-100.0, max=100.0),
    ParameterSpec('posture_strict', True,
                  'reject a posture that is not nominal at nominal_speed (residual, normal '
                  'drag or negative stiffness beyond posture_tolerance)'),
    ParameterSpec('posture_tolerance', POSTURE_RTOL,
                  'relative tolerance of the nominal-posture checks', min=0.0, max=1.0),
    ParameterSpec('actuated_joints', [],
                  'actuated joints as 1-based joint numbers (joint i joins links i and i+1); '
                  '[] = all', kind='double_array'),
    ParameterSpec('joint_prefix', 'joint_', 'actuator names are <joint_prefix><joint number>'),
    ParameterSpec('frame', 'world',
                  "'world': shape = the n link angles, velocity = CoM velocity in world axes "
                  "(p = 2); 'body': shape = the n-1 joint angles, velocity = (forward, "
                  'lateral, radius of gyration x yaw rate) in body axes (p = 3, SE(2) '
                  'reduction)', choices=('world', 'body')),
)
