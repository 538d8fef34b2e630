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

"""The parameter schema of the ``plant_sim`` node."""

from ..models.registry import ParameterSpec

DYNAMICS = ('bilinear', 'nonlinear')
INPUT_MODES = ('torque', 'shape')
#: The node's parameters, in declaration order (``scenario`` first).
NODE_PARAMETERS = (
    ParameterSpec('scenario', 'leech', 'scenario name (config/<name>.yaml), path of a scenario '
                  'YAML, or a model family name (its defaults): the defaults of model and '
                  '<model>.* (explicit values win, as in gait_planner); read-only'),
    ParameterSpec('dynamics', 'bilinear', 'bilinear (2.6) or nonlinear (2.3) plant',
                  choices=DYNAMICS),
    ParameterSpec('input_mode', 'torque', 'torque: effort is the input u; shape: '
                  'position/velocity is the commanded actuator displacement phi',
                  choices=INPUT_MODES),
    ParameterSpec('step_size', 0.001, 'fixed RK4 step (s); must not exceed the stability '
                  'limit of the plant nor the publish interval', min=1e-6, max=0.1),
    ParameterSpec('publish_rate', 100.0, 'rate of joint_states / odom / clock in simulated '
                  'time (Hz); rounded to a whole number of steps', min=0.1, max=10000.0),
    ParameterSpec('command_timeout', 0.5, 'hold the last command this long after the stream '
                  'stops (s, integrator time), then zero input / hold shape', min=0.0),
    ParameterSpec('publish_clock', False, 'publish /clock from the integrator time'),
    ParameterSpec('real_time_factor', 1.0, 'simulated seconds per wall second; 0 = as fast '
                  'as possible', min=0.0, max=1000.0),
    ParameterSpec('lockstep', True, 'with publish_clock and real_time_factor 0: never step '
                  'more than lockstep_lead command intervals past the newest command '
                  '(core/lockstep.py)'),
    ParameterSpec('lockstep_lead', 1.0, 'lockstep: how far (command intervals) the plant may '
                  'run ahead of the newest command', min=1.0, max=100.0),
    ParameterSpec('lockstep_timeout', 5.0, 'lockstep: longest wait for a command (wall s), '
                  'then step on without commands until the next one', min=0.0, max=60.0),
    ParameterSpec('joint_names', [], "actuator names in model order; empty = the model's",
                  kind='string_array'),
    ParameterSpec('servo_bandwidth', 200.0, 'shape mode joint servo: closed-loop pole '
                  '(rad/s); command streams faster than half of it are refused',
                  min=1e-3, max=1e6),
    ParameterSpec('servo_damping', 1.0, 'shape mode joint servo: damping ratio',
                  min=0.0, max=100.0),
    ParameterSpec('servo_feedforward', True, 'shape mode joint servo: add the command effort '
                  'as feedforward'),
    ParameterSpec('engage_time', 0.5, 'shape mode: blend from the current shape into a '
                  'command stream that starts (after start-up, ~/reset or a timeout) over '
                  'this time (s)', min=0.0, max=60.0),
    ParameterSpec('odom_frame', 'odom', 'Odometry header.frame_id and the /tf parent frame: '
                  'the pose of base_link at the nominal posture at the start and after '
                  '~/reset'),
    ParameterSpec('base_frame', 'base_link', 'Odometry child_frame_id and the /tf child frame '
                  '(REP 103: x from tail to head, models/base_link.py)'),
    ParameterSpec('publish_tf', True, 'publish the transform odom_frame -> base_frame on /tf '
                  '(tf2_msgs/TFMessage, the stamp and pose of odom)'),
)
