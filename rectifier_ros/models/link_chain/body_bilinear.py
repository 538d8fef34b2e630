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
Bilinear rectifier (2.6) of the link chain in the body frame (p = 3), at any posture.

Shape :math:`\vartheta = \phi - \phi_\eta` (n - 1 joint angles), velocity
:math:`\xi = (v_b, \rho\dot\psi)` of :mod:`.body_frame`.  The generalized
velocity :math:`(\dot\phi, \xi)` maps to the world-frame one by
:math:`\dot\theta = T\dot\phi + e\,\xi_3/\rho`, :math:`\dot w = v_b` (at
heading 0), so with :math:`\delta = T\vartheta` the drag matrix of (2.3) in
body coordinates is :math:`P^\top\,\mathcal G(\eta + \delta)\,P` with
:math:`\mathcal G = [R^\top\Gamma R,\ R^\top\Gamma N;\ \cdot,\ N^\top\Gamma N]`.
Its blocks, expanded as (2.6) asks:

* :math:`D = T^\top D_wT`, :math:`J = T^\top J(\eta)T`, :math:`K = T^\top KT`
  (the joint stiffness), :math:`B = T^\top B_a` (the joint selector);
* translational columns of :math:`A` and the 2 x 2 block of :math:`Q`: the
  world-frame matrices of :mod:`.bilinear` mapped by :math:`T`;
* the yaw column of :math:`A` (first order) and the yaw row of :math:`Q`
  (second order), from the rigid rotation field.  With link centres
  :math:`(X, Y) = -(F\cos\theta, F\sin\theta)` relative to the centre of mass,
  a unit yaw rate moves link i at :math:`(-Y_i, X_i)` and turns it at rate 1,
  so with the world drag tensors :math:`W_i = [a_i\ b_i; b_i\ d_i]`

  .. math::

      Q_{13} = \sum_i (-a_iY_i + b_iX_i),\quad
      Q_{23} = \sum_i (-b_iY_i + d_iX_i),\quad
      Q_{33} = \sum_i (a_iY_i^2 - 2b_iX_iY_i + d_iX_i^2 + c_{n_i}\ell_i^2/3),

  and the yaw column of :math:`R^\top\Gamma N` is :math:`G_k = s_k(F^\top U)_k
  - c_k(F^\top V)_k + c_{n_k}\ell_k^2/3` with :math:`U_i = -a_iY_i + b_iX_i`,
  :math:`V_i = -b_iY_i + d_iX_i`.  Their Taylor coefficients in
  :math:`\delta` follow from :math:`\partial X_i/\partial\theta_l =
  F_{il}s_l`, :math:`\partial Y_i/\partial\theta_l = -F_{il}c_l` (second
  derivatives diagonal in l) and :math:`W_i` depending on :math:`\theta_i`
  alone (:func:`_link_sum`); the yaw entries are divided by :math:`\rho` once
  per yaw index.

The second-order terms of the rigid motion (:math:`\dot\psi\,\hat z\times
v_b` and the change of :math:`J(\theta)`) are not in (2.6): the model is
linear in the shape equation and keeps the velocity equation to second order
in :math:`\vartheta` at the nominal velocity, as (2.6) does in the world frame.
"""

import numpy as np

from .bilinear import bilinear_matrices, drag_tensors
from .body_frame import BodyFrame
from .model import LinkChain
from .plant import actuated_columns
from ...core.errors import InvalidModelError
from ...core.model import BilinearRectifier


def _link_sum(s, g, h=None):
    r"""
    Taylor coefficients of :math:`\sum_i s_i(\theta_i) g_i(\theta) h_i(\theta)` to second order.

    ``s = (s0, s1, s2)`` (each (n,)): a per-link factor of its own angle,
    :math:`s_i = s0_i + s1_i\delta_i + s2_i\delta_i^2`; ``g``, ``h`` =
    ``(g0 (n,), g1 (n, n), g2 (n, n))``: :math:`g_i = g0_i + \sum_l g1_{il}\delta_l
    + \sum_l g2_{il}\delta_l^2` (``h`` None means 1).  Returns ``c0, c1 (n,),
    c2 (n, n)`` with :math:`f = c0 + c1^\top\delta + \delta^\top c2\,\delta + O(3)`.
    """
    s0, s1, s2 = s
    g0, g1, g2 = g
    if h is None:
        h0, h1, h2 = np.ones_like(g0), np.zeros_like(g1), np.zeros_like(g2)
    else:
        h0, h1, h2 = h
    c0 = float(np.sum(s0 * g0 * h0))
    c1 = g1.T @ (s0 * h0) + h1.T @ (s0 * g0) + s1 * g0 * h0
    cross = g1.T @ (s0[:, None] * h1)
    M = s1[:, None] * (g0[:, None] * h1 + h0[:, None] * g1)
    c2 = (0.5 * (cross + cross.T) + 0.5 * (M + M.T)
          + np.diag(g2.T @ (s0 * h0) + h2.T @ (s0 * g0) + s2 * g0 * h0))
    return c0, c1, c2


def _neg(jet):
    return tuple(-x for x in jet)


def yaw_terms(chain, eta):
    r"""
    Taylor coefficients in :math:`\delta = \theta - \eta` of the unscaled yaw entries.

    Returns a dict: ``Q13, Q23, Q33`` as ``(c0, c1 (n,), c2 (n, n))`` and
    ``G0`` (n,), ``G1`` (n, n) with :math:`G(\eta+\delta) = G0 + G1\delta + O(2)`
    (the yaw column of :math:`R^\top\Gamma N`, per unit yaw rate).
    """
    F = chain.F
    c, s = np.cos(eta), np.sin(eta)
    W, W1, W2 = drag_tensors(chain, eta)
    a = (W[:, 0, 0], W1[:, 0, 0], 0.5 * W2[:, 0, 0])
    b = (W[:, 0, 1], W1[:, 0, 1], 0.5 * W2[:, 0, 1])
    d = (W[:, 1, 1], W1[:, 1, 1], 0.5 * W2[:, 1, 1])
    X = (-F @ c, F * s[None, :], 0.5 * F * c[None, :])
    Y = (-F @ s, -F * c[None, :], 0.5 * F * s[None, :])
    rot = chain.rotational_drag

    def add(*terms):
        return tuple(sum(parts) for parts in zip(*terms))

    out = {
        'Q13': add(_link_sum(a, _neg(Y)), _link_sum(b, X)),
        'Q23': add(_link_sum(b, _neg(Y)), _link_sum(d, X)),
        'Q33': add(_link_sum(a, Y, Y), tuple(-2 * x for x in _link_sum(b, X, Y)),
                   _link_sum(d, X, X)),
    }
    c0, c1, c2 = out['Q33']
    out['Q33'] = (c0 + float(np.sum(rot)), c1, c2)
    # U = -a Y + b X, V = -b Y + d X to first order (rows: links, columns: delta).
    U0 = -a[0] * Y[0] + b[0] * X[0]
    V0 = -b[0] * Y[0] + d[0] * X[0]
    U1 = -a[0][:, None] * Y[1] + b[0][:, None] * X[1] + np.diag(-a[1] * Y[0] + b[1] * X[0])
    V1 = -b[0][:, None] * Y[1] + d[0][:, None] * X[1] + np.diag(-b[1] * Y[0] + d[1] * X[0])
    FU, FV = F.T @ U0, F.T @ V0
    out['G0'] = s * FU - c * FV + rot
    out['G1'] = (np.diag(c * FU + s * FV) + s[:, None] * (F.T @ U1)
                 - c[:, None] * (F.T @ V1))
    return out


def body_matrices(chain, eta):
    """
    Matrices of (2.6) in the body frame at posture ``eta`` (see the module docstring).

    Returns a dict with ``J, D, K`` (n-1, n-1), ``A0`` (n-1, 3), ``Lambda``
    (3, n-1, n-1), ``Q0`` (3, 3), ``Q1`` (3, 3, n-1), ``Q2`` (3, 3, n-1, n-1)
    and ``frame`` (the :class:`~.body_frame.BodyFrame`).
    """
    frame = BodyFrame(chain, eta)
    eta = frame.eta
    T, rho = frame.T, frame.yaw_radius
    world = bilinear_matrices(chain, eta)
    yaw = yaw_terms(chain, eta)
    k = chain.n - 1
    A0 = np.empty((k, 3))
    Lam = np.empty((3, k, k))
    for i in range(2):
        A0[:, i] = T.T @ world['A0'][:, i]
        Lam[i] = T.T @ world['Lambda'][i] @ T
    A0[:, 2] = T.T @ yaw['G0'] / rho
    Lam[2] = T.T @ yaw['G1'] @ T / rho
    Q0 = np.empty((3, 3))
    Q1 = np.empty((3, 3, k))
    Q2 = np.empty((3, 3, k, k))
    Q0[:2, :2] = world['Q0']
    Q1[:2, :2] = world['Q1'] @ T
    Q2[:2, :2] = np.einsum('il,abij,jm->ablm', T, world['Q2'], T)
    for (i, j, key, scale) in ((0, 2, 'Q13', rho), (1, 2, 'Q23', rho),
                               (2, 2, 'Q33', rho * rho)):
        c0, c1, c2 = yaw[key]
        for (r, s_) in ((i, j), (j, i)):
            Q0[r, s_] = c0 / scale
            Q1[r, s_] = T.T @ c1 / scale
            Q2[r, s_] = T.T @ c2 @ T / scale
    return {
        'J': T.T @ world['J'] @ T,
        'D': T.T @ world['D'] @ T,
        'K': T.T @ world['K'] @ T,
        'A0': A0, 'Lambda': Lam, 'Q0': Q0, 'Q1': Q1, 'Q2': Q2, 'frame': frame,
    }


def body_bilinearize(chain, eta=None, actuated_joints=None, actuator_names=None, name=None):
    r"""
    Return the body-frame :class:`BilinearRectifier` (2.6) of ``chain`` about ``eta``.

    Shape names are the joints (``joint_<k>``); the velocity is
    :math:`(v_{b,x}, v_{b,y}, \rho\dot\psi)`; ``weights['joints']`` is the
    identity (the shape *is* the joint angles).
    """
    if not isinstance(chain, LinkChain):
        raise InvalidModelError(f'chain must be a LinkChain, got {type(chain).__name__}')
    mats = body_matrices(chain, eta)
    T = mats['frame'].T
    cols = actuated_columns(chain.n, actuated_joints)
    if actuator_names is None:
        actuator_names = tuple(f'joint_{k + 1}' for k in cols)
    B = T.T @ chain.B[:, cols]
    return BilinearRectifier(
        J=mats['J'], D=mats['D'], K=mats['K'], B=B, Lambda=mats['Lambda'], Q0=mats['Q0'],
        m=chain.m, A0=mats['A0'], Q1=mats['Q1'], Q2=mats['Q2'], eta=mats['frame'].phi_eta,
        shape_names=tuple(f'joint_{k + 1}' for k in range(chain.n - 1)),
        actuator_names=actuator_names, weights={'joints': np.eye(chain.n - 1)},
        name=name or f'{chain.name} (n={chain.n}, body frame)')
