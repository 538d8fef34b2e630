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
``cmd_vel`` at the planner's boundary: a REP 103 twist of ``base_link`` -> the model's command.

``cmd_vel`` is REP 103 in ``base_link`` axes (``linear.x > 0`` forward, tail to head;
``angular.z > 0`` counter-clockwise seen from above).  The model plans in its own axes and
sign (the ``speed`` parameter: the model's first velocity axis; the leech swims head
first at negative speed).  :func:`model_command` converts with
:meth:`~rectifier_ros.models.base_link.BaseLinkAxes.model_from_twist` (for the leech
``speed = -linear.x``, ``yaw_rate = angular.z``) and sorts the input out: non-finite,
below the deadband (nothing to plan), across the planned axis (a gait moves along the
model's first axis only, so a velocity along its second axis cannot be planned), or a
command.  :func:`gait_twist` is the inverse, the REP 103 twist a gait was planned for.
"""

from dataclasses import dataclass
import math

from .messages import below_speed_floor

#: Kinds of :class:`Command`.
OK, NONFINITE, DEADBAND, REJECTED = 'ok', 'nonfinite', 'deadband', 'rejected'


@dataclass(frozen=True)
class Command:
    """A sorted cmd_vel: ``kind`` (module constants), model ``speed``, ``yaw_rate``, ``reason``."""

    kind: str
    speed: float = float('nan')
    yaw_rate: float = 0.0
    reason: str = ''


def model_command(axes, linear_x, linear_y, angular_z, deadband):
    """
    Return the :class:`Command` of a REP 103 twist (``base_link`` axes, m/s and rad/s).

    ``axes`` is the model's :class:`~rectifier_ros.models.base_link.BaseLinkAxes`;
    ``deadband`` the ``cmd_vel_deadband`` (m/s) below which a speed is no command.
    """
    values = (float(linear_x), float(linear_y), float(angular_z))
    if not all(math.isfinite(x) for x in values):
        return Command(NONFINITE, reason=f'non-finite cmd_vel (linear.x, linear.y, angular.z) '
                       f'= {values}')
    try:
        speed, across, yaw_rate = axes.model_from_twist(*values)
    except ValueError as exc:           # a twist component the model does not have
        return Command(REJECTED, reason=f'cmd_vel {_text(values)} rejected: {exc}')
    if abs(across) >= deadband and abs(across) > 0:
        return Command(REJECTED, reason=(
            f'cmd_vel {_text(values)} rejected: it asks for {across:g} m/s across the axis '
            'the model swims along; its gaits move along one axis, base_link '
            f'{axes.commanded_axis} (the speed parameter)'))
    if below_speed_floor(speed, deadband):
        return Command(DEADBAND, speed=speed, yaw_rate=yaw_rate)
    return Command(OK, speed=speed, yaw_rate=yaw_rate)


def _text(values):
    return 'linear.x {:g}, linear.y {:g}, angular.z {:g}'.format(*values).join('()')


def gait_twist(axes, speed, yaw_rate):
    """Return the REP 103 ``(linear.x, linear.y, angular.z)`` of a gait's targets (model axes)."""
    return tuple(float(x) for x in axes.twist_from_model(float(speed), 0.0, float(yaw_rate)))
