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
``base_link`` of a model: REP 103 body axes and the map between its twist and the model's.

The core keeps each model's own axes and signs (the leech swims head first at a
negative ``speed``); ROS wants ``base_link`` with +x forward (from tail to head),
+y to the left, +z up and yaw counter-clockwise about +z.  :func:`base_link_axes`
says, for a :class:`~rectifier_ros.models.registry.ModelBundle`, where base_link
lies in the model's body axes, and :class:`BaseLinkAxes` converts the planar
velocity triple ``(v1, v2, yaw_rate)`` of the model (v1, v2: its first two
velocity axes, m/s; yaw_rate: rad/s, counter-clockwise positive) to the base_link
twist ``(vx, vy, wz)`` and back.

What base_link is, per family:

* **link chain** (any posture and number of links, world or body frame): the
  centre of mass, with +x along the tail-to-head chord of the nominal posture,
  :math:`\alpha = \operatorname{atan2}` of (head - tail) in the model's axes (the
  body frame of :mod:`.link_chain.body_frame` coincides with the model's axes at
  the nominal posture, so :math:`\alpha` is the same in both).  The straight
  chain has its head at the -x end: :math:`\alpha = \pi`, so ``vx = -v1``,
  ``vy = -v2``, ``wz = yaw_rate``.  The bow ``(`` has its tail-to-head chord
  along -y: :math:`\alpha = -\pi/2`, and its planned axis (model x, broadside) is
  base_link +y.  A velocity with components ``v`` in the model's axes has base_link
  components :math:`R(-\alpha)v`; a rotation about z leaves the yaw rate as is.
* **batoid**: the body's centre of mass with +x along the body's swimming
  direction y (the head), +y = the body's -x (the left wing is at x < 0), +z =
  the body's z (:math:`\alpha = \pi/2`).  Its velocity axes are ordered (y, x, z)
  (``bundle.info['axes']``): v1 is forward, v2 is lateral (body x, so ``vy =
  -v2``) in the full reduction and heave (base_link z, outside the planar
  triple) in the symmetric one.  It has no yaw among its velocities.
* **disk-mass rectifier** (``smr``, p = 1, the velocity is the disk's angular
  velocity :math:`\varpi`): base_link is the disk itself, rotating about its axle
  at the origin; x, y are the mass coordinates :math:`\rho_1, \rho_2` and z =
  :math:`\rho_1\times\rho_2`.  In (3.9) the ground friction on the mass gives the
  terms :math:`+c\varpi S\rho` and :math:`+c\dot\rho^\top S\rho` with
  :math:`S = [[0, 1], [-1, 0]]`: a disk turning counter-clockwise at rate
  :math:`\Omega` about that z has :math:`\varpi = -\Omega` (the mass, fixed on the
  ground, moves at :math:`\dot\rho = -\Omega\hat z\times\rho = \Omega S\rho` in
  disk coordinates).  So ``wz = -v1``: the optimal counter-clockwise orbit of
  :math:`\rho` for :math:`\varpi > 0` (Lemma 4) turns the disk clockwise.  There is
  no linear motion.
* any other model (a bundle of no shipped family): its velocity axes are base_link's
  x, y (and z), ``alpha = 0``, kind ``'generic'``.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple

import numpy as np

from ..core.errors import InvalidModelError

#: Entries of the conversion matrix within this of 0 or +-1 are rounded to it (alpha
#: from the posture's geometry carries rounding, e.g. sin(pi) = 1.2e-16).
ROUND = 1e-12
#: Names of the planar twist components, in the order of the triple.
COMPONENTS = ('linear.x', 'linear.y', 'angular.z')


class CommandedAxis(NamedTuple):
    """The base_link twist component the model's first velocity axis lies along, and its sign."""

    component: str    # one of COMPONENTS
    sign: float       # +1.0 or -1.0: v1 = sign * that component

    def __str__(self):
        return f'{"+" if self.sign > 0 else "-"}{self.component}'


@dataclass(frozen=True, eq=False)
class BaseLinkAxes:
    """
    Where base_link lies in a model's axes (module docstring).

    Attributes
    ----------
    alpha : float
        Angle of base_link +x in the model's body axes (rad, counter-clockwise);
        0 for the disk-mass rectifier (its base_link is the disk).
    kind : str
        ``'planar'`` (link chain), ``'batoid'``, ``'disk'`` or ``'generic'``.
    matrix : (3, 3) ndarray
        ``(vx, vy, wz) = matrix @ (v1, v2, yaw_rate)``.
    description : str
        What base_link is for this model, in one sentence.

    """

    alpha: float
    kind: str
    matrix: np.ndarray
    description: str

    def twist_from_model(self, v1, v2=0.0, yaw_rate=0.0):
        """
        Return the base_link twist ``(vx, vy, wz)`` of the model's ``(v1, v2, yaw_rate)``.

        Raises ValueError for a component the model does not have (the disk: v2 and
        yaw_rate, its only velocity is v1; the symmetric batoid: its v2 is heave).
        """
        model = np.array((v1, v2, yaw_rate), dtype=float)
        missing = ~np.any(self.matrix != 0, axis=0) & (model != 0)
        if np.any(missing):
            names = [('v1', 'v2', 'yaw_rate')[i] for i in np.flatnonzero(missing)]
            raise ValueError(f'{self.description}: it has no {", ".join(names)} in the '
                             'base_link plane')
        vx, vy, wz = self.matrix @ model
        return float(vx), float(vy), float(wz)

    def model_from_twist(self, vx, vy=0.0, wz=0.0):
        """
        Return the model's ``(v1, v2, yaw_rate)`` of a base_link twist ``(vx, vy, wz)``.

        v1 is the model's first velocity axis in its own sign (the ``speed`` axis:
        negative = head first for the leech).  Raises ValueError for a twist the model
        cannot have (the disk: any linear velocity).
        """
        twist = np.array((vx, vy, wz), dtype=float)
        missing = ~np.any(self.matrix != 0, axis=1) & (twist != 0)
        if np.any(missing):
            names = [COMPONENTS[i] for i in np.flatnonzero(missing)]
            raise ValueError(f'{self.description}: it cannot move along {", ".join(names)}')
        v1, v2, yaw = self.matrix.T @ twist      # the matrix is orthogonal on its support
        return float(v1), float(v2), float(yaw)

    @property
    def commanded_axis(self):
        """Return the :class:`CommandedAxis` of the model's first velocity axis (largest entry)."""
        column = self.matrix[:, 0]
        i = int(np.argmax(np.abs(column)))
        return CommandedAxis(COMPONENTS[i], 1.0 if column[i] > 0 else -1.0)


def _rounded(matrix):
    out = np.array(matrix, dtype=float)
    for target in (0.0, 1.0, -1.0):
        out[np.abs(out - target) < ROUND] = target
    out.setflags(write=False)
    return out


def planar_matrix(alpha):
    """Return the map ``(v1, v2, yaw_rate) -> (vx, vy, wz)`` at ``alpha``: R(-alpha), yaw 1."""
    c, s = math.cos(alpha), math.sin(alpha)
    return _rounded([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def chain_alpha(chain, eta):
    """Angle (rad) of the tail-to-head chord of link angles ``eta`` in the model's axes."""
    pts = chain.link_positions(np.asarray(eta, dtype=float))
    d = pts[0] - pts[-1]
    if math.hypot(d[0], d[1]) <= 1e-6 * float(chain.length):
        raise InvalidModelError('the nominal posture closes on itself (head at the tail): '
                                'base_link has no tail-to-head axis')
    return math.atan2(d[1], d[0])


def base_link_axes(bundle):
    """Return the :class:`BaseLinkAxes` of a model bundle (module docstring)."""
    extras, info = bundle.extras, bundle.info
    chain = extras.get('chain')
    if chain is not None:
        frame = extras.get('body_frame')
        eta = frame.eta if frame is not None else np.asarray(info['eta'], dtype=float)
        alpha = chain_alpha(chain, eta)
        return BaseLinkAxes(alpha, 'planar', planar_matrix(alpha),
                            f'link chain ({info.get("posture", "posture")}): base_link at the '
                            'centre of mass, x along the nominal tail-to-head chord')
    family = info.get('family')
    if family == 'batoid':
        axes = list(info['axes'])
        lateral = -1.0 if len(axes) > 1 and axes[1] == 'x' else 0.0
        matrix = _rounded([[1.0, 0.0, 0.0], [0.0, lateral, 0.0], [0.0, 0.0, 0.0]])
        return BaseLinkAxes(math.pi / 2, 'batoid', matrix,
                            'batoid: base_link at the centre of mass, x along the swimming '
                            'direction (body y)')
    if family == 'smr':
        matrix = _rounded([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
        return BaseLinkAxes(0.0, 'disk', matrix,
                            'disk-mass rectifier: base_link is the disk, turning about its '
                            'axle (z = rho_1 x rho_2)')
    return BaseLinkAxes(0.0, 'generic', _rounded(np.eye(3)),
                        f'{bundle.bilinear.name}: base_link axes are its velocity axes')
