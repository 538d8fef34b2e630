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
Bilinear rectifier (2.6) of the link chain at an arbitrary nominal posture eta.

Derivation used by :func:`bilinear_matrices` (checked against complex-step
Taylor coefficients of the nonlinear model in the tests).  Translational drag
acts link by link: in the world frame link ``i`` has the drag tensor

.. math::

    W_i(\theta_i) = \Omega_i^\top\mathrm{diag}(c_{t_i}, c_{n_i})\Omega_i
    = \begin{bmatrix} a_i & b_i\\ b_i & d_i \end{bmatrix},\quad
    a_i = c_{t_i} + c_{o_i}\sin^2\theta_i,\;
    b_i = -\tfrac12 c_{o_i}\sin 2\theta_i,\;
    d_i = c_{n_i} - c_{o_i}\sin^2\theta_i,

with :math:`c_o = c_n - c_t`.  Then, with :math:`G_\theta = [FS; -FC]`,

.. math::

    Q(\theta) = N^\top\Gamma N = \sum_i W_i(\theta_i), \qquad
    A(\theta) = R^\top\Gamma N = G_\theta^\top\,\mathrm{blkdiag}(W)\,E,
    \qquad D_1 = R^\top\Gamma R = G^\top W G + C_nL^2/3 .

Row ``k`` of :math:`A` is :math:`s_k(F^\top W_{x\cdot})_k - c_k(F^\top
W_{y\cdot})_k`, so the Taylor coefficients are

.. math::

    (\Lambda_a)_{kl} = \delta_{kl}\,[c_k(F^\top W_{xa})_k + s_k(F^\top W_{ya})_k]
        + F_{lk}\,[s_k W'_{l,xa} - c_k W'_{l,ya}],

:math:`Q^{(1)}_{ab,l} = W'_{l,ab}` and :math:`Q^{(2)}_{ab,ll} =
\tfrac12 W''_{l,ab}` (diagonal: each link's drag depends on its own angle).
This is the appendix's :math:`[\Lambda_1\ \Lambda_2] = [\mathrm{diag}(\lambda_1)\
\mathrm{diag}(\lambda_2)] + R_\eta^\top\Gamma\dot U_\eta +
\dot R_2^\top\Gamma U_\eta`, :math:`\Xi\Theta + (\Xi\Theta)^\top` and
:math:`\Theta^\top\Psi\Theta` written out; :func:`appendix_matrices` evaluates
the printed block formulas literally, and they agree (to rounding) once
:math:`\Theta := \mathrm{diag}(\vartheta, \vartheta)` is read as the 2n x 2
block matrix :math:`[\vartheta\ 0; 0\ \vartheta]` (the only reading under
which :math:`\Xi\Theta` is 2 x 2).  One misprint is in the text, not the
appendix: section 3.2.2 writes the shape-derivative weight as ``W := B``;
joint angles are :math:`\varphi = B^\top\vartheta`, so :math:`W = B^\top`
(:math:`W^\top W = BB^\top`).
"""

import numpy as np

from .model import LinkChain
from .plant import actuated_columns
from ...core.errors import InvalidModelError
from ...core.model import BilinearRectifier


def drag_tensors(chain, eta):
    """Return ``W, W', W''`` (each (n, 2, 2)): link drag tensors and their derivatives."""
    ct, co = chain.ct, chain.cn - chain.ct
    s2, c2 = np.sin(2 * eta), np.cos(2 * eta)
    sin_sq = np.sin(eta) ** 2
    W = np.empty((chain.n, 2, 2))
    W[:, 0, 0] = ct + co * sin_sq
    W[:, 0, 1] = W[:, 1, 0] = -0.5 * co * s2
    W[:, 1, 1] = chain.cn - co * sin_sq
    W1 = np.empty_like(W)
    W1[:, 0, 0] = co * s2
    W1[:, 0, 1] = W1[:, 1, 0] = -co * c2
    W1[:, 1, 1] = -co * s2
    W2 = np.empty_like(W)
    W2[:, 0, 0] = 2 * co * c2
    W2[:, 0, 1] = W2[:, 1, 0] = 2 * co * s2
    W2[:, 1, 1] = -2 * co * c2
    return W, W1, W2


def _check_eta(chain, eta):
    eta = np.array(eta, dtype=float).reshape(-1)
    if eta.shape != (chain.n,) or not np.all(np.isfinite(eta)):
        raise InvalidModelError(f'eta must hold {chain.n} finite link angles (rad), '
                                f'got shape {eta.shape}')
    return eta


def bilinear_matrices(chain, eta):
    """
    Matrices of (2.6) at posture ``eta`` from the derivation above.

    Returns a dict with ``J, D, K`` (n, n), ``A0`` (n, 2), ``Lambda``
    (2, n, n), ``Q0`` (2, 2), ``Q1`` (2, 2, n), ``Q2`` (2, 2, n, n).
    """
    eta = _check_eta(chain, eta)
    F = chain.F
    s, c = np.sin(eta), np.cos(eta)
    W, W1, W2 = drag_tensors(chain, eta)
    FtW = np.einsum('jk,jab->kab', F, W)              # (F^T W_ab)_k
    A0 = s[:, None] * FtW[:, 0, :] - c[:, None] * FtW[:, 1, :]
    Lam = np.empty((2, chain.n, chain.n))
    for a in range(2):
        diag = c * FtW[:, 0, a] + s * FtW[:, 1, a]
        Lam[a] = (np.diag(diag) + s[:, None] * F.T * W1[None, :, 0, a]
                  - c[:, None] * F.T * W1[None, :, 1, a])
    gs, gc = F * s[None, :], F * c[None, :]            # columns of G: (F s_k, -F c_k)
    D1 = (gs.T @ (W[:, 0, 0, None] * gs) - gs.T @ (W[:, 0, 1, None] * gc)
          - gc.T @ (W[:, 1, 0, None] * gs) + gc.T @ (W[:, 1, 1, None] * gc))
    D1 += np.diag(chain.rotational_drag)
    Q2 = np.zeros((2, 2, chain.n, chain.n))
    idx = np.arange(chain.n)
    Q2[:, :, idx, idx] = 0.5 * np.moveaxis(W2, 0, -1)
    return {
        'J': chain.inertia_matrix(eta),
        'D': 0.5 * (D1 + D1.T) + chain.D_joint,
        'K': np.array(chain.K),
        'A0': A0,
        'Lambda': Lam,
        'Q0': W.sum(axis=0),
        'Q1': np.moveaxis(W1, 0, -1),
        'Q2': Q2,
    }


def appendix_matrices(chain, eta):
    r"""
    Evaluate the printed general formulas of appendix 6.2 literally (a cross-check).

    Block matrices of size 3n: :math:`\dot R_1 = [\Omega\dot G; 0]`,
    :math:`\dot R_2 = [\dot\Omega G; 0]`, :math:`U = [\Omega; 0]`,
    :math:`\dot U = [\dot\Omega; 0]`, :math:`[\lambda_1\ \lambda_2] =
    \dot R_1^\top\Gamma N`, :math:`\Xi = N^\top\Gamma\dot U`,
    :math:`\Psi = \dot U^\top\Gamma\dot U + \Delta + \Delta^\top` with
    :math:`[\delta_1\ \delta_2; \delta_3\ \delta_4] = -N^\top\Gamma U/2`.
    """
    eta = _check_eta(chain, eta)
    n = chain.n
    C, S = np.diag(np.cos(eta)), np.diag(np.sin(eta))
    F = chain.F
    Omega = np.block([[C, S], [-S, C]])
    Omega_dot = np.block([[-S, C], [-C, -S]])
    G = np.vstack((F @ S, -F @ C))
    G_dot = np.vstack((F @ C, F @ S))
    Gam = chain.Gamma
    zero = np.zeros((n, 2 * n))
    R = np.vstack((Omega @ G, np.eye(n)))
    N = chain.N(eta)
    R1 = np.vstack((Omega @ G_dot, np.zeros((n, n))))
    R2 = np.vstack((Omega_dot @ G, np.zeros((n, n))))
    U = np.vstack((Omega, zero))
    U_dot = np.vstack((Omega_dot, zero))
    lam = R1.T @ Gam @ N
    LL = np.hstack((np.diag(lam[:, 0]), np.diag(lam[:, 1]))) + R.T @ Gam @ U_dot + R2.T @ Gam @ U
    Xi = N.T @ Gam @ U_dot
    dl = -N.T @ Gam @ U / 2
    Delta = np.block([[np.diag(dl[0, :n]), np.diag(dl[0, n:])],
                      [np.diag(dl[1, :n]), np.diag(dl[1, n:])]])
    Psi = U_dot.T @ Gam @ U_dot + Delta + Delta.T
    blocks = (slice(0, n), slice(n, 2 * n))
    Q1 = np.empty((2, 2, n))
    Q2 = np.empty((2, 2, n, n))
    for a in range(2):
        for b in range(2):
            # Xi Theta + (Xi Theta)^T with Theta = [v 0; 0 v]: entry (a, b) is
            # Xi[a, block b] v + Xi[b, block a] v.
            Q1[a, b] = Xi[a, blocks[b]] + Xi[b, blocks[a]]
            Q2[a, b] = Psi[blocks[a], blocks[b]]
    Q2 = 0.5 * (Q2 + np.swapaxes(Q2, -1, -2))
    return {
        'J': chain.inertia_matrix(eta),
        'D': chain.D_joint + R.T @ Gam @ R,
        'K': np.array(chain.K),
        'A0': R.T @ Gam @ N,
        'Lambda': np.stack((LL[:, :n], LL[:, n:])),
        'Q0': N.T @ Gam @ N,
        'Q1': Q1,
        'Q2': Q2,
    }


def straight_matrices(chain):
    r"""
    Evaluate the simplified straight-posture (eta = 0) formulas of appendix 6.2.

    :math:`J = J_o + F^\top MF`, :math:`D = LC_nL/3 + F^\top C_nF + BD_oB^\top`,
    :math:`\Lambda = F^\top C_o + \mathrm{diag}(F^\top C_te)`,
    :math:`A(\vartheta) = [\Lambda\vartheta,\ -F^\top C_ne]` and
    :math:`Q(\vartheta) = [e^\top C_te + \vartheta^\top C_o\vartheta,\
    -\vartheta^\top C_oe;\ -e^\top C_o\vartheta,\ e^\top C_ne -
    \vartheta^\top C_o\vartheta]`.
    """
    n, F = chain.n, chain.F
    Co = np.diag(chain.cn - chain.ct)
    e = np.ones(n)
    Q1 = np.zeros((2, 2, n))
    Q1[0, 1] = Q1[1, 0] = -(chain.cn - chain.ct)
    Q2 = np.zeros((2, 2, n, n))
    Q2[0, 0], Q2[1, 1] = Co, -Co
    A0 = np.zeros((n, 2))
    A0[:, 1] = -F.T @ (chain.cn * e)
    L = np.diag(chain.half_lengths)
    return {
        'J': np.diag(chain.inertias) + F.T @ np.diag(chain.masses) @ F,
        'D': L @ np.diag(chain.cn) @ L / 3 + F.T @ np.diag(chain.cn) @ F + chain.D_joint,
        'K': np.array(chain.K),
        'A0': A0,
        'Lambda': np.stack((F.T @ Co + np.diag(F.T @ (chain.ct * e)), np.zeros((n, n)))),
        'Q0': np.diag([chain.ct.sum(), chain.cn.sum()]),
        'Q1': Q1,
        'Q2': Q2,
    }


def bilinearize(chain, eta=None, actuated_joints=None, actuator_names=None,
                shape_names=None, name=None):
    r"""
    Return the :class:`BilinearRectifier` (2.6) of ``chain`` about posture ``eta``.

    ``actuated_joints`` (1-based joint numbers, default all) selects the
    columns of :math:`B`.  ``weights['joints']`` is :math:`BB^\top` over
    *all* joints (the joint-angle weight of the shape objectives, also
    under-actuated).
    """
    if not isinstance(chain, LinkChain):
        raise InvalidModelError(f'chain must be a LinkChain, got {type(chain).__name__}')
    eta = np.zeros(chain.n) if eta is None else _check_eta(chain, eta)
    mats = bilinear_matrices(chain, eta)
    cols = actuated_columns(chain.n, actuated_joints)
    if actuator_names is None:
        actuator_names = tuple(f'joint_{k + 1}' for k in cols)
    if shape_names is None:
        shape_names = tuple(f'link_{i + 1}' for i in range(chain.n))
    return BilinearRectifier(
        J=mats['J'], D=mats['D'], K=mats['K'], B=chain.B[:, cols],
        Lambda=mats['Lambda'], Q0=mats['Q0'], m=chain.m, A0=mats['A0'],
        Q1=mats['Q1'], Q2=mats['Q2'], eta=eta, shape_names=shape_names,
        actuator_names=actuator_names, weights={'joints': chain.B @ chain.B.T},
        name=name or f'{chain.name} (n={chain.n})')
