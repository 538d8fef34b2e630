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
        V = -(self.U @ (self.T @ self._UH[:, :, r:]))
        V[:, r:, :] += np.eye(self.n - r)
        return V

    def right(self, A):
        """Return A V for A (K, m, n)."""
        AQ = A - (A @ self.U) @ (self.T @ self._UH)
        return AQ[:, :, self.r:]

    def sandwich(self, A):
        """Return V^* A V for A (K, n, n) (or (n, n), broadcast)."""
        A = np.broadcast_to(A, (self.U.shape[0], self.n, self.n))
        if self.r == 1:
            return self._sandwich_one(A)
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
        """
        u = self.U[:, :, 0]                      # (K, n), u[0] = 1
        uc = u.conj()
        t = self.T[:, 0, 0]
        uHA = (uc[:, None, :] @ A)[:, 0, :]       # u^* A, (K, n)
        Au = (A @ u[:, :, None])[:, :, 0]         # A u, (K, n)
        uAu = np.einsum('ki,ki->k', uc, Au)
        row = np.conj(t)[:, None] * uHA[:, 1:]
        col = t[:, None] * Au[:, 1:] - (np.abs(t) ** 2 * uAu)[:, None] * u[:, 1:]
        return A[:, 1:, 1:] - u[:, 1:, None] * row[:, None, :] - col[:, :, None] * uc[:, None, 1:]
