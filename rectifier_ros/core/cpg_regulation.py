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
A :class:`~rectifier_ros.core.twist_regulator.TwistRegulator` coupled to a CPG (no ROS).

:class:`CPGRegulation` reads what the CPG plays, feeds it to the regulator
with each odometry pose, and turns the regulator's command into the CPG's
trims (:meth:`~rectifier_ros.core.cpg.CPG.set_regulation`): the frequency
factor, and the offset bias :math:`\kappa g` with :math:`g_i =
-(\ell_i + \ell_{i+1})` for the joint between links :math:`i, i+1`
(:func:`curvature_direction`).  The factor the CPG plays is its frequency
state over the target's (:math:`\omega / (\omega_{\mathrm{gait}}\,s_{\mathrm{user}})`),
the curvature it plays the projection of its offset state's deviation from
the gait's offsets on :math:`g`.  The bounds passed to the regulator are the
CPG's: the largest factor that its joint velocity and acceleration limits
leave unscaled, and the curvature range its position limits leave.  While the
CPG fades in or out (stroke below :data:`FADED_IN` of its target) no window is
used.
"""

import math

import numpy as np

from .cpg_limits import frequency_factor_for_limits
from .twist_regulator import curvature_bounds, TwistRegulator


#: The stroke counts as faded in at this fraction of its target (sum over the joints).
FADED_IN = 0.95


def curvature_direction(half_lengths, actuated_joints=None):
    r"""Joint offsets per unit curvature, :math:`g_k = -(\ell_k + \ell_{k+1})` (1-based k)."""
    ell = np.asarray(half_lengths, dtype=float)
    g = -(ell[:-1] + ell[1:])
    if actuated_joints is None:
        return g
    return g[[int(k) - 1 for k in actuated_joints]]


class CPGRegulation:
    """
    The regulator between odometry and a CPG (module docstring).

    Parameters
    ----------
    regulator : TwistRegulator
    direction : (l,) array_like or None
        :func:`curvature_direction` of the driven joints; None: no curvature
        bias (the yaw rate is not regulated).
    frequency_ceiling : float
        Highest frequency (rad/s) the output may have (e.g. the command rate's).

    """

    def __init__(self, regulator=None, direction=None, frequency_ceiling=math.inf):
        """Couple ``regulator`` (a default one when None) to the CPG given to each call."""
        self.regulator = regulator or TwistRegulator()
        self.direction = None if direction is None else np.asarray(direction, dtype=float)
        self.frequency_ceiling = float(frequency_ceiling)
        self.user_scale = 1.0
        self._applied = (1.0, 0.0)

    def played(self, cpg):
        """Return ``(factor, curvature)`` the CPG plays now."""
        tg = cpg.target
        factor = cpg.omega / (tg.omega * self.user_scale)
        if self.direction is None or not cpg.running:
            return factor, 0.0
        g = self.direction
        return factor, float(g @ (cpg.offsets - tg.offset) / (g @ g))

    def on_odometry(self, cpg, time, x, y, yaw):
        """Take in a pose at ``time`` (the CPG's own clock or one in step with it)."""
        if cpg is None or cpg.target is None:
            return
        factor, kappa = self.played(cpg)
        self.regulator.add_sample(time, x, y, yaw, factor, kappa)

    def on_gait(self, cpg, time, target_twist=None):
        """
        Begin a new gait at ``time``; regulate to ``target_twist`` if given.

        No window may start within ``transition_hold`` of the CPG's transition
        time after it (the stroke is still changing).

        ``target_twist`` is ``(speed, yaw_rate)`` of the gait (base_link, REP 103);
        None: the gait's target is not known (yet), nothing is regulated.
        """
        if target_twist is not None:
            self.regulator.set_target(*target_twist, time)
        else:
            self.regulator.clear_target()
        if cpg is not None:
            hold = self.regulator.config.transition_hold * cpg.transition_time
            self.regulator.hold_until(time + hold, heading_from=time + cpg.transition_time)

    def update(self, cpg, time):
        """
        Run the regulator at ``time``; return the trims to apply, or None if unchanged.

        The trims are ``(frequency_factor, offset_bias)`` for
        :meth:`CPG.set_regulation`.
        """
        if cpg is None or cpg.target is None:
            return None
        tg = cpg.target
        if not cpg.running or np.sum(cpg.amplitudes) < FADED_IN * np.sum(cpg.target_amplitudes):
            self.regulator.hold_until(time)      # fading in or out: no window before now
        base = tg.omega * self.user_scale
        ceiling = self.frequency_ceiling / base
        limit = frequency_factor_for_limits(tg.amplitudes * cpg.amplitude_scale,
                                            base, cpg.limits, cpg.limit_margin)
        hi = min(ceiling, limit)
        k_range = None
        if self.direction is not None:
            k_range = curvature_bounds(tg.offset, tg.amplitudes, self.direction,
                                       cpg.limits.position, cpg.limit_margin)
        period = 2 * math.pi / max(cpg.omega, 1e-9)
        reg = self.regulator
        reg.update(time, period, (0.0, hi), k_range, steer=self.direction is not None)
        want = (reg.frequency_scale, reg.curvature)
        if want == self._applied:
            return None
        self._applied = want
        bias = None if self.direction is None else want[1] * self.direction
        return want[0], bias

    def status(self):
        """Return the regulator's :class:`~rectifier_ros.core.twist_regulator.RegulatorStatus`."""
        return self.regulator.status()
