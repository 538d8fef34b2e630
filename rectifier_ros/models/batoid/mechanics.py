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
Kinetic energy (4.1)-(4.3) and fluid forces (4.5) of the flapping-wing rectifier.

Coordinates :math:`\theta = (z, \phi_b)`, :math:`\phi_b` = (yaw, roll,
pitch), and w the centre of mass, inertial axes (x, y, z) in this module.
With :math:`c(\theta)` the centre of mass in the body frame, eliminating the
body position (4.1)-(4.2) gives for every mass k (point masses, and the main
body as a mass at its centre :math:`p_b`)

.. math::

    r_k = w + R^\top(p_k - c), \qquad
    R\dot r_k = R\dot w + G_k(\theta)\dot\theta, \qquad
    G_k\dot\theta = e_3 H_k\dot z - [q_k]_\times R_\omega(\phi_b)\dot\phi_b,

with :math:`q_k = p_k - c` and :math:`H_k` the row mapping z to the height of
k relative to the centre of mass.  The kinetic energy (4.3) is
:math:`\tfrac12(\dot\theta^\top J(\theta)\dot\theta + m|\dot w|^2)`,
:math:`J = \sum_k m_k G_k^\top G_k + R_\omega^\top J_b R_\omega`.

Fluid force (4.5) in the body frame, :math:`-C_k R\dot r_k` with
:math:`C_k = c_t I + (c_n - c_t) P_{n_k}`; the body has isotropic drag
:math:`a_b` (our choice).  The generalized environmental force is
:math:`\begin{bmatrix}M_{\theta\theta} & A\\A^\top & M_{ww}\end{bmatrix}
[\dot\theta; \dot w]` exactly, with :math:`A(\theta) = \sum_k G_k^\top C_k R`
and :math:`M_{ww}(\theta) = R^\top(\sum_k C_k)R`.  The bilinear model (2.6)
takes :math:`D_1 = M_{\theta\theta}(0)`, A to first order
(:math:`\Lambda_i = \partial A e_i/\partial\theta`) and :math:`Q = M_{ww}`
to second order, all derived analytically below and checked against finite
differences of the exact functions in the tests.

``body_dof='surge'`` is the constrained body of section 4.2.2 (no rotation,
body translating along y only): :math:`\theta = z`, :math:`H_k` = absolute
heights, and only the y axis.
"""

import numpy as np

from . import rotation as rot

AXES = ('x', 'y', 'z')


class Mechanics:
    """
    Exact and bilinear mechanics of one batoid at the flat nominal posture.

    Parameters
    ----------
    points : (N, 2) array
        Point-mass positions (x, y), left wing first.
    heights : (N, N) array
        Point heights ``zeta = heights @ z`` (block diagonal over the wings).
    Sx, Sy : (N, N) arrays
        Slope maps (4.6).
    masses, c_n, c_t : (N,) arrays
        Point masses and fluid coefficients.
    body : mass.Body
        Main body (mass, centre y, principal inertia).
    a_b : float
        Body drag coefficient.
    body_dof : {'free', 'surge'}
        Full 6-DOF body or the y-translating body of section 4.2.2.

    """

    def __init__(self, points, heights, Sx, Sy, masses, c_n, c_t, body, a_b,
                 body_dof='free'):
        self.free = body_dof == 'free'
        self.N = points.shape[0]
        self.n = self.N + (3 if self.free else 0)
        self.Mh, self.Sx, self.Sy = heights, Sx, Sy
        self.c_n = np.asarray(c_n, float)
        self.c_t = np.asarray(c_t, float)
        self.delta = self.c_n - self.c_t
        self.a_b = float(a_b)
        self.body = body
        # all masses: the N points, then the body
        self.m_all = np.concatenate((masses, [body.mass]))
        self.m = float(self.m_all.sum())
        xy = np.vstack((points, [[0.0, body.y]]))
        self.com_xy = self.m_all @ xy / self.m
        self.q0 = np.column_stack((xy - self.com_xy, np.zeros(self.N + 1)))
        if self.free:
            com_row = (masses / self.m) @ heights        # c_zeta = com_row @ z
            self.H = np.vstack((heights - com_row, -com_row))
        else:
            self.H = np.vstack((heights, np.zeros(self.N)))
        # per-mass diagonal drag at the flat posture: (c_t, c_t, c_n), body a_b
        self.C0 = np.vstack((np.column_stack((self.c_t, self.c_t, self.c_n)),
                             [[self.a_b] * 3]))

    # -- velocity Jacobians ----------------------------------------------------
    def jacobians(self, theta=None):
        """G (N+1, 3, n): body-frame velocity of each mass relative to w, per theta_dot."""
        N1, n = self.N + 1, self.n
        G = np.zeros((N1, 3, n))
        G[:, 2, :self.N] = self.H
        if self.free:
            if theta is None:
                q, Rw = self.q0, rot.OMEGA0
            else:
                z, phi = theta[:self.N], theta[self.N:]
                q = self.q0.copy()
                q[:, 2] = self.H @ z
                Rw = rot.omega_map(phi)
            # -[q]x Rw: (q x) rows
            qx = np.zeros((N1, 3, 3))
            qx[:, 0, 1], qx[:, 0, 2] = -q[:, 2], q[:, 1]
            qx[:, 1, 0], qx[:, 1, 2] = q[:, 2], -q[:, 0]
            qx[:, 2, 0], qx[:, 2, 1] = -q[:, 1], q[:, 0]
            G[:, :, self.N:] = -qx @ Rw
        return G

    def inertia(self):
        """J = J(eta) of (4.3)."""
        G = self.jacobians()
        J = sum(G[:, a].T @ (self.m_all[:, None] * G[:, a]) for a in range(3))
        if self.free:
            Jb = np.diag(self.body.inertia)
            J[self.N:, self.N:] += rot.OMEGA0.T @ Jb @ rot.OMEGA0
        return 0.5 * (J + J.T)

    # -- exact fluid force matrices (for checks and simulation) ------------------
    def drag_tensors(self, z):
        """Body-frame drag tensors C_k(z) (N+1, 3, 3) with exact projections (4.5)."""
        sx, sy = self.Sx @ z, self.Sy @ z
        st = np.column_stack((sx, sy, -np.ones(self.N)))
        P = st[:, :, None] * st[:, None, :] / (1.0 + sx ** 2 + sy ** 2)[:, None, None]
        C = np.zeros((self.N + 1, 3, 3))
        C[:self.N] = self.c_t[:, None, None] * np.eye(3) + self.delta[:, None, None] * P
        C[self.N] = self.a_b * np.eye(3)
        return C

    def _split(self, theta):
        theta = np.asarray(theta, float)
        z = theta[:self.N]
        R = rot.rotation(theta[self.N:]) if self.free else np.eye(3)
        return z, R

    def exact_coupling(self, theta):
        """A(theta) = sum_k G_k^T C_k R (n, 3), inertial columns (x, y, z)."""
        z, R = self._split(theta)
        G = self.jacobians(theta)
        C = self.drag_tensors(z)
        return np.einsum('kai,kab->ib', G, C) @ R

    def exact_drag(self, theta):
        """M_ww(theta) = R^T (sum_k C_k) R (3, 3)."""
        z, R = self._split(theta)
        return R.T @ self.drag_tensors(z).sum(axis=0) @ R

    def exact_damping(self, theta):
        """M_theta_theta(theta) = sum_k G_k^T C_k G_k (n, n)."""
        z, _ = self._split(theta)
        G = self.jacobians(theta)
        C = self.drag_tensors(z)
        return np.einsum('kai,kab,kbj->ij', G, C, G)

    # -- bilinear coefficients (2.6) ---------------------------------------------
    def damping(self):
        """D_1 = M_theta_theta(eta)."""
        G = self.jacobians()
        D = sum(G[:, a].T @ (self.C0[:, a, None] * G[:, a]) for a in range(3))
        return 0.5 * (D + D.T)

    def coupling0(self):
        """A(0) (n, 3)."""
        G = self.jacobians()
        return np.einsum('kai,ka->ia', G, self.C0)

    def coupling_slopes(self):
        r"""Lambda (3, n, n): :math:`\Lambda_a[:, b] = \partial (A e_a)/\partial\theta_b` at 0."""
        N, n = self.N, self.n
        G = self.jacobians()
        A0 = self.coupling0()
        Gp = G[:N]                                     # point masses only (delta)
        dSx = self.delta[:, None] * self.Sx
        dSy = self.delta[:, None] * self.Sy
        Lam = np.zeros((3, n, n))
        # dC_k/dz_b: C e_x -> -e3 s_x, C e_y -> -e3 s_y, C e_z -> -(s_x, s_y, 0)
        Lam[0, :, :N] = -Gp[:, 2, :].T @ dSx
        Lam[1, :, :N] = -Gp[:, 2, :].T @ dSy
        Lam[2, :, :N] = -(Gp[:, 0, :].T @ dSx + Gp[:, 1, :].T @ dSy)
        if self.free:
            # dG_k/dz_b = H_k[b] E, E = [0 | -[e3]x R_omega0]
            E = np.zeros((3, n))
            E[:, N:] = -rot.EZ @ rot.OMEGA0
            for a in range(3):
                weight = self.C0[:, a] @ self.H            # sum_k c_{a,k} H_k  (N,)
                Lam[a, :, :N] += np.outer(E[a], weight)
            # dG_k/dphi_c = [0 | -[q_k]x dR_omega_c]; dR/dphi_c term: A0 dR_c e_a
            qx = np.zeros((self.N + 1, 3, 3))
            q = self.q0
            qx[:, 0, 1], qx[:, 0, 2] = -q[:, 2], q[:, 1]
            qx[:, 1, 0], qx[:, 1, 2] = q[:, 2], -q[:, 0]
            qx[:, 2, 0], qx[:, 2, 1] = -q[:, 1], q[:, 0]
            for c in range(3):
                F = -qx @ rot.DOMEGA[c]                    # (N+1, 3, 3) phi columns
                term1 = np.einsum('kai,ka->ia', F, self.C0)   # (3 phi rows, 3 axes)
                Lam[:, N:, N + c] += term1.T
                Lam[:, :, N + c] += (A0 @ rot.DR[c]).T
        return Lam

    def drag_expansion(self):
        """Q0 (3, 3), Q1 (3, 3, n), Q2 (3, 3, n, n): M_ww to second order in theta."""
        N, n = self.N, self.n
        Q0 = np.diag(self.C0.sum(axis=0))
        Q1 = np.zeros((3, 3, n))
        Q2 = np.zeros((3, 3, n, n))
        sig_x = self.delta @ self.Sx                     # sum_k delta_k Sx[k]  (N,)
        sig_y = self.delta @ self.Sy
        # dC/dz_b = -(sigma e3^T + e3 sigma^T)
        C1 = np.zeros((N, 3, 3))
        C1[:, 0, 2] = C1[:, 2, 0] = -sig_x
        C1[:, 1, 2] = C1[:, 2, 1] = -sig_y
        Q1[:, :, :N] = np.moveaxis(C1, 0, -1)
        xx = self.Sx.T @ (self.delta[:, None] * self.Sx)
        yy = self.Sy.T @ (self.delta[:, None] * self.Sy)
        xy = self.Sx.T @ (self.delta[:, None] * self.Sy)
        xy = 0.5 * (xy + xy.T)
        Q2[0, 0, :N, :N] = xx
        Q2[1, 1, :N, :N] = yy
        Q2[0, 1, :N, :N] = Q2[1, 0, :N, :N] = xy
        Q2[2, 2, :N, :N] = -(xx + yy)
        if self.free:
            for c in range(3):
                R1 = rot.DR[c]
                Q1[:, :, N + c] = R1.T @ Q0 + Q0 @ R1
                mixed = np.einsum('ba,kbc->kac', R1, C1) + C1 @ R1   # (N, 3, 3)
                Q2[:, :, :N, N + c] = 0.5 * np.moveaxis(mixed, 0, -1)
                Q2[:, :, N + c, :N] = Q2[:, :, :N, N + c]
                for d in range(3):
                    Rcd, Rd = rot.D2R[c, d], rot.DR[d]
                    hess = Rcd.T @ Q0 + Q0 @ Rcd + R1.T @ Q0 @ Rd + Rd.T @ Q0 @ R1
                    Q2[:, :, N + c, N + d] = 0.5 * hess
        return Q0, Q1, Q2
