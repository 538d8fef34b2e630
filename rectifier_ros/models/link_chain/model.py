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
Physical parameters and the matrices of appendix 6.2 for the link chain rectifier.

A planar chain of ``n`` rigid links (section 3.2.2, Fig. 3.3).  Link ``i``
has mass :math:`m_i`, inertia :math:`J_i` about its centre, length
:math:`2\ell_i` and angle :math:`\theta_i` from the x axis; joint ``i``
(between links ``i`` and ``i+1``) has angle :math:`\phi_i = \theta_i -
\theta_{i+1}`, i.e. :math:`\phi = B^\top\theta`.  Link centres are

.. math::

    X = e\,w_x - F\cos\theta, \qquad Y = e\,w_y - F\sin\theta, \qquad
    F = M^{-1}B(B^\top M^{-1}B)^{-1}A^\top L,

which satisfies :math:`e^\top M X = m w_x` and the joint constraints
:math:`X_{i+1} - X_i = \ell_i\cos\theta_i + \ell_{i+1}\cos\theta_{i+1}`
(link ``i + 1`` lies on the +x side of link ``i`` when straight, so the head,
link 1, leads when the chain swims towards -x).

Everything here is written with numpy ufuncs only, so it also accepts a
complex ``theta`` (complex-step derivatives in the tests).  It is the
readable, literal form of (2.3); the fast right-hand side is
:class:`rectifier_ros.models.link_chain.plant.LinkChainPlant`.
"""

from dataclasses import dataclass

import numpy as np

from ...core.errors import InvalidModelError
from ...core.validation import as_positive_scalar, as_real_array


def joint_matrices(n):
    r"""
    Return ``A, B`` (n x (n-1)) of appendix 6.2.

    :math:`A` has columns :math:`e_i + e_{i+1}` and :math:`B` columns
    :math:`e_i - e_{i+1}` (so :math:`B^\top\theta` are the joint angles).
    """
    idx = np.arange(n - 1)
    A = np.zeros((n, n - 1))
    B = np.zeros((n, n - 1))
    A[idx, idx] = A[idx + 1, idx] = 1.0
    B[idx, idx] = 1.0
    B[idx + 1, idx] = -1.0
    return A, B


def _per_link(value, count, name, allow_zero, positive=True):
    arr = np.atleast_1d(as_real_array(value, name))
    if arr.ndim != 1:
        raise InvalidModelError(f'{name} must be a scalar or a 1-D list, got shape {arr.shape}')
    if arr.size == 1:
        arr = np.full(count, float(arr[0]))
    if arr.size != count:
        raise InvalidModelError(f'{name} has {arr.size} entries; expected 1 or {count}')
    if positive:
        bad = arr < 0 if allow_zero else arr <= 0
        if np.any(bad):
            i = int(np.argmax(bad))
            bound = '>= 0' if allow_zero else '> 0'
            raise InvalidModelError(f'{name}[{i}] = {arr[i]} must be {bound}')
    return arr


@dataclass(frozen=True, eq=False)
class LinkChain:
    r"""
    Per-link parameters of the link chain rectifier (appendix 6.2), SI units.

    Parameters
    ----------
    masses, half_lengths, inertias : (n,) array_like or scalar
        :math:`m_i` (kg, > 0), :math:`\ell_i` (m, > 0, half the link length)
        and :math:`J_i` (kg m^2, > 0: with :math:`J_o = 0` the inertia
        matrix is singular at the straight posture).
    cn, ct : (n,) array_like or scalar
        Normal and tangential drag coefficients :math:`c_{n_i}, c_{t_i}`
        (N s/m, >= 0) of (3.11); :math:`c_{n_i} > 0` (the rotational drag
        :math:`c_{n_i}\ell_i^2/3` damps the link rotations).
    stiffness, damping : (n-1,) array_like or scalar, optional
        Joint stiffness :math:`k_i` (N m/rad) and damping :math:`d_i`
        (N m s/rad, >= 0); zero by default.  The elastic torque is
        :math:`k(\theta) = BK_oB^\top\theta`: the rest angle of every joint
        is zero (a straight body), as in the reference's bow posture.
    name : str
        Human-readable name.

    """

    masses: np.ndarray
    half_lengths: np.ndarray
    inertias: np.ndarray
    cn: np.ndarray
    ct: np.ndarray
    stiffness: np.ndarray = 0.0
    damping: np.ndarray = 0.0
    name: str = 'link chain'

    def __post_init__(self):
        masses = np.atleast_1d(as_real_array(self.masses, 'masses'))
        n = masses.size
        if masses.ndim != 1 or n < 2:
            raise InvalidModelError(f'masses must list at least 2 links, got shape {masses.shape}')
        values = {
            'masses': _per_link(masses, n, 'masses', allow_zero=False),
            'half_lengths': _per_link(self.half_lengths, n, 'half_lengths', allow_zero=False),
            'inertias': _per_link(self.inertias, n, 'inertias', allow_zero=False),
            'cn': _per_link(self.cn, n, 'cn', allow_zero=False),
            'ct': _per_link(self.ct, n, 'ct', allow_zero=True),
            'stiffness': _per_link(self.stiffness, n - 1, 'stiffness', allow_zero=True,
                                   positive=False),
            'damping': _per_link(self.damping, n - 1, 'damping', allow_zero=True),
        }
        for key, arr in values.items():
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        A, B = joint_matrices(n)
        M_inv = np.diag(1.0 / values['masses'])
        L = np.diag(values['half_lengths'])
        P = B.T @ M_inv @ B
        F = M_inv @ B @ np.linalg.solve(P, A.T @ L)
        H = L @ A @ np.linalg.solve(P, A.T @ L)
        H = 0.5 * (H + H.T)
        rot = values['cn'] * values['half_lengths'] ** 2 / 3.0
        consts = {'A': A, 'B': B, 'F': F, 'H': H,
                  'gamma': np.concatenate((values['ct'], values['cn'], rot)),
                  'rotational_drag': rot,
                  'K': B @ np.diag(values['stiffness']) @ B.T,
                  'D_joint': B @ np.diag(values['damping']) @ B.T}
        for key, arr in consts.items():
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        object.__setattr__(self, 'm', float(np.sum(values['masses'])))
        object.__setattr__(self, 'name', str(self.name))

    # -- construction ------------------------------------------------------------
    @classmethod
    def uniform(cls, n_links, mass, length, cn_per_half_length, ct_per_half_length,
                stiffness=0.0, damping=0.0, inertia=None, name='link chain'):
        r"""
        Chain of ``n_links`` identical links of total ``mass`` and ``length``.

        :math:`m_i = m/n`, :math:`\ell_i = \ell/(2n)`,
        :math:`c_{n_i} = c'_n\ell_i`, :math:`c_{t_i} = c'_t\ell_i` (appendix
        6.2 writes :math:`c_{n_i} = 0.8\ell_i` with :math:`\ell_i` the
        *half*-length) and :math:`J_i = m_i\ell_i^2/3` (a uniform rod of
        length :math:`2\ell_i` about its centre) unless ``inertia`` is given.
        """
        try:
            n = int(n_links)
        except (TypeError, ValueError):
            raise InvalidModelError(f'n_links must be an integer, got {n_links!r}') from None
        if n != n_links or n < 2:
            raise InvalidModelError(f'n_links must be an integer >= 2, got {n_links!r}')
        mass = as_positive_scalar(mass, 'mass')
        length = as_positive_scalar(length, 'length')
        cn = as_positive_scalar(cn_per_half_length, 'cn_per_half_length')
        ct = as_positive_scalar(ct_per_half_length, 'ct_per_half_length', allow_zero=True)
        m_i = mass / n
        ell = length / (2 * n)
        J_i = m_i * ell ** 2 / 3.0 if inertia is None else inertia
        return cls(masses=np.full(n, m_i), half_lengths=ell, inertias=J_i, cn=cn * ell,
                   ct=ct * ell, stiffness=stiffness, damping=damping, name=name)

    def with_stiffness(self, stiffness):
        """Return a copy with other joint stiffnesses (e.g. from (2.5))."""
        return LinkChain(self.masses, self.half_lengths, self.inertias, self.cn, self.ct,
                         stiffness, self.damping, self.name)

    # -- sizes ---------------------------------------------------------------------
    @property
    def n(self):
        """Return the number of links."""
        return self.masses.size

    @property
    def length(self):
        r"""Total length :math:`2\sum_i \ell_i` (m)."""
        return 2.0 * float(np.sum(self.half_lengths))

    # -- kinematics ------------------------------------------------------------------
    def joint_angles(self, theta):
        r"""Joint angles :math:`\phi = B^\top\theta` (n-1)."""
        return self.B.T @ np.asarray(theta)

    def link_centres(self, theta, w=(0.0, 0.0)):
        """
        Link centres (..., n, 2) in the world frame for angles ``theta`` (..., n), CoM ``w``.

        Leading dimensions broadcast (e.g. a trajectory of shape (T, n) with ``w`` (T, 2)).
        """
        theta = np.asarray(theta, dtype=float)
        w = np.asarray(w, dtype=float)
        x = w[..., 0:1] - np.cos(theta) @ self.F.T
        y = w[..., 1:2] - np.sin(theta) @ self.F.T
        return np.stack((x, y), axis=-1)

    def link_positions(self, theta, w=(0.0, 0.0)):
        """
        Joint and end points (..., n + 1, 2) in the world frame.

        Row 0 is the free end of link 1 (the head), row ``i`` the joint
        between links ``i`` and ``i + 1``, row ``n`` the free end of link n.
        """
        theta = np.asarray(theta, dtype=float)
        centres = self.link_centres(theta, w)
        tangent = np.stack((np.cos(theta), np.sin(theta)), axis=-1) * self.half_lengths[:, None]
        head = centres[..., :1, :] - tangent[..., :1, :]
        return np.concatenate((head, centres + tangent), axis=-2)

    # -- matrices of appendix 6.2 (complex-safe) -------------------------------------------
    def inertia_matrix(self, theta):
        r"""
        :math:`J(\theta) = J_o + S_\theta H S_\theta + C_\theta H C_\theta`.

        Entry-wise :math:`J_o + H_{ij}\cos(\theta_i - \theta_j)`.
        """
        theta = np.asarray(theta)
        return np.diag(self.inertias) + self.H * np.cos(theta[:, None] - theta[None, :])

    def coriolis(self, theta, theta_dot):
        r"""
        :math:`C(\theta,\dot\theta)\dot\theta = (S H C - C H S)\dot\theta^2`.

        Entry-wise :math:`\sum_j H_{ij}\sin(\theta_i - \theta_j)\dot\theta_j^2`.
        """
        theta = np.asarray(theta)
        s, c = np.sin(theta), np.cos(theta)
        sq = np.asarray(theta_dot) ** 2
        return s * (self.H @ (c * sq)) - c * (self.H @ (s * sq))

    def omega_matrix(self, theta):
        r""":math:`\Omega_\theta = [C\ S; -S\ C]` (2n x 2n): world to link frames."""
        theta = np.asarray(theta)
        C, S = np.diag(np.cos(theta)), np.diag(np.sin(theta))
        return np.block([[C, S], [-S, C]])

    def g_matrix(self, theta):
        r""":math:`G_\theta = [F S_\theta; -F C_\theta]` (2n x n): centre velocities per rate."""
        theta = np.asarray(theta)
        return np.vstack((self.F * np.sin(theta)[None, :], -self.F * np.cos(theta)[None, :]))

    def e_matrix(self):
        r""":math:`E = \mathrm{diag}(e, e)` (2n x 2)."""
        E = np.zeros((2 * self.n, 2))
        E[:self.n, 0] = 1.0
        E[self.n:, 1] = 1.0
        return E

    def R(self, theta):
        r"""Return :math:`[\Omega_\theta G_\theta; I]` (3n x n): link-frame velocities per rate."""
        return np.vstack((self.omega_matrix(theta) @ self.g_matrix(theta), np.eye(self.n)))

    def N(self, theta):
        r"""Return :math:`[\Omega_\theta E; 0]` (3n x 2): link-frame velocities per CoM rate."""
        return np.vstack((self.omega_matrix(theta) @ self.e_matrix(), np.zeros((self.n, 2))))

    @property
    def Gamma(self):
        r""":math:`\Gamma = \mathrm{diag}(C_t, C_n, C_n L^2/3)` (3n x 3n)."""
        return np.diag(self.gamma)

    def stiffness_torque(self, theta):
        r""":math:`k(\theta) = B K_o B^\top\theta`."""
        return self.K @ np.asarray(theta)

    def damping_torque(self, theta_dot):
        r""":math:`d(\theta,\dot\theta) = B D_o B^\top\dot\theta`."""
        return self.D_joint @ np.asarray(theta_dot)

    def drag_blocks(self, theta):
        """Return ``(R^T G R, R^T G N, N^T G N)`` with G = Gamma (the blocks of (2.3))."""
        R, N = self.R(theta), self.N(theta)
        GR, GN = self.gamma[:, None] * R, self.gamma[:, None] * N
        return R.T @ GR, R.T @ GN, N.T @ GN
