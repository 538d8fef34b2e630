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
Nominal postures (2.5) of the link chain.

A posture :math:`\eta` is nominal at :math:`v_o = \nu e_1` if

.. math::

    R(\eta)^\top\Gamma N(\eta)v_o + BK_oB^\top\eta = 0, \qquad
    \delta = N(\eta)^\top\Gamma N(\eta) v_o \parallel v_o .

The first condition is n equations for the n - 1 stiffnesses; with
:math:`\phi = B^\top\eta` it reads :math:`B\,\mathrm{diag}(\phi)\,k =
-A_0 v_o` (:math:`A_0 = R^\top\Gamma N` at :math:`\eta`) and is solved in
the least-squares sense.  Since :math:`e^\top B = 0`, its residual is the
component along :math:`e`: the net drag torque on the body, which no joint
stiffness can balance.  The elastic torque acts on the joint angles with zero
rest angle (a straight body at rest), as in the reference's bow posture: a
straight body bent by the drag.
"""

from dataclasses import dataclass

import numpy as np

from .bilinear import bilinear_matrices
from ...core.errors import InvalidModelError

#: Default relative tolerance of the nominal-posture checks.
POSTURE_RTOL = 1e-6


def straight_posture(n):
    r"""Return the straight posture :math:`\eta = 0` (all links along +x, head at -x)."""
    return np.zeros(int(n))


def bow_posture(n, end_angle=0.068):
    """Return the bow posture of section 3.2.2: eta linear from pi - end_angle to end_angle."""
    return np.linspace(np.pi - float(end_angle), float(end_angle), int(n))


@dataclass(frozen=True)
class PostureCheck:
    r"""
    Outcome of the nominal-posture conditions (2.5) at speed ``nu``.

    Attributes
    ----------
    stiffness : (n-1,) ndarray
        Joint stiffnesses (N m/rad): solved (least squares) or the given ones.
    residual : (n,) ndarray
        :math:`R^\top\Gamma N v_o + BK_oB^\top\eta` (N m).
    torque_scale : float
        Reference torque :math:`|\nu|\sum_i c_{n_i}\sum_i\ell_i` (N m).
    drag : (2,) ndarray
        Net drag :math:`\delta` (N).
    solved : bool
        Whether ``stiffness`` was solved from the first condition.

    """

    stiffness: np.ndarray
    residual: np.ndarray
    torque_scale: float
    drag: np.ndarray
    solved: bool

    @property
    def relative_residual(self):
        """``||residual|| / torque_scale``."""
        return float(np.linalg.norm(self.residual) / self.torque_scale)

    @property
    def relative_normal_drag(self):
        """``|delta_2| / |delta_1|``: zero when the drag is along the motion."""
        return float(abs(self.drag[1]) / max(abs(self.drag[0]), np.finfo(float).tiny))

    @property
    def negative_joints(self):
        """1-based numbers of joints whose stiffness is negative (beyond rounding)."""
        scale = max(np.max(np.abs(self.stiffness), initial=0.0), np.finfo(float).tiny)
        return tuple(int(i) + 1 for i in np.flatnonzero(self.stiffness < -1e-9 * scale))

    def problems(self, rtol=POSTURE_RTOL):
        """Reasons (empty when none) why the posture is not nominal."""
        out = []
        if self.relative_residual > rtol:
            out.append(
                f'the first condition of (2.5) leaves a residual of '
                f'{self.relative_residual:.3g} (relative to the drag torque scale '
                f'{self.torque_scale:.3g} N m; tolerance {rtol:g}): the drag torques of '
                'this posture cannot be balanced by joint stiffness')
        if self.relative_normal_drag > rtol:
            out.append(
                f'the net drag is not along the motion (second condition of (2.5)): '
                f'delta = ({self.drag[0]:.3g}, {self.drag[1]:.3g}) N, normal/tangential = '
                f'{self.relative_normal_drag:.3g} > {rtol:g}')
        if self.solved and self.negative_joints:
            joints = ', '.join(map(str, self.negative_joints))
            out.append(f'the posture needs negative stiffness at joint(s) {joints} '
                       '(unphysical; try the opposite speed sign)')
        return out

    def raise_if_invalid(self, rtol=POSTURE_RTOL):
        """Raise :class:`InvalidModelError` listing :meth:`problems`, if any."""
        problems = self.problems(rtol)
        if problems:
            raise InvalidModelError('posture is not nominal: ' + '; '.join(problems))

    def summary(self):
        """JSON-able facts for ``ModelBundle.info``."""
        return {
            'stiffness': [float(k) for k in self.stiffness],
            'stiffness_solved': self.solved,
            'residual_relative': self.relative_residual,
            'residual_max': float(np.max(np.abs(self.residual))),
            'drag': [float(x) for x in self.drag],
            'normal_drag_relative': self.relative_normal_drag,
            'negative_stiffness_joints': list(self.negative_joints),
        }


def _setup(chain, eta, speed):
    eta = np.array(eta, dtype=float).reshape(-1)
    try:
        nu = float(speed)
    except (TypeError, ValueError):
        raise InvalidModelError(f'nominal speed must be a number, got {speed!r}') from None
    if not np.isfinite(nu) or nu == 0:
        raise InvalidModelError(f'nominal speed must be finite and nonzero, got {speed!r}')
    mats = bilinear_matrices(chain, eta)
    scale = abs(nu) * float(np.sum(chain.cn)) * float(np.sum(chain.half_lengths))
    return eta, nu, mats, scale


def check_posture(chain, eta, speed):
    """Evaluate (2.5) for the chain's own stiffness at posture ``eta`` and speed ``speed``."""
    eta, nu, mats, scale = _setup(chain, eta, speed)
    residual = nu * mats['A0'][:, 0] + chain.K @ eta
    return PostureCheck(np.array(chain.stiffness), residual, scale, nu * mats['Q0'][:, 0],
                        solved=False)


def nominal_stiffness(chain, eta, speed, strict=False, rtol=POSTURE_RTOL):
    r"""
    Joint stiffnesses that make ``eta`` an equilibrium at ``v_o = speed e_1`` (2.5).

    Least squares on :math:`B\,\mathrm{diag}(B^\top\eta)\,k = -\nu A_0e_1`; a
    joint that is straight at ``eta`` (zero angle) gets the minimum-norm value 0.
    With ``strict`` an :class:`InvalidModelError` is raised when the residual or
    the normal drag exceeds ``rtol`` or a stiffness is negative.
    """
    eta, nu, mats, scale = _setup(chain, eta, speed)
    phi = chain.B.T @ eta
    rhs = -nu * mats['A0'][:, 0]
    k, *_ = np.linalg.lstsq(chain.B * phi[None, :], rhs, rcond=None)
    residual = chain.B @ (phi * k) - rhs
    out = PostureCheck(k, residual, scale, nu * mats['Q0'][:, 0], solved=True)
    if strict:
        out.raise_if_invalid(rtol)
    return out
