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

"""The parameter schema of the ``cpg_oscillator`` node, and its ``output`` parser."""

from ..core.errors import InvalidArgumentError
from ..models.registry import FAMILIES, ParameterSpec

OUTPUTS = ('joint_state', 'float64_multi_array', 'joint_trajectory')
TOPICS = {'joint_state': 'joint_commands', 'float64_multi_array': 'commands',
          'joint_trajectory': 'joint_trajectory'}

NODE_PARAMETERS = (
    ParameterSpec('rate_hz', 100.0, 'Command publication rate (Hz), node clock',
                  min=1.0, max=1000.0),
    ParameterSpec('transition_time', 2.0, 'Time (s) within which a new gait, scale, start or '
                  'stop settles (to 0.1 %)', min=0.05, max=60.0),
    ParameterSpec('amplitude_scale', 1.0, 'Scale of the planned amplitudes', min=0.0, max=5.0),
    ParameterSpec('frequency_scale', 1.0, 'Scale of the planned frequency',
                  min=0.05, max=20.0),
) + tuple(
    ParameterSpec(f'{kind}_limits', [], f'Symmetric {kind} limit per joint ({unit}); empty = '
                  'none, one value = every joint', kind='double_array')
    for kind, unit in (('position', 'rad or m'), ('velocity', 'rad/s or m/s'),
                       ('acceleration', 'rad/s^2 or m/s^2'))
) + (
    ParameterSpec('limit_margin', 0.1, 'Fraction of each limit kept free for transitions',
                  min=0.0, max=0.9),
    ParameterSpec('output', 'joint_state', 'Outputs: joint_state (joint_commands), '
                  'float64_multi_array (commands), joint_trajectory (joint_trajectory); a '
                  'string, a comma separated string or a string array'),
    ParameterSpec('window_duration', 1.0, 'Length (s) of each joint_trajectory window',
                  min=0.01, max=10.0),
    ParameterSpec('window_stop_deceleration', 0.0, 'joint_trajectory: 0 = each window ends '
                  'at the running velocity (the controller needs '
                  'allow_nonzero_velocity_at_trajectory_end); > 0 = a stop at this '
                  'deceleration (per s^2) is appended after each window, which the '
                  "controller's default settings accept", min=0.0, max=1e6),
    ParameterSpec('feedback_gain', 0.0, 'Phase entrainment gain (rad/s) from joint_states; '
                  '0 = off; at most the transition rate of transition_time', min=0.0, max=100.0),
    ParameterSpec('gait_timeout', 0.0, 'Fade to the nominal posture when no valid gait has '
                  'been received for this long (s, node clock); 0 = never',
                  min=0.0, max=86400.0),
    ParameterSpec('clock_timeout', 1.0, 'Fade to the nominal posture when the node clock has '
                  'not advanced (or is zero) for this long (s, wall clock)', min=0.05, max=60.0),
    ParameterSpec('autostart', True, 'Start oscillating as soon as a gait is received'),
    ParameterSpec('joint_names', [], 'Joints to drive, in output order; empty = those of the '
                  'first gait (gaits must then name exactly these joints)',
                  kind='string_array'),
    ParameterSpec('harmonic_tolerance', 1e-6, 'Relative residual beyond which a gait is '
                  'rejected as not a single harmonic', min=1e-12, max=0.1),
    ParameterSpec('planned_speed', 0.0, 'Speed (m/s) the planner predicts for the gait (the '
                  'message does not carry it); 0 = unknown', min=-100.0, max=100.0),
)
#: The twist regulator's parameters (:mod:`.regulator_link`).
REGULATOR_PARAMETERS = (
    ParameterSpec('regulator.enabled', True, 'Regulate the base_link twist from odom '
                  '(frequency scale for the speed, curvature bias for the yaw rate)'),
    ParameterSpec('regulator.speed_gain', 0.8, 'Fraction of the log speed error corrected '
                  'per gait period', min=0.0, max=1.0),
    ParameterSpec('regulator.yaw_gain', 0.7, 'Fraction of the yaw rate error corrected per '
                  'gait period', min=0.0, max=1.0),
    ParameterSpec('regulator.heading_gain', 0.3, 'Straight heading hold: fraction of the '
                  'heading error turned away per gait period', min=0.0, max=1.0),
    ParameterSpec('regulator.frequency_scale_min', 0.5, 'Lowest frequency factor',
                  min=0.05, max=1.0),
    ParameterSpec('regulator.frequency_scale_max', 2.0, 'Highest frequency factor (the '
                  'joint velocity / acceleration limits may lower it)', min=1.0, max=20.0),
    ParameterSpec('regulator.frequency_max', 90.0, 'Highest stream frequency (rad/s) the '
                  'frequency factor may reach: what the plant follows (plant_sim refuses a '
                  'stream above half its servo_bandwidth, 100 rad/s by default, and takes it '
                  'again below 90 % of that); 0 = only the command rate bounds it',
                  min=0.0, max=1e4),
    ParameterSpec('regulator.curvature_max', 10.0, 'Largest curvature bias (1/m)',
                  min=1e-6, max=1e3),
    ParameterSpec('regulator.yaw_sensitivity', -1.18, 'd(yaw rate)/d(curvature) per m/s of '
                  'forward speed (measured on the nonlinear leech: -1.18)', min=-100.0,
                  max=100.0),
    ParameterSpec('regulator.odom_timeout', 0.5, 'Hold the trims when odom is older than '
                  'this (s, node clock)', min=0.01, max=60.0),
    ParameterSpec('regulator.keep_on_new_target', True, 'Keep the frequency factor and '
                  'the curvature bias in proportion to the yaw rate for a new gait (else '
                  'start again from 1 and 0)'),
    ParameterSpec('regulator.transition_hold', 0.5, 'After a new gait, no correction from '
                  'a window that starts within this fraction of transition_time',
                  min=0.0, max=1.0),
)
#: The model parameters (read-only): see the docstring of :mod:`.cpg_oscillator`.
SCENARIO = ParameterSpec('scenario', '', 'scenario name (config/<name>.yaml) or path of a '
                         'scenario YAML: the defaults of model and <model>.* (explicit values '
                         'win, as in gait_planner); "" = none')
OPTIONAL_MODEL = ParameterSpec(
    'model', '', 'model family whose actuators are the driven joints (gaits naming other '
    'joints are refused); its parameters are <model>.<name>; "" = none: the joints of '
    'joint_names or of the first gait', choices=tuple(FAMILIES) + ('',))
#: Declaration beyond the schema: ``output`` takes a string or a string array
#: (checked by :func:`parse_outputs`), ``joint_names`` is checked by the validator.
DECLARE_OPTIONS = {
    'output': {'dynamic_typing': True,
               'constraints': 'one or more of: ' + ', '.join(OUTPUTS)},
    'joint_names': {'constraints': 'fixed at start-up'},
}


def parse_outputs(value):
    """Return the tuple of outputs named by a string, comma list or string array."""
    items = value.split(',') if isinstance(value, str) else list(value)
    out = tuple(str(x).strip() for x in items if str(x).strip())
    if not out:
        raise InvalidArgumentError(f'output must name at least one of {", ".join(OUTPUTS)}')
    bad = [x for x in out if x not in OUTPUTS]
    if bad:
        raise InvalidArgumentError(
            f'output {", ".join(bad)} unknown; expected one or more of {", ".join(OUTPUTS)}')
    if len(set(out)) != len(out):
        raise InvalidArgumentError('output lists an output twice')
    return out
