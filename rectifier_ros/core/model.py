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
The bilinear rectifier (2.6) of Blair & Iwasaki.

.. math::

    J \ddot\vartheta + D \dot\vartheta + K \vartheta + L(\vartheta) v &= B u,\\
    m \dot v + A(\vartheta)^\top \dot\vartheta + Q(\vartheta) v &= 0,

with :math:`\vartheta = \theta - \eta` the shape perturbation about the nominal
posture :math:`\eta`, :math:`v \in \mathbb{R}^p` the centre-of-mass velocity,
:math:`L(\vartheta) = [\Lambda_1\vartheta, \dots, \Lambda_p\vartheta]`,
:math:`A(\vartheta) = A_0 + L(\vartheta)` and

.. math::

    Q(\vartheta)_{ik} = Q^{(0)}_{ik} + q_{ik}^\top \vartheta
                        + \vartheta^\top Q^{(2)}_{ik} \vartheta .

The locomotion direction is the first axis (:math:`v_o = \nu e_1`), so the
solver uses :math:`a_1 = Q^{(0)}_{11}`, :math:`Q_1 = Q^{(2)}_{11}` and
:math:`\Lambda_1` (3.3).  Actuator displacements are :math:`\phi = B^\top\theta`
(section 2.1.2: :math:`B = \partial\phi/\partial\theta`).
"""

from dataclasses import dataclass, field

import numpy as np

from .errors import InvalidModelError
from .validation import as_positive_scalar, as_real_array, check_psd, check_symmetric


@dataclass(frozen=True, eq=False)
class BilinearRectifier:
    r"""
    Matrices of the bilinear rectifier (2.6), validated on construction.

    Parameters
    ----------
    J, D, K : (n, n) array_like
        Inertia (symmetric positive semidefinite), damping ``D = D1 + D2``
        (symmetric positive semidefinite) and stiffness (symmetric).
    B : (n, l) array_like
        Actuator matrix, full column rank.
    Lambda : (p, n, n) array_like
        :math:`\Lambda_i` with :math:`L(\vartheta) e_i = \Lambda_i\vartheta`.
    Q0 : (p, p) array_like
        :math:`Q(0)`, symmetric with :math:`a_1 = Q0[0, 0] > 0`.
    m : float
        Total mass (or the disk inertia for the disk-mass rectifier), > 0.
    A0 : (n, p) array_like, optional
        :math:`A(0)`; it only enters simulation (zero cycle average).
    Q1 : (p, p, n) array_like, optional
        Linear coefficients of :math:`Q(\vartheta)`.
    Q2 : (p, p, n, n) array_like, optional
        Quadratic coefficients of :math:`Q(\vartheta)` (each symmetrized).
    eta : (n,) array_like, optional
        Nominal posture; default zero.
    shape_names, actuator_names : sequence of str, optional
        Names of the shape variables and of the actuators (joint names).
    weights : dict of str to (n, n) array_like, optional
        Named shape weightings :math:`W^\top W` available to objectives
        (e.g. ``'curvature'``: the batoid's :math:`T_c` (4.13)).
    name : str
        Human-readable model name.

    """

    J: np.ndarray
    D: np.ndarray
    K: np.ndarray
    B: np.ndarray
    Lambda: np.ndarray
    Q0: np.ndarray
    m: float
    A0: np.ndarray = None
    Q1: np.ndarray = None
    Q2: np.ndarray = None
    eta: np.ndarray = None
    shape_names: tuple = None
    actuator_names: tuple = None
    weights: dict = field(default_factory=dict)
    name: str = 'bilinear rectifier'

    def __post_init__(self):
        J = as_real_array(self.J, 'J', (None, None))
        n = J.shape[0]
        if n == 0 or J.shape[1] != n:
            raise InvalidModelError(f'J must be a nonempty square matrix, got shape {J.shape}')
        J = check_psd(check_symmetric(J, 'J'), 'J')
        D = check_psd(check_symmetric(as_real_array(self.D, 'D', (n, n)), 'D'), 'D')
        K = check_symmetric(as_real_array(self.K, 'K', (n, n)), 'K')
        B = as_real_array(self.B, 'B', (n, None))
        ell = B.shape[1]
        if ell == 0:
            raise InvalidModelError('B must have at least one column (actuator)')
        if np.linalg.matrix_rank(B) < ell:
            raise InvalidModelError(f'B ({n}x{ell}) must have full column rank: '
                                    'two actuators act along the same direction')
        Lam = as_real_array(self.Lambda, 'Lambda', (None, n, n))
        p = Lam.shape[0]
        if p == 0:
            raise InvalidModelError('Lambda must hold at least one matrix (p >= 1)')
        Q0 = check_symmetric(as_real_array(self.Q0, 'Q0', (p, p)), 'Q0')
        if Q0[0, 0] <= 0:
            raise InvalidModelError(
                f'Q0[0, 0] = a_1 must be positive (drag along the direction of motion), '
                f'got {Q0[0, 0]}')
        m = as_positive_scalar(self.m, 'm')
        A0 = np.zeros((n, p)) if self.A0 is None else as_real_array(self.A0, 'A0', (n, p))
        Q1 = (np.zeros((p, p, n)) if self.Q1 is None
              else as_real_array(self.Q1, 'Q1', (p, p, n)))
        if self.Q2 is None:
            Q2 = np.zeros((p, p, n, n))
        else:
            Q2 = as_real_array(self.Q2, 'Q2', (p, p, n, n))
            Q2 = 0.5 * (Q2 + np.swapaxes(Q2, -1, -2))
        eta = np.zeros(n) if self.eta is None else as_real_array(self.eta, 'eta', (n,))
        shape_names = self._names(self.shape_names, n, 'shape_names', 'theta')
        actuator_names = self._names(self.actuator_names, ell, 'actuator_names', 'joint')
        weights = {}
        for key, value in dict(self.weights or {}).items():
            w = check_symmetric(as_real_array(value, f'weights[{key!r}]', (n, n)),
                                f'weights[{key!r}]')
            weights[str(key)] = check_psd(w, f'weights[{key!r}]')
        for attr, value in (('J', J), ('D', D), ('K', K), ('B', B), ('Lambda', Lam),
                            ('Q0', Q0), ('m', m), ('A0', A0), ('Q1', Q1), ('Q2', Q2),
                            ('eta', eta), ('shape_names', shape_names),
                            ('actuator_names', actuator_names), ('weights', weights)):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, attr, value)
        for w in weights.values():
            w.setflags(write=False)

    @staticmethod
    def _names(names, count, label, prefix):
        if names is None:
            return tuple(f'{prefix}_{i + 1}' for i in range(count))
        names = tuple(str(x) for x in names)
        if len(names) != count:
            raise InvalidModelError(f'{label} has {len(names)} entries; expected {count}')
        if len(set(names)) != count:
            raise InvalidModelError(f'{label} must be unique')
        return names

    # -- sizes ---------------------------------------------------------------
    @property
    def n(self):
        """Return the number of shape variables (dimension of theta)."""
        return self.J.shape[0]

    @property
    def n_actuators(self):
        """Return the number of actuators ``l`` (columns of B)."""
        return self.B.shape[1]

    @property
    def p(self):
        """Spatial dimension of the centre-of-mass velocity."""
        return self.Lambda.shape[0]

    # -- quantities of (3.3)-(3.5) ---------------------------------------------
    @property
    def a1(self):
        """Drag coefficient along the direction of motion, ``Q0[0, 0]``."""
        return float(self.Q0[0, 0])

    @property
    def Qd(self):
        """Quadratic drag matrix ``Q_1`` of (3.3) (``Q2[0, 0]``)."""
        return self.Q2[0, 0]

    @property
    def skew(self):
        """Skew part of ``Lambda_1``: ``S(omega) = j omega skew`` (2.7), (3.5)."""
        lam = self.Lambda[0]
        return 0.5 * (lam - lam.T)

    @property
    def actuator_offset(self):
        """Actuator displacements at the nominal posture, ``B^T eta``."""
        return self.B.T @ self.eta

    def impedance(self, omega, speed):
        r"""
        Return :math:`Z(\omega) = \nu\Lambda_1 + K + j\omega D - \omega^2 J`.

        ``omega`` may be a scalar or a 1-D array (result stacked first).
        """
        w = np.asarray(omega, dtype=float)
        base = speed * self.Lambda[0] + self.K
        return (base + 1j * w[..., None, None] * self.D
                - (w ** 2)[..., None, None] * self.J)

    def transfer(self, omega, speed):
        r"""Return :math:`P(\omega) = Z(\omega)^{-1} B` of (3.5)."""
        Z = self.impedance(omega, speed)
        Bc = np.broadcast_to(self.B.astype(complex), Z.shape[:-1] + (self.n_actuators,))
        return np.linalg.solve(Z, Bc)

    def replace(self, **changes):
        """Return a copy with some fields replaced (validated again)."""
        fields = {k: getattr(self, k) for k in self.__dataclass_fields__}
        fields.update(changes)
        return BilinearRectifier(**fields)

    def drag_matrix(self, theta_pert):
        """Evaluate ``Q(vartheta)`` (p, p) at a perturbation ``vartheta``."""
        th = np.asarray(theta_pert, dtype=float)
        return (self.Q0 + self.Q1 @ th
                + np.einsum('i,abij,j->ab', th, self.Q2, th))

    def coupling_matrix(self, theta_pert):
        """Evaluate ``A(vartheta) = A0 + L(vartheta)`` (n, p)."""
        th = np.asarray(theta_pert, dtype=float)
        return self.A0 + np.einsum('aij,j->ia', self.Lambda, th)
