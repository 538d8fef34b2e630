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

"""Parameter schema of the batoid family (ROS parameters ``batoid.<name>``)."""

from ..registry import ParameterSpec

#: Negative values of these mean "from the formula of section 4.1.3".
AUTO = -1.0

PARAMETERS = (
    ParameterSpec('species', 'atlantic', 'ray species (sections 4.1.3; grid data Tables 4.1-4.3)',
                  choices=('atlantic', 'butterfly', 'cownose')),
    ParameterSpec('grid', 'rect',
                  'wing grid: rect (Table 4.1), radial (Table 4.2), radial_shifted '
                  '(staggered radial, Cownose in the reference) or simple (section 4.2.2)',
                  choices=('rect', 'radial', 'radial_shifted', 'simple')),
    ParameterSpec('aspect', 'high', 'simple wing aspect ratio: high (5 rows x 15 columns) '
                  'or low (15 x 5)', choices=('high', 'low')),
    ParameterSpec('simple_rows', 0, 'simple wing rows (0 = from aspect)', min=0, max=60),
    ParameterSpec('simple_columns', 0, 'simple wing columns (0 = from aspect)', min=0, max=60),
    ParameterSpec('simple_thickness', 0.005, 'uniform thickness of the simple wings and body '
                  '[m]', min=1e-4, max=0.1),
    ParameterSpec('stagger', 0.5, 'radial_shifted grid: joints of row k move toward the body by '
                  'frac(k * stagger) grid spacings', min=0.0, max=0.99),
    ParameterSpec('body_dof', 'free', "main body: 'free' (6 DOF, section 4.1) or 'surge' "
                  '(no rotation, translating along y only, section 4.2.2)',
                  choices=('free', 'surge')),
    ParameterSpec('reduction', 'full', "'full', or the 'symmetric' / 'antisymmetric' half "
                  'model (mirror-symmetric wing motion; section 3.1.2)',
                  choices=('full', 'symmetric', 'antisymmetric')),
    ParameterSpec('body_mass', 0.0, 'main body mass [kg] (0 = plate of the fitted thickness '
                  'over w_b x l_b)', min=0.0),
    ParameterSpec('body_inertia', [], 'main body principal inertia [Jx, Jy, Jz] [kg m^2] '
                  '(empty = from the thickness plate, scaled with body_mass)',
                  kind='double_array'),
    ParameterSpec('body_length', 0.0, 'main body length l_b [m] (0 = species value)', min=0.0),
    ParameterSpec('body_width', 0.06, 'main body width w_b [m]', min=1e-3, max=1.0),
    ParameterSpec('stiffness_mode', 'thickness', 'wing stiffness k(x, y): thickness '
                  '(k = coef * t) or uniform (k = coef)', choices=('thickness', 'uniform')),
    ParameterSpec('stiffness_coefficient', 0.0, 'stiffness coefficient (0 = bending-test '
                  'value of section 4.1.3 for the grid and mode; radial grids with the local '
                  'curvature frame use the recalibrated value, see docs/batoid.md)', min=0.0),
    ParameterSpec('stiffness_at', 'midpoint', 'where k(x, y) of (4.7) is evaluated: midpoint '
                  'of the two joints or the point mass', choices=('midpoint', 'point')),
    ParameterSpec('column_stiffness', 1.0, 'factor on the stiffness of the curvature across '
                  'rows (1 = as the reference)', min=0.0),
    ParameterSpec('curvature_frame', 'local', "curvature components of (4.6): 'local' "
                  '(bending/twist along each point pair; equal to the printed ratios on '
                  "rectangular grids) or 'xy' (the printed x/y ratios, zero denominators "
                  'dropped)', choices=('local', 'xy')),
    ParameterSpec('twist_weight', AUTO, 'weight of the twist curvature (c_xy, c_yx) in K and '
                  'T_c (negative = 1 for rays, 0 for the simple wings)', min=AUTO),
    ParameterSpec('quadratic_drag', 'taylor', "second-order drag Q_1 of (3.3): 'taylor' (the "
                  "coefficient of theta^T Q_1 theta, half the Hessian of Q(theta)) or 'hessian' "
                  '(the Hessian, the convention of K (4.8) and T_c (4.13); twice the added drag)',
                  choices=('taylor', 'hessian')),
    ParameterSpec('d2', 0.01, 'curvature damping D2 = d2 K [s]', min=0.0),
    ParameterSpec('rho', 1000.0, 'fluid density [kg/m^3]', min=1.0),
    ParameterSpec('mu', 1e-3, 'fluid viscosity [N s/m^2]', min=0.0),
    ParameterSpec('v_z', 0.4, 'operating normal velocity of the wing surface [m/s]', min=0.0),
    ParameterSpec('v_y', 0.0, 'nominal swimming speed [m/s] for a_b (0 = 2 l_b)', min=0.0),
    ParameterSpec('c_n', AUTO, 'normal fluid coefficient per point [N s/m] '
                  '(negative = 3 rho v_z d^2 / 2)', min=AUTO),
    ParameterSpec('c_t', AUTO, 'tangential fluid coefficient per point [N s/m] '
                  '(negative = 2.7 d sqrt(rho mu d v_z) / 2)', min=AUTO),
    ParameterSpec('a_b', AUTO, 'main body drag coefficient [N s/m] '
                  '(negative = 0.003 rho v_y A_b / 2)', min=AUTO),
)
