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
The plant sensitivities the twist regulator relies on (docs/regulation.md), as JSON.

On the nonlinear 18-link leech in the body frame (joints prescribed, heading and
centre of mass free: :class:`~rectifier_ros.models.link_chain.BodyFramePlant`),
:func:`rectifier_ros.core.simulate.simulate` in shape mode drives the planned
power gait's joint motion

* time-scaled by a frequency factor f (the shape unchanged): the period-averaged
  forward speed against f;
* biased by a uniform curvature :math:`\kappa`, :math:`\Delta\phi_i =
  -\kappa(\ell_i + \ell_{i+1})`: the yaw rate against :math:`\kappa`, and
  :math:`\sigma = \partial\bar\omega_z/\partial\kappa / \bar v`;
* on plants whose drag differs from the planner's model (normal drag x 1.3, both x 1.3).

Speeds are base_link forward (REP 103: the leech's model speed with the sign flipped).
"""

import json
import sys

import numpy as np

from rectifier_ros.core.cpg_regulation import curvature_direction
from rectifier_ros.core.gait import Gait
from rectifier_ros.core.simulate import simulate
from rectifier_ros.models.link_chain import BodyFramePlant, LinkChain
from rectifier_ros.scenarios import load_scenario

PERIODS = 8


def joint_gait(gait, factor=1.0, offsets=None):
    """Return the gait's joint motion as a gait of the joints (B = I), scaled and offset."""
    phi_hat = gait.B.T @ gait.theta_hat
    n = phi_hat.size
    eta = np.zeros(n) if offsets is None else np.asarray(offsets, dtype=float)
    return Gait(omega=gait.omega * factor, u_hat=np.zeros(n, complex), theta_hat=phi_hat,
                eta=eta, B=np.eye(n))


def measure(plant, gait):
    """Return base_link forward speed and yaw rate, averaged over the last half."""
    result = simulate(plant, gait, periods=PERIODS, mode='shape')
    avg = result.average_velocity()
    return float(-avg[0]), float(avg[2] / plant.frame.yaw_radius)


def main():
    """Print the sensitivities as JSON."""
    scenario = load_scenario('leech')
    chain = scenario.bundle.extras['chain']
    gait = scenario.plan().gait
    plant = BodyFramePlant(chain)
    out = {'speed_target': -gait.speed_target, 'frequency': gait.omega}
    speeds = {f: measure(plant, joint_gait(gait, f))[0] for f in (0.8, 1.0, 1.2, 1.3, 1.4)}
    out['speed_vs_factor'] = {str(f): v for f, v in speeds.items()}
    out['speed_per_factor'] = {str(f): v / f for f, v in speeds.items()}
    g = curvature_direction(chain.half_lengths)
    yaw = {}
    for kappa in (-2.0, -1.0, 1.0, 2.0, 3.0):
        v, w = measure(plant, joint_gait(gait, 1.0, kappa * g))
        yaw[str(kappa)] = {'speed': v, 'yaw_rate': w, 'sigma': w / (kappa * v)}
    v, w = measure(plant, joint_gait(gait, 1.3, 1.0 * g))
    yaw['1.0 at f 1.3'] = {'speed': v, 'yaw_rate': w, 'sigma': w / v}
    out['yaw_vs_curvature'] = yaw
    drag = {}
    for label, cn, ct in (('cn x1.3', 1.3, 1.0), ('cn, ct x1.3', 1.3, 1.3)):
        wrong = LinkChain.uniform(chain.n, chain.m, chain.length, 0.8 * cn, 0.1 * ct)
        drag[label] = measure(BodyFramePlant(wrong), joint_gait(gait))[0]
    out['speed_wrong_drag'] = drag
    json.dump(out, sys.stdout, indent=2)
    print()


if __name__ == '__main__':
    main()
