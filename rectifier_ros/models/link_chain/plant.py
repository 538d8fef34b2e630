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
The fully nonlinear link chain rectifier (2.3) with appendix 6.2 as a plant.

.. math::

    J(\theta)\ddot\theta + C(\theta,\dot\theta)\dot\theta + BK_oB^\top\theta
    + BD_oB^\top\dot\theta + R^\top\Gamma(R\dot\theta + N\dot w) = B_a u,
    \qquad m\ddot w + N^\top\Gamma(R\dot\theta + N\dot w) = 0,

with :math:`B_a` the actuated columns of :math:`B`.  The right-hand side uses
complex numbers for the planar vectors: with :math:`z_i = e^{j\theta_i}`,
link-centre velocities are :math:`\dot Z = -jF(z\circ\dot\theta) + (v_x +
jv_y)` (the rows of :math:`G_\theta`), link-frame velocities
:math:`b = \bar z\circ\dot Z = v_t + jv_n` (that is :math:`\Omega_\theta`),
drag forces :math:`f = z\circ(c_t\Re b + jc_n\Im b)` (3.11), their
generalized torque :math:`\Re[\bar z\circ(jF^\top f)] + C_nL^2\dot\theta/3`
(:math:`R^\top\Gamma\xi`) and net force :math:`\sum_i f_i`
(:math:`N^\top\Gamma\xi`).  :math:`J(\theta)_{ij} = J_i\delta_{ij} +
H_{ij}\cos(\theta_i - \theta_j)` and the Coriolis term
:math:`\sum_j H_{ij}\sin(\theta_i-\theta_j)\dot\theta_j^2 =
\Re[\bar z\circ jH(z\circ\dot\theta^2)]` shares one matrix product with the
drag.  One right-hand side is about fifteen small numpy calls and one LAPACK
Cholesky solve (the per-call overhead, ~0.5-1 us, dominates at n = 18).

:meth:`LinkChainPlant.torque_kernel` is the same right-hand side compiled, in
O(n) (C: :mod:`rectifier_ros.kernels.link_chain_c`, or numba:
:mod:`rectifier_ros.kernels.link_chain_numba`), with
fused RK4 steps: what :class:`~rectifier_ros.core.stepper.PlantStepper`
integrates in torque mode when a C compiler or numba is available.
"""

import numpy as np
from scipy.linalg import lapack

from .model import LinkChain
from ...core.errors import InvalidModelError
from ...core.plant import build_kernel, Plant

_POSV = lapack.get_lapack_funcs('posv', dtype=np.float64)


def actuated_columns(n, actuated_joints):
    """Return sorted 0-based joint indices from 1-based joint numbers (None = all)."""
    if actuated_joints is None or len(actuated_joints) == 0:
        return np.arange(n - 1)
    out = []
    for j in actuated_joints:
        try:
            k = int(j)
        except (TypeError, ValueError):
            raise InvalidModelError(f'actuated_joints entries must be joint numbers, got {j!r}'
                                    ) from None
        if k != j or not 1 <= k <= n - 1:
            raise InvalidModelError(
                f'actuated_joints entry {j!r} is not a joint number 1..{n - 1} '
                '(joint i connects links i and i+1)')
        out.append(k - 1)
    if len(set(out)) != len(out):
        raise InvalidModelError(f'actuated_joints has duplicates: {list(actuated_joints)}')
    return np.array(sorted(out))


class LinkChainPlant(Plant):
    """
    The nonlinear link chain (2.3) for simulation (``dynamics = 'nonlinear'``).

    Parameters
    ----------
    chain : LinkChain
        Physical parameters.
    eta : (n,) array_like, optional
        Nominal posture (initial shape of :meth:`initial_state`); default straight.
    actuated_joints : sequence of int, optional
        1-based numbers of the actuated joints (columns of B); default all.
    actuator_names : sequence of str, optional
        Names of the actuated joints; default ``joint_<number>``.

    The right-hand side works in preallocated scratch buffers: one instance must
    not be evaluated from two threads at once (what it returns is always fresh).

    """

    dynamics = 'nonlinear'

    def __init__(self, chain, eta=None, actuated_joints=None, actuator_names=None):
        if not isinstance(chain, LinkChain):
            raise InvalidModelError(f'chain must be a LinkChain, got {type(chain).__name__}')
        self.chain = chain
        n = chain.n
        self.n, self.p = n, 2
        self.eta = (np.zeros(n) if eta is None
                    else np.array(eta, dtype=float).reshape(-1))
        if self.eta.shape != (n,) or not np.all(np.isfinite(self.eta)):
            raise InvalidModelError(f'eta must be {n} finite link angles, got shape '
                                    f'{self.eta.shape}')
        cols = actuated_columns(n, actuated_joints)
        self.actuated = tuple(int(c) + 1 for c in cols)
        self.B = np.array(chain.B[:, cols])
        self.n_actuators = self.B.shape[1]
        if actuator_names is None:
            actuator_names = tuple(f'joint_{k}' for k in self.actuated)
        self.actuator_names = tuple(str(x) for x in actuator_names)
        if len(self.actuator_names) != self.n_actuators:
            raise InvalidModelError(f'{len(self.actuator_names)} actuator names for '
                                    f'{self.n_actuators} actuated joints')
        self.name = chain.name
        # Constants of the right-hand side, laid out for few numpy calls (the cost of
        # one call is ~1 us of overhead at these sizes, so the count matters).
        F = chain.F
        fa = np.zeros((n, n + 1), dtype=complex)          # Zdot = [-jF, 1] [z o theta_dot; v]
        fa[:, :n] = -1j * F
        fa[:, n] = 1.0
        self._fa = fa
        big = np.zeros((n + 1, 2 * n), dtype=complex)     # [jF^T, jH; e^T, 0]
        big[:n, :n] = 1j * F.T
        big[:n, n:] = 1j * chain.H
        big[n, :n] = 1.0
        self._big = big
        self._ctn = np.stack((chain.ct, chain.cn), axis=-1)   # (3.11) on [v_t, v_n]
        # J(theta) = (H + J_o) o cos(theta_i - theta_j): the diagonal of the cosine is 1.
        self._Hj = chain.H + np.diag(chain.inertias)
        lin = np.zeros((n, 2 * n + self.n_actuators))     # -[K, D, -B_a] [theta; theta_dot; u]
        lin[:, :n] = -chain.K
        lin[:, n:2 * n] = -(chain.D_joint + np.diag(chain.rotational_drag))
        lin[:, 2 * n:] = self.B
        self._lin = lin
        self._m = chain.m
        # Scratch buffers: the plant is not thread-safe; what it returns is always fresh.
        self._jt = np.zeros(n, dtype=complex)             # j theta
        self._z = np.zeros(n, dtype=complex)              # z = exp(j theta)
        self._zv = self._z.view(float).reshape(n, 2)      # rows [cos, sin]
        self._zc = np.zeros(n, dtype=complex)             # conj(z)
        self._qa = np.zeros(n + 1, dtype=complex)         # [z o theta_dot; v_x + j v_y]
        self._b = np.zeros(n, dtype=complex)              # link velocities, link frames
        self._bv = self._b.view(float).reshape(n, 2)
        self._cb = np.zeros(2 * n, dtype=complex)         # [f; z o theta_dot^2]
        self._rb = np.zeros(2 * n + self.n_actuators)     # [theta; theta_dot; u]
        self._g = np.zeros(n + 1, dtype=complex)
        # Fixed views into the buffers (slicing costs as much as a small ufunc call).
        self._q, self._cb_f, self._cb_c = self._qa[:n], self._cb[:n], self._cb[n:]
        self._g_n, self._rb_x, self._rb_u = self._g[:n], self._rb[:2 * n], self._rb[2 * n:]
        self._kernels = {}
        #: Why compiled backends were not available (see ``build_kernel``).
        self.kernel_problems = []

    def torque_kernel(self, backend=None):
        """
        Return the compiled O(n) :class:`~rectifier_ros.kernels.TorqueKernel`, or None.

        ``backend``: ``'auto'``, ``'c'`` (:mod:`rectifier_ros.kernels.link_chain_c`),
        ``'numba'`` (:mod:`rectifier_ros.kernels.link_chain_numba`) or ``'numpy'``
        (None); default the ``RECTIFIER_KERNEL`` environment
        (:mod:`rectifier_ros.kernels.backends`).  Built,
        or loaded from the cache, on the first call for that backend (C: well
        under a second the first time on a machine; numba: several seconds).
        """
        key = backend or 'default'
        if key not in self._kernels:
            c, n = self.chain, self.n
            # [-K, -(D + C_n L^2/3), B_a] in CSR form (tridiagonal and bidiagonal blocks).
            rows = [np.flatnonzero(row) for row in self._lin]
            ptr = np.zeros(n + 1, dtype=np.int64)
            ptr[1:] = np.cumsum([len(r) for r in rows])
            idx = (np.concatenate(rows).astype(np.int64) if ptr[-1]
                   else np.zeros(0, dtype=np.int64))
            val = (np.concatenate([self._lin[i, r] for i, r in enumerate(rows)]) if ptr[-1]
                   else np.zeros(0))
            args = (c.masses, c.half_lengths, c.inertias, c.ct, c.cn, ptr, idx, val,
                    float(self._m), self.n_actuators)

            def c_parts():
                from ...kernels import link_chain_c
                return link_chain_c.make_kernel(*args)

            def numba_parts():
                from ...kernels import link_chain_numba
                return link_chain_numba.make_kernel(*args)

            self._kernels[key], self.kernel_problems = build_kernel(
                {'c': c_parts, 'numba': numba_parts}, 2 * n + 4, self.n_actuators, backend)
        return self._kernels[key]

    # -- right-hand side ---------------------------------------------------------------
    def _velocities(self, theta, theta_dot, vx, vy):
        """Fill z, conj(z), [z o theta_dot, v]; return link velocities Zdot (world, complex)."""
        self._jt.imag = theta
        np.exp(self._jt, out=self._z)
        np.conjugate(self._z, out=self._zc)
        np.multiply(self._z, theta_dot, out=self._q)
        self._qa[self.n] = complex(vx, vy)
        return np.dot(self._fa, self._qa)

    def _forces(self, zdot):
        """Drag forces (3.11), link frames: ``c_t Re b + j c_n Im b``, b = conj(z) Zdot."""
        np.multiply(self._zc, zdot, out=self._b)
        np.multiply(self._bv, self._ctn, out=self._bv)
        return self._b

    def _core(self, theta, theta_dot, vx, vy):
        """Fill ``g``: ``Re[conj(z) g[:n]]`` is drag + Coriolis torque, ``g[n]`` the net drag."""
        fb = self._forces(self._velocities(theta, theta_dot, vx, vy))
        np.multiply(self._z, fb, out=self._cb_f)
        np.multiply(self._q, theta_dot, out=self._cb_c)
        return np.dot(self._big, self._cb, out=self._g)

    def _solve(self):
        """Solve ``J(theta) theta_ddot = lin @ rb - Re[conj(z) g[:n]]`` (Cholesky, LAPACK posv)."""
        zv = self._zv
        J = self._Hj * np.dot(zv, zv.T)
        rhs = np.dot(self._lin, self._rb)
        rhs -= (self._zc * self._g_n).real
        _, x, info = _POSV(J.T, rhs, overwrite_a=1, overwrite_b=1)
        if info != 0:
            raise FloatingPointError(f'J(theta) is not positive definite (posv info {info})')
        return x

    def rhs_torque(self, t, x, u):
        """Time derivative of ``x = [theta, theta_dot, w, v]`` under joint torques ``u``."""
        n = self.n
        n2 = 2 * n
        theta_dot = x[n:n2]
        f = self._core(x[:n], theta_dot, x[n2 + 2], x[n2 + 3])[n]
        self._rb_x[:] = x[:n2]
        self._rb_u[:] = u
        m = self._m
        return np.concatenate((theta_dot, self._solve(), x[n2 + 2:],
                               (-f.real / m, -f.imag / m)))

    def accelerations(self, theta, theta_dot, v, u):
        """Return ``(theta_ddot, v_dot)`` of (2.3) under joint torques ``u`` (l,)."""
        theta = np.asarray(theta, dtype=float)
        theta_dot = np.asarray(theta_dot, dtype=float)
        f = self._core(theta, theta_dot, v[0], v[1])[self.n]
        self._rb_x[:self.n] = theta
        self._rb_x[self.n:] = theta_dot
        self._rb_u[:] = u
        return self._solve(), np.array((-f.real / self._m, -f.imag / self._m))

    def _net_drag(self, theta, theta_dot, vx, vy):
        """Net drag force (complex x + j y): sum of ``z o f_link``."""
        fb = self._forces(self._velocities(theta, theta_dot, vx, vy))
        return np.dot(self._z, fb)

    def velocity_rate(self, theta, theta_dot, v):
        """Return ``v_dot`` of the second equation of (2.3) for a prescribed shape."""
        f = self._net_drag(np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float),
                           v[0], v[1])
        return np.array((-f.real / self._m, -f.imag / self._m))

    def rhs_shape(self, t, y, theta, theta_dot):
        """Time derivative of ``y = [w, v]`` for a prescribed shape motion."""
        f = self._net_drag(theta, theta_dot, y[2], y[3])
        return np.array((y[2], y[3], -f.real / self._m, -f.imag / self._m))

    # -- literal form, for checking ---------------------------------------------------------
    def accelerations_explicit(self, theta, theta_dot, v, u):
        """Slow, literal (2.3) with the matrices of appendix 6.2 (for tests)."""
        c = self.chain
        R, N = c.R(theta), c.N(theta)
        xi = c.gamma * (R @ theta_dot + N @ v)
        rhs = (self.B @ u - c.coriolis(theta, theta_dot) - c.stiffness_torque(theta)
               - c.damping_torque(theta_dot) - R.T @ xi)
        return np.linalg.solve(c.inertia_matrix(theta), rhs), -(N.T @ xi) / c.m

    # -- plotting helpers ----------------------------------------------------------------
    def link_positions(self, theta, w=(0.0, 0.0)):
        """Joint and end points (n + 1, 2) in the world frame; see LinkChain.link_positions."""
        return self.chain.link_positions(theta, w)

    def link_centres(self, theta, w=(0.0, 0.0)):
        """Link centres (n, 2) in the world frame."""
        return self.chain.link_centres(theta, w)
