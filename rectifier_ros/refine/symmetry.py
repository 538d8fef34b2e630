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
Symmetry of a link chain's nominal posture about its swimming axis (the x axis).

Two kinds, and what they mean for a gait of one sinusoid per joint:

* ``'half_period'``: the mirror :math:`y \to -y` maps the posture onto itself
  without reordering the links (every :math:`\eta_i - \eta_1 \in \{0, \pi\}`,
  e.g. straight).  Half a period later every joint angle is negated, which is
  the mirror image, so the period-averaged lateral velocity and yaw rate of
  the periodic motion vanish for *every* such gait: no constraint is needed
  (imposing one would give a constraint with a zero gradient).
* ``'mirror'``: the mirror maps link ``i`` onto link ``n + 1 - i``
  (:math:`\eta_i + \eta_{n+1-i}` the same for all i, e.g. the bow posture),
  with the link and joint parameters reversed alike.  A general gait then
  drifts sideways and turns; zero lateral velocity and zero yaw rate are
  constraints of the refinement.
* ``None``: neither.  The refinement then holds only the yaw rate at zero
  (a gait that turns has no period-averaged forward speed) and lets the
  body drift sideways.
"""

import numpy as np

#: Tolerance of the posture and parameter comparisons (rad, relative).
SYMMETRY_TOL = 1e-9


def _wrapped_equal(a, b, tol):
    return np.all(np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))) <= tol)


def posture_symmetry(system, tol=SYMMETRY_TOL):
    """Return ``'half_period'``, ``'mirror'`` or None for a joint-prescribed chain."""
    eta = system.eta
    c = system.chain
    if np.all(np.abs(np.sin(eta - eta[0])) <= tol):
        return 'half_period'
    total = eta + eta[::-1]
    if not _wrapped_equal(total, total[0], tol):
        return None
    for arr in (c.masses, c.half_lengths, c.inertias, c.cn, c.ct, c.stiffness, c.damping):
        arr = np.asarray(arr, dtype=float)
        if not np.allclose(arr, arr[::-1], rtol=tol, atol=0.0):
            return None
    n = system.n
    joints = set(getattr(system.plant, 'actuated', range(1, n)))
    if joints != {n - j for j in joints}:
        return None
    return 'mirror'
