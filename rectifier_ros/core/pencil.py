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

r"""Lemma 2: :math:`\min\{z^*Xz : z^*Yz = 1\}` for Hermitian X, Y, batched.

The minimum equals the largest element :math:`\lambda_o` of
:math:`\mathbb{L} = \{\lambda : X - \lambda Y \succeq 0\}`.  It is *not*
simply the largest real generalized eigenvalue of (X, Y): when X is
indefinite (input power) larger real eigenvalues can exist outside
:math:`\mathbb{L}`.

Method.  :math:`f(\lambda) = \lambda_{\min}(X - \lambda Y)` is concave, with
:math:`f(\lambda_o) = 0` and :math:`f < 0` beyond it; its supergradient is
:math:`-z^*Yz` for the unit minimizing eigenvector z.  Newton's method from
any point right of :math:`\lambda_o` therefore decreases monotonically to
:math:`\lambda_o` (each tangent lies above f), quadratically where the
smallest eigenvalue is simple.  The start is the Cholesky solution of the
definite pencil when X is positive definite (usually exact after one check),
else the Rayleigh bound :math:`y^*Xy / y^*Yy` of the top eigenvector y of Y.
A nonnegative slope while :math:`f < 0` proves :math:`\mathbb{L}` empty
(unbounded).  At a repeated :math:`\lambda_o` the eigenvector is the
combination of the null space of :math:`X - \lambda_oY` that maximizes
:math:`z^*Yz` (it is positive by the proof of Lemma 2).
"""

from dataclasses import dataclass

import numpy as np

OK = 0
INFEASIBLE = 1
UNBOUNDED = 2
FAILED = 3

STATUS_NAMES = {OK: 'ok', INFEASIBLE: 'infeasible', UNBOUNDED: 'unbounded', FAILED: 'failed'}

_EPS = np.finfo(float).eps


@dataclass
class PencilSolution:
    """Batched result: ``lam`` (K,), ``z`` (K, m) with ``z* Y z = 1``, ``status`` (K,)."""

    lam: np.ndarray
    z: np.ndarray
    status: np.ndarray
    iterations: int


def _hermitian(M):
    return 0.5 * (M + np.conj(np.swapaxes(M, -1, -2)))


def _quad(z, M):
    """Return Re(z_k^* M_k z_k) for stacked z (K, m), M (K, m, m)."""
    return np.einsum('ki,kij,kj->k', z.conj(), M, z).real


def max_lambda(X, Y, max_iter=60):
    """Solve Lemma 2 for each pair of a stack of Hermitian pencils.

    Parameters
    ----------
    X, Y : (K, m, m) or (m, m) complex array_like
        Hermitian matrices (symmetrized here; scipy's ``eigh`` does not check).
    max_iter : int
        Newton iterations at most.

    Returns
    -------
    PencilSolution
        ``status`` is OK, INFEASIBLE (Y has no positive eigenvalue: the
        constraint cannot be met), UNBOUNDED (no lambda makes X - lambda Y
        semidefinite) or FAILED (no convergence); ``lam`` is nan unless OK.
    """
    X = np.asarray(X, dtype=complex)
    Y = np.asarray(Y, dtype=complex)
    if X.ndim == 2:
        X, Y = X[None], Y[None]
    X, Y = _hermitian(X), _hermitian(Y)
    K, m = X.shape[0], X.shape[-1]
    tiny = np.finfo(float).tiny
    sx = np.maximum(np.linalg.norm(X, axis=(1, 2)), tiny)
    sy = np.maximum(np.linalg.norm(Y, axis=(1, 2)), tiny)
    Xn = X / sx[:, None, None]
    Yn = Y / sy[:, None, None]

    lam = np.full(K, np.nan)
    z_out = np.full((K, m), np.nan, dtype=complex)
    status = np.full(K, FAILED)

    wy, vy = np.linalg.eigh(Yn)
    feasible = wy[:, -1] > 1e2 * _EPS * m
    status[~feasible] = INFEASIBLE
    # Rayleigh upper bound: the top eigenvector of Y is feasible after scaling.
    y = vy[:, :, -1]
    upper = _quad(y, Xn) / np.where(feasible, wy[:, -1], 1.0)
    start = upper.copy()

    # Definite pencil estimate where X is positive definite.
    wx = np.linalg.eigvalsh(Xn)
    pd = feasible & (wx[:, 0] > 1e-13 * m)
    if np.any(pd):
        idx = np.flatnonzero(pd)
        L = np.linalg.cholesky(Xn[idx])
        Linv = np.linalg.inv(L)
        M = Linv @ Yn[idx] @ np.conj(np.swapaxes(Linv, -1, -2))
        mu = np.linalg.eigvalsh(_hermitian(M))[:, -1]
        good = mu > 0
        start[idx[good]] = np.minimum(start[idx[good]], 1.0 / mu[good])

    active = np.flatnonzero(feasible)
    lam_n = start.copy()
    hi = upper.copy()          # f(hi) <= 0 whenever L is nonempty
    lo = np.full(K, -np.inf)   # f(lo) >= 0: a point of L
    iterations = 0
    converged_z = {}
    for iterations in range(1, max_iter + 1):
        if active.size == 0:
            break
        lam_a = lam_n[active]
        w, v = np.linalg.eigh(Xn[active] - lam_a[:, None, None] * Yn[active])
        f = w[:, 0]
        z = v[:, :, 0]
        slope = _quad(z, Yn[active])  # = -f'(lambda)
        tol = 64 * _EPS * m * (1.0 + np.abs(lam_a))
        done = np.abs(f) <= tol
        pos = (~done) & (f > 0)
        neg = (~done) & (f < 0)
        lo[active[pos]] = lam_a[pos]
        hi[active[neg]] = np.minimum(hi[active[neg]], lam_a[neg])
        lo_a, hi_a = lo[active], hi[active]
        newton = lam_a + f / np.where(slope > 0, slope, np.inf)
        # f < 0 with a nonnegative slope and no point of L known: L is empty.
        unbounded = neg & (slope <= 1e2 * _EPS) & ~np.isfinite(lo_a)
        ok_newton = (slope > 0) & (newton > lo_a) & (newton < hi_a)
        bisect = np.where(np.isfinite(lo_a), 0.5 * (lo_a + hi_a), hi_a - 2 * np.abs(hi_a) - 1)
        new = np.where(ok_newton, newton, np.where(pos, 0.5 * (lam_a + hi_a), bisect))
        stalled = (~done) & (~unbounded) & (
            np.abs(new - lam_a) <= 4 * _EPS * (1 + np.abs(lam_a)))
        finish = done | stalled
        for j in np.flatnonzero(finish):
            k = active[j]
            converged_z[k] = (w[j], v[j])
            status[k] = OK
        status[active[unbounded]] = UNBOUNDED
        # Converged: one last Newton correction (no new eigendecomposition).
        polish = lam_a + f / np.where(slope > 0, slope, np.inf)
        lam_n[active] = np.where(unbounded, lam_a,
                                 np.where(finish, np.where(slope > 0, polish, lam_a), new))
        diverged = (~finish) & (~unbounded) & (lam_n[active] < -1e14)
        status[active[diverged]] = UNBOUNDED
        active = active[~(finish | unbounded | diverged)]

    for k, (w, v) in converged_z.items():
        tol_rep = 1e-9 * (1.0 + abs(lam_n[k]))
        cluster = np.flatnonzero(w <= w[0] + tol_rep)
        if cluster.size == 1:
            zk = v[:, 0]
        else:  # repeated lambda_o: best direction in the eigenspace
            E = v[:, cluster]
            wy_e, vy_e = np.linalg.eigh(_hermitian(E.conj().T @ Yn[k] @ E))
            zk = E @ vy_e[:, -1]
        q = np.real(np.vdot(zk, Y[k] @ zk))
        if q <= 0:
            status[k] = FAILED
            continue
        z_out[k] = zk / np.sqrt(q)
        lam[k] = lam_n[k] * sx[k] / sy[k]
    return PencilSolution(lam, z_out, status, iterations)
