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
Body orientation (section 4.1.2): z-y-x Euler angles phi_b = (yaw, roll, pitch).

:math:`R^\top = R_z(\alpha) R_y(\beta) R_x(\gamma)` maps body to inertial
coordinates, and the body angular velocity in the body frame is
:math:`\omega_b^b = R_\omega(\phi_b)\dot\phi_b`.  Roll :math:`\beta` is about
y (the swimming direction), pitch :math:`\gamma` about x.
"""

import numpy as np


def skew(a):
    """Cross-product matrix ``[a]x`` with ``[a]x b = a x b``."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


#: Generators [e_x]x, [e_y]x, [e_z]x.
EX, EY, EZ = skew((1.0, 0.0, 0.0)), skew((0.0, 1.0, 0.0)), skew((0.0, 0.0, 1.0))


def _rx(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation(phi):
    """R (inertial -> body) for phi = (yaw, roll, pitch); ``R.T = Rz Ry Rx``."""
    a, b, g = phi
    return (_rz(a) @ _ry(b) @ _rx(g)).T


def omega_map(phi):
    r""":math:`R_\omega(\phi_b)` of section 4.1.2: body angular velocity per phi_dot."""
    _, b, g = phi
    return np.array([[-np.sin(b), 0.0, 1.0],
                     [np.cos(b) * np.sin(g), np.cos(g), 0.0],
                     [np.cos(b) * np.cos(g), -np.sin(g), 0.0]])


#: R_omega at phi = 0: omega = (pitch_dot, roll_dot, yaw_dot).
OMEGA0 = omega_map((0.0, 0.0, 0.0))
#: dR/dphi_c at 0 (R = exp(-g EX) exp(-b EY) exp(-a EZ)).
DR = (-EZ, -EY, -EX)
#: d2R/dphi_c dphi_d at 0.
D2R = np.array([[EZ @ EZ, EY @ EZ, EX @ EZ],
                [EY @ EZ, EY @ EY, EX @ EY],
                [EX @ EZ, EX @ EY, EX @ EX]])
#: dR_omega/dphi_c at 0 (yaw, roll, pitch).
DOMEGA = (np.zeros((3, 3)),
          np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
          np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]))
