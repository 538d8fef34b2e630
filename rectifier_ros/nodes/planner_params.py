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
The parameter schema of the ``gait_planner`` node.

These are the node's own parameters; the planning and model parameters come from
:data:`~rectifier_ros.scenarios.PLANNING_PARAMETERS` and the model family.
"""

from .plan_job import REFINE_MODES
from ..core.amplitude import AMPLITUDE_MEASURES
from ..models.registry import ParameterSpec
from ..scenarios import PLANNING_PARAMETERS

#: The node's own parameters, in declaration order.
NODE_PARAMETERS = (
    ParameterSpec('joint_names', [], "actuator names in model order ([] = the model's)",
                  kind='string_array'),
    ParameterSpec('plan_on_start', True, 'plan once when the node starts spinning'),
    ParameterSpec('replan_on_change', True,
                  're-plan after an accepted change of a planning or model parameter'),
    ParameterSpec('cmd_vel_min_interval', 0.2,
                  'minimum wall time between automatic re-plans (cmd_vel and parameter '
                  'changes), s; bursts are coalesced and the latest value wins',
                  min=0.0, max=3600.0),
    ParameterSpec('cmd_vel_deadband', 1e-3,
                  'cmd_vel linear.x with a smaller magnitude is ignored, and a speed '
                  'parameter with a smaller magnitude refused (m/s)',
                  min=0.0, max=100.0),
    ParameterSpec('cmd_vel_stamped', True,
                  'cmd_vel type: true = geometry_msgs/TwistStamped (the Jazzy '
                  'ros2_controllers convention), false = geometry_msgs/Twist'),
    ParameterSpec('max_shape_amplitude', 1.0,
                  'small-oscillation bound: refuse gaits whose amplitude (see '
                  'max_shape_amplitude_measure; rad for a link chain) exceeds it',
                  min=1e-9, max=1e6),
    ParameterSpec('max_shape_amplitude_measure', 'actuator_max',
                  'amplitude checked against max_shape_amplitude: shape_norm = ||theta_hat||, '
                  'shape_max = max |theta_hat_i|, actuator_max = max |phi_hat_i|, '
                  'actuator_norm = ||phi_hat||', choices=AMPLITUDE_MEASURES),
    ParameterSpec('allow_large_amplitude', False,
                  'publish gaits beyond max_shape_amplitude anyway'),
    ParameterSpec('yaw_rate', 0.0,
                  'target average yaw rate, rad/s, counter-clockwise positive (REP 103 and the '
                  "model's sign); nonzero needs a model that turns (a straight link chain)",
                  min=-100.0, max=100.0),
    ParameterSpec('min_turn_radius', 2.0,
                  'smallest turn radius |speed| / |yaw_rate| accepted, in body lengths '
                  '(0 = no bound)', min=0.0, max=1e6),
    ParameterSpec('refine', 'none',
                  'nonlinear = refine the bilinear optimum on the nonlinear link chain '
                  '(rectifier-gait plan --refine nonlinear); straight gaits only',
                  choices=REFINE_MODES),
)
#: Parameters fixed at start-up.
READ_ONLY = ('scenario', 'model')
#: Changes of these (and of every ``<family>.*``) re-plan when replan_on_change.
REPLAN_NAMES = frozenset(s.name for s in PLANNING_PARAMETERS) | {
    'joint_names', 'max_shape_amplitude', 'max_shape_amplitude_measure',
    'allow_large_amplitude', 'yaw_rate', 'min_turn_radius', 'refine'}
#: Plan outcomes (``status`` of the service answer and the diagnostics).
STATUSES = ('ok', 'invalid', 'infeasible', 'unbounded', 'boundary', 'amplitude', 'failed',
            'refine_failed', 'error')
