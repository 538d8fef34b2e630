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

A plant may also offer a :class:`TorqueKernel` (:meth:`Plant.torque_kernel`):
compiled, fused RK4 steps of torque mode that
:class:`~rectifier_ros.core.stepper.PlantStepper` uses instead of calling
:meth:`Plant.rhs_torque` from Python four times per step.  Both plants here
have one when a C compiler or numba is available (:mod:`rectifier_ros.core.jit`).
"""

import abc
import time

import numpy as np

from .errors import InvalidArgumentError
from .model import BilinearRectifier


def as_f64(a):
    """
    Return ``a`` as a writeable, C-contiguous float64 array (a copy only if needed).

    Compiled kernels are specialized on array layout and writeability: anything
    else would trigger a fresh multi-second compilation.
    """
    arr = np.asarray(a, dtype=np.float64)
    if arr.flags.c_contiguous and arr.flags.writeable:
        return arr
    return np.array(arr, dtype=np.float64, order='C')


class TorqueKernel:
    """
    Compiled right-hand side and fused RK4 steps of one plant in torque mode.

    Binds the plant's constants to two compiled functions (C through ctypes or
    numba, :attr:`backend`) with the contract of
    :func:`rectifier_ros.models.link_chain_kernel.rk4_run`:
    ``rk4_run(*constants, x, h, U, G, count, u_out) -> steps taken`` and
    ``rhs(*constants, x, u, out, *scratch)``.  Construction compiles both (or
    loads them from the on-disk cache) by a warm-up call; :attr:`compile_seconds`
    is how long that took (with the C build, when :func:`build_kernel` made it).  Instances are not
    thread-safe (the right-hand side's scratch is shared).
    """

    def __init__(self, rk4_run, rhs, constants, scratch, size, n_inputs, backend='numba'):
        self._run = rk4_run
        self._rhs = rhs
        self._constants = tuple(constants)
        self._scratch = tuple(scratch)
        self.size = int(size)
        self.n_inputs = int(n_inputs)
        self.backend = str(backend)
        #: A (0, size) gain: no state feedback.
        self.no_feedback = np.zeros((0, self.size))
        start = time.perf_counter()
        x = np.zeros(self.size)
        self.rhs(x, np.zeros(self.n_inputs))
        self.run(x, 1e-3, np.zeros((1, self.n_inputs)), self.no_feedback, 0,
                 np.zeros(self.n_inputs))
        self.compile_seconds = time.perf_counter() - start

    def rhs(self, x, u):
        """Return ``dx/dt`` (a new array) at state ``x`` under input ``u``."""
        x, u = as_f64(x), as_f64(u)
        if x.shape != (self.size,) or u.shape != (self.n_inputs,):
            raise InvalidArgumentError(f'kernel rhs: x must be ({self.size},) and u '
                                       f'({self.n_inputs},), got {x.shape} and {u.shape}')
        out = np.empty(self.size)
        self._rhs(*self._constants, x, u, out, *self._scratch)
        return out

    def run(self, x, h, U, G, count, u_out):
        """
        Advance ``x`` (float64, C-contiguous, writeable) in place; see the class docstring.

        ``U`` is (1, l) (held) or (2 count + 1, l) (inputs at t, t + h/2, t + h,
        ...), ``G`` (l, m) with ``u = U[row] - G @ x[:m]`` or :attr:`no_feedback`;
        ``u_out`` (l,) receives the last stage's input.  Returns the number of
        steps taken (fewer than ``count`` if the next state was not finite).
        Shapes are checked (the compiled code trusts them).
        """
        count = int(count)
        ell = self.n_inputs
        if not (_ok(x, (self.size,)) and _ok(u_out, (ell,)) and _ok(U) and _ok(G)
                and U.shape[1] == ell and U.shape[0] in (1, 2 * count + 1)
                and (G.shape[0] == 0 or (G.shape[0] == ell and G.shape[1] <= self.size))):
            raise InvalidArgumentError(
                f'kernel run: x ({self.size},), U (1 or 2 count + 1, {ell}), G (0 or {ell}, '
                f'<= {self.size}), u_out ({ell},) float64 C-contiguous writeable; got '
                f'{np.shape(x)}, {np.shape(U)}, {np.shape(G)}, {np.shape(u_out)}')
        return int(self._run(*self._constants, x, float(h), U, G, count, u_out))


def _ok(a, shape=None):
    return (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous
            and a.flags.writeable and (shape is None and a.ndim == 2 or a.shape == shape))


def build_kernel(builders, size, n_inputs, backend=None):
    """
    Return ``(TorqueKernel or None, problems)`` from the first backend that builds.

    ``builders`` maps ``'c'`` / ``'numba'`` to a function returning ``(rk4_run,
    rhs, constants, scratch)``, raising ImportError when its backend is
    unavailable; the order comes from :func:`rectifier_ros.core.jit.backend_order`
    (``backend``: one of its keys, default the ``RECTIFIER_KERNEL`` environment).
    ``problems`` lists why each backend tried before failed.
    """
    from .jit import backend_order
    problems = []
    for name in backend_order(backend):
        start = time.perf_counter()
        try:
            parts = builders[name]()
        except ImportError as exc:
            problems.append(f'{name}: {exc}')
            continue
        kern = TorqueKernel(*parts, size, n_inputs, backend=name)
        kern.compile_seconds = time.perf_counter() - start
        return kern, problems
    return None, problems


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
        Return a :class:`TorqueKernel` (compiled fused RK4 steps) or None.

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
        Return the compiled :class:`TorqueKernel` of (2.6), or None (numpy only).

        ``backend``: ``'auto'``, ``'c'``, ``'numba'`` or ``'numpy'`` (default: the
        ``RECTIFIER_KERNEL`` environment, see :mod:`rectifier_ros.core.jit`).
        Built (or loaded from the cache) on the first call for that backend.
        """
        key = backend or 'default'
        if key not in self._kernels:
            m, n, p = self.model, self.n, self.p
            arrays = (self._J_inv, m.B, m.D, m.K, m.Lambda, m.A0, m.Q0, m.Q1, m.Q2, self.eta)

            def c_parts():
                from . import bilinear_ckernel
                return bilinear_ckernel.make_kernel(*arrays, float(m.m))

            def numba_parts():
                from . import bilinear_kernel as bk
                constants = tuple(as_f64(a) for a in arrays) + (float(m.m),)
                scratch = (np.zeros((p, n)), np.zeros(n), np.zeros((p, p)), np.zeros(n))
                return bk.rk4_run, bk.rhs, constants, scratch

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
