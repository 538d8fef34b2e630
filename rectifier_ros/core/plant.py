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
Plants: the right-hand sides that simulation integrates.

A plant is a rectifier written as (2.3) or (2.6) in the common form

.. math::

    \ddot\theta = f_\theta(\theta, \dot\theta, v, u), \qquad
    \dot v = f_v(\theta, \dot\theta, v), \qquad \dot w = v,

with state ``x = [theta (n), theta_dot (n), w (p), v (p)]``.  Two input
modes exist: *torque* (``u`` drives both equations) and *shape*
(:math:`\theta(t)` is prescribed and only the second equation is integrated,
as the reference does for its velocity tables).

:class:`BilinearPlant` implements (2.6) for any :class:`BilinearRectifier`;
the link chain's fully nonlinear plant (2.3) lives in
:mod:`rectifier_ros.models.link_chain`.

A plant may also offer a :class:`~rectifier_ros.kernels.TorqueKernel`
(:meth:`Plant.torque_kernel`): compiled, fused RK4 steps of torque mode that
:class:`~rectifier_ros.core.stepper.PlantStepper` uses instead of calling
:meth:`Plant.rhs_torque` from Python four times per step.  Both plants here
have one when a C compiler or numba is available (:mod:`rectifier_ros.kernels`;
:func:`build_kernel` builds it, and ``as_f64`` is the array layout it takes).
"""

import abc

import numpy as np

from .errors import InvalidArgumentError
from .model import BilinearRectifier
from .. import kernels
from ..kernels import as_f64, KernelArgumentError, TorqueKernel


__all__ = ['as_f64', 'BilinearPlant', 'build_kernel', 'Plant', 'TorqueKernel']


def build_kernel(builders, size, n_inputs, backend=None):
    """
    Return ``(TorqueKernel or None, problems)``: :func:`rectifier_ros.kernels.build_kernel`.

    ``builders`` maps ``'c'`` / ``'numba'`` to a function returning ``(rk4_run,
    rhs, data)``; ``backend`` is a key of :data:`rectifier_ros.kernels.BACKENDS`
    (default: the ``RECTIFIER_KERNEL`` environment).  An unknown backend name
    raises InvalidArgumentError naming it.
    """
    try:
        return kernels.build_kernel(builders, size, n_inputs, backend)
    except KernelArgumentError as exc:
        raise InvalidArgumentError(str(exc)) from None


class Plant(abc.ABC):
    """
    Interface of a rectifier that can be simulated.

    Subclasses set ``n`` (shape variables), ``p`` (spatial dimension),
    ``n_actuators``, ``eta`` (nominal posture, (n,)), ``B`` ((n, l), so that
    actuator displacements are ``B.T @ theta``) and ``name``.
    """

    n: int
    p: int
    n_actuators: int
    eta: np.ndarray
    B: np.ndarray
    name: str = 'plant'
    #: ``'bilinear'`` or ``'nonlinear'``.
    dynamics: str = 'bilinear'

    @abc.abstractmethod
    def accelerations(self, theta, theta_dot, v, u):
        """Return ``(theta_ddot, v_dot)`` under actuator input ``u`` (l,)."""

    @abc.abstractmethod
    def velocity_rate(self, theta, theta_dot, v):
        """Return ``v_dot`` (p,) for a prescribed shape motion (second equation)."""

    def torque_kernel(self, backend=None):
        """
        Return a :class:`~rectifier_ros.kernels.TorqueKernel` (compiled fused RK4 steps) or None.

        None (the default) means: integrate :meth:`rhs_torque` in Python.
        ``backend`` chooses the compiled form (see :func:`build_kernel`).
        """
        return None

    def com_offset(self, theta):
        """
        Offset from the tracked position ``w`` to the centre of mass (p,).

        ``w`` is the centre of mass for every plant shipped here, so zero.
        """
        return np.zeros(self.p)

    def initial_state(self, theta=None, theta_dot=None, w=None, v=None):
        """Return a state vector ``[theta, theta_dot, w, v]``."""
        x = np.zeros(2 * self.n + 2 * self.p)
        x[:self.n] = self.eta if theta is None else theta
        if theta_dot is not None:
            x[self.n:2 * self.n] = theta_dot
        if w is not None:
            x[2 * self.n:2 * self.n + self.p] = w
        if v is not None:
            x[2 * self.n + self.p:] = v
        return x

    def split(self, x):
        """Split a state into ``theta, theta_dot, w, v`` views."""
        n, p = self.n, self.p
        return x[:n], x[n:2 * n], x[2 * n:2 * n + p], x[2 * n + p:]

    def rhs_torque(self, t, x, u):
        """Time derivative of the full state under torque input ``u``."""
        theta, theta_dot, _, v = self.split(x)
        theta_ddot, v_dot = self.accelerations(theta, theta_dot, v, u)
        return np.concatenate((theta_dot, theta_ddot, v, v_dot))

    def rhs_shape(self, t, y, theta, theta_dot):
        """Time derivative of ``y = [w, v]`` under a prescribed shape."""
        v = y[self.p:]
        return np.concatenate((v, self.velocity_rate(theta, theta_dot, v)))


class BilinearPlant(Plant):
    r"""
    The bilinear rectifier (2.6) as a plant.

    .. math::

        J\ddot\vartheta = B u - D\dot\vartheta - K\vartheta - L(\vartheta) v,
        \qquad
        m\dot v = -A(\vartheta)^\top\dot\vartheta - Q(\vartheta) v.
    """

    dynamics = 'bilinear'

    def __init__(self, model: BilinearRectifier):
        self.model = model
        self.n = model.n
        self.p = model.p
        self.n_actuators = model.n_actuators
        self.eta = np.array(model.eta)
        self.B = np.array(model.B)
        self.name = model.name
        try:
            self._J_inv = np.linalg.inv(model.J)
        except np.linalg.LinAlgError:
            raise ValueError(f'{model.name}: J is singular; the bilinear model '
                             'cannot be integrated in torque mode') from None
        # Stack Lambda_i so that L(th) = (Lam_stack @ th).reshape(p, n).T.
        self._lam_stack = model.Lambda.reshape(model.p * model.n, model.n)
        self._q2 = model.Q2.reshape(model.p * model.p, model.n * model.n)
        self._kernels = {}
        #: Why compiled backends were not available (see :func:`build_kernel`).
        self.kernel_problems = []

    def torque_kernel(self, backend=None):
        """
        Return the compiled :class:`~rectifier_ros.kernels.TorqueKernel` of (2.6), or None.

        ``backend``: ``'auto'``, ``'c'`` (:mod:`rectifier_ros.kernels.bilinear_c`),
        ``'numba'`` (:mod:`rectifier_ros.kernels.bilinear_numba`) or ``'numpy'``
        (None); default the ``RECTIFIER_KERNEL`` environment.  Built (or loaded
        from the cache) on the first call for that backend.
        """
        key = backend or 'default'
        if key not in self._kernels:
            m, n, p = self.model, self.n, self.p
            args = (self._J_inv, m.B, m.D, m.K, m.Lambda, m.A0, m.Q0, m.Q1, m.Q2, self.eta,
                    float(m.m))

            def c_parts():
                from ..kernels import bilinear_c
                return bilinear_c.make_kernel(*args)

            def numba_parts():
                from ..kernels import bilinear_numba
                return bilinear_numba.make_kernel(*args)

            self._kernels[key], self.kernel_problems = build_kernel(
                {'c': c_parts, 'numba': numba_parts}, 2 * n + 2 * p, self.n_actuators, backend)
        return self._kernels[key]

    def _coupling(self, th):
        L = (self._lam_stack @ th).reshape(self.p, self.n).T
        return L

    def _drag(self, th):
        m = self.model
        quad = (self._q2 @ np.outer(th, th).ravel()).reshape(self.p, self.p)
        return m.Q0 + m.Q1 @ th + quad

    def accelerations(self, theta, theta_dot, v, u):
        m = self.model
        th = theta - self.eta
        L = self._coupling(th)
        force = m.B @ u - m.D @ theta_dot - m.K @ th - L @ v
        theta_ddot = self._J_inv @ force
        v_dot = -((m.A0 + L).T @ theta_dot + self._drag(th) @ v) / m.m
        return theta_ddot, v_dot

    def velocity_rate(self, theta, theta_dot, v):
        m = self.model
        th = theta - self.eta
        A = m.A0 + self._coupling(th)
        return -(A.T @ theta_dot + self._drag(th) @ v) / m.m
