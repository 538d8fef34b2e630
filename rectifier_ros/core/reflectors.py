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
Orthonormal complements of a few vectors as products of Householder reflectors.

For a stack of n-by-r matrices C (r small) the QR factorization
:math:`C = Q R` gives :math:`Q = H_1 \cdots H_r = I - U T U^*` (compact WY
form: U n-by-r, T r-by-r upper triangular), and the last n - r columns of Q,
:math:`V = Q E`, are an orthonormal basis of the complement of range C.
Products with V then cost O(n^2 r) instead of O(n^3):

.. math:: V^* A V = (Q^* A Q)_{r:, r:}, \qquad
          Q^* A Q = A - U T^* (U^* A) - (A U) T U^* + U T^* (U^* A U) T U^* .

The shape basis of the fixed-frequency problem (``core/problem.py``) uses it
with C = Z(omega)^* N, one column per unactuated degree of freedom.
"""

import numpy as np


class Complement:
    """
    Orthonormal bases V (K, n, n - r) of the complements of range C (K, n, r).

    The reflectors come from LAPACK's QR (``numpy.linalg.qr(mode='raw')``);
    T is formed by the recurrence of LAPACK's ``larft``.
    """

    def __init__(self, C):
        C = np.asarray(C, dtype=complex)
        K, n, r = C.shape
        if r == 1:
            one = _one_reflector(C[:, :, 0])
            if one is not None:
                self.U, self.T = one
                self.r, self.n = r, n
                self._UH = np.conj(np.swapaxes(self.U, 1, 2))
                self._TH = np.conj(self.T)
                return
        h, tau = np.linalg.qr(C, mode='raw')      # h (K, r, n): Fortran order
        U = np.swapaxes(h, 1, 2).copy()
        rows = np.arange(n)[:, None]
        cols = np.arange(r)[None, :]
        U = np.where(rows > cols, U, 0)
        U[:, np.arange(r), np.arange(r)] = 1.0
        T = np.zeros((K, r, r), dtype=complex)
        for j in range(r):
            T[:, j, j] = tau[:, j]
            if j:
                g = np.einsum('kia,ki->ka', U[:, :, :j].conj(), U[:, :, j])
                T[:, :j, j] = -tau[:, j, None] * np.einsum('kab,kb->ka', T[:, :j, :j], g)
        self.U, self.T, self.r, self.n = U, T, r, n
        self._UH = np.conj(np.swapaxes(U, 1, 2))
        self._TH = np.conj(np.swapaxes(T, 1, 2))

    def basis(self):
        """Return V = (I - U T U^*)[:, r:] explicitly, (K, n, n - r)."""
        r = self.r
        if r == 1:
            u = self.U[:, :, 0]
            V = -(self.T[:, 0, 0, None, None] * u[:, :, None]) * u[:, None, 1:].conj()
            V[:, 1:, :] += np.eye(self.n - 1)
            return V
        V = -(self.U @ (self.T @ self._UH[:, :, r:]))
        V[:, r:, :] += np.eye(self.n - r)
        return V

    def right(self, A):
        """Return A V for A (K, m, n)."""
        AQ = A - (A @ self.U) @ (self.T @ self._UH)
        return AQ[:, :, self.r:]

    def sandwich(self, A):
        """
        Return V^* A V for A (K, n, n) (or (n, n), broadcast).

        With one reflector A may also be (..., K, n, n): several matrices per basis.
        """
        if self.r == 1:
            if np.ndim(A) == 2:
                A = np.broadcast_to(A, (self.U.shape[0], self.n, self.n))
            return self._sandwich_one(A)
        A = np.broadcast_to(A, (self.U.shape[0], self.n, self.n))
        UHA = self._UH @ A                       # (K, r, n)
        AU = A @ self.U                          # (K, n, r)
        UHAU = UHA @ self.U                      # (K, r, r)
        THUHA = self._TH @ UHA
        QAQ = (A - self.U @ THUHA - (AU @ self.T) @ self._UH
               + self.U @ ((self._TH @ UHAU @ self.T) @ self._UH))
        return QAQ[:, self.r:, self.r:]

    def _sandwich_one(self, A):
        r"""
        V^* A V for one reflector, :math:`Q = I - \tau u u^*`, from two products with A.

        .. math:: (Q^* A Q)_{1:,1:} = A_{1:,1:} - u_{1:}(\bar\tau\, u^*A)_{1:}
                  - (\tau A u - |\tau|^2 (u^*Au)\, u)_{1:}\, u_{1:}^*

        A is (..., K, n, n); the rank-two update is one product of (n-1, 2) and
        (2, n-1) factors, subtracted in place (one (..., K, n-1, n-1) array formed).
        """
        u = self.U[:, :, 0]                      # (K, n), u[0] = 1
        uc = u.conj()
        t = self.T[:, 0, 0]
        uHA = (uc[:, None, :] @ A)[..., 0, :]     # u^* A, (..., K, n)
        Au = (A @ u[:, :, None])[..., 0]          # A u, (..., K, n)
        uAu = np.sum(uc * Au, axis=-1)
        m = self.n - 1
        left = np.empty(A.shape[:-2] + (m, 2), dtype=complex)
        right = np.empty(A.shape[:-2] + (2, m), dtype=complex)
        left[..., 0] = u[:, 1:]
        np.multiply(t[:, None], Au[..., 1:], out=left[..., 1])
        left[..., 1] -= (np.abs(t) ** 2 * uAu)[..., None] * u[:, 1:]
        np.multiply(np.conj(t)[:, None], uHA[..., 1:], out=right[..., 0, :])
        right[..., 1, :] = uc[:, 1:]
        out = left @ right
        np.subtract(A[..., 1:, 1:], out, out=out)
        return out


def _one_reflector(c):
    r"""
    One Householder reflector per column c (K, n): U (K, n, 1), T (K, 1, 1), or None.

    As LAPACK's ``larfg``: :math:`(I - \tau u u^*)^* c = \beta e_1` with
    :math:`\beta = -\operatorname{sign}(\Re c_1)\|c\|`,
    :math:`\tau = (\beta - c_1)/\beta` and :math:`u = [1; c_{2:}/(c_1 - \beta)]`,
    computed on c scaled by a power of two (exactly) to a largest entry in
    [1/2, 1).  None when a column is zero, not finite or of extreme scale
    (the QR factorization handles those).
    """
    scale = np.abs(c).max(axis=1)
    if not np.all((scale > 1e-290) & (scale < 1e290)):
        return None
    c = c * np.ldexp(1.0, -np.frexp(scale)[1])[:, None]
    alpha = c[:, 0]
    beta = -np.copysign(np.sqrt(np.sum(c.real ** 2 + c.imag ** 2, axis=1)), alpha.real)
    U = np.empty(c.shape + (1,), dtype=complex)
    U[:, 0, 0] = 1.0
    U[:, 1:, 0] = c[:, 1:] / (alpha - beta)[:, None]
    return U, ((beta - alpha) / beta)[:, None, None]
