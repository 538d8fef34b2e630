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
Lemma 2: :math:`\min\{z^*Xz : z^*Yz = 1\}` for Hermitian X, Y, batched.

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
from scipy import linalg
from scipy.linalg import lapack

OK = 0
INFEASIBLE = 1
UNBOUNDED = 2
FAILED = 3

STATUS_NAMES = {OK: 'ok', INFEASIBLE: 'infeasible', UNBOUNDED: 'unbounded', FAILED: 'failed'}

_EPS = np.finfo(float).eps


@dataclass
class PencilSolution:
    """
    Batched result: ``lam`` (K,), ``z`` (K, m) with ``z* Y z = 1``, ``status`` (K,).

    ``lower`` (K,) is the lower end of L where the Cholesky path solved the
    pencil (-inf when L is unbounded below, nan where unknown): the midpoint
    of L is the safest shift for a nearby pencil.
    """

    lam: np.ndarray
    z: np.ndarray
    status: np.ndarray
    iterations: int
    lower: np.ndarray = None


def _hermitian(M):
    return 0.5 * (M + np.conj(np.swapaxes(M, -1, -2)))


def _quad(z, M):
    """Return Re(z_k^* M_k z_k) for stacked z (K, m), M (K, m, m)."""
    return np.einsum('ki,kij,kj->k', z.conj(), M, z).real


def _cholesky_split(A, L, ok, idx):
    """Batched Cholesky of A[idx] into L; where it fails, ok = False (one LAPACK call each)."""
    try:
        L[idx] = np.linalg.cholesky(A[idx])
    except np.linalg.LinAlgError:
        potrf = lapack.zpotrf if np.iscomplexobj(A) else lapack.dpotrf
        eye = np.eye(A.shape[-1])
        for k in idx:
            c, info = potrf(A[k], lower=1, clean=1)
            if info == 0:
                L[k] = c
            else:
                ok[k] = False
                L[k] = eye


def _definite_estimate(Xn, Yn, shift, vectors):
    """
    Cholesky path: lambda = shift + 1/mu_max(L^-1 Y L^-*) where X - shift Y = L L^*.

    Returns (lam, z, mu_max, ok, lower) for the pencils where X - shift Y
    is positive definite (``ok``); z is unnormalized.  Since L^-1 Y L^-* is
    congruent to Y, mu_max <= 0 means Y has no positive eigenvalue; its
    smallest eigenvalue gives the lower end of L, shift + 1/mu_min (-inf when
    mu_min >= 0; nan where only the top eigenpair was computed).
    """
    Xs = Xn - shift[:, None, None] * Yn
    if Xn.shape[-1] >= _LOOP_SIZE:
        mu, z, ok = _definite_loop(Xs, Yn, vectors)
    else:
        mu, z, ok = _definite_batched(Xs, Yn, vectors)
    mu_max = mu[:, -1]
    lam = shift + 1.0 / np.where(mu_max > 0, mu_max, np.inf)
    mu_min = mu[:, 0]
    lower = np.where(mu_min < 0, shift + 1.0 / np.where(mu_min < 0, mu_min, -1.0), -np.inf)
    lower[np.isnan(mu_min)] = np.nan
    return lam, z, mu_max, ok, lower


#: From this size on the Cholesky path runs LAPACK per pencil (potrf, hegst: the
#: reduction L^-1 Y L^-* in one call) instead of batched numpy (inv and two products).
_LOOP_SIZE = 32


def _definite_loop(Xs, Yn, vectors):
    K, m = Xs.shape[0], Xs.shape[-1]
    mu = np.zeros((K, 2))                      # (mu_min, mu_max)
    z = np.zeros((K, m), dtype=complex) if vectors else None
    ok = np.zeros(K, dtype=bool)
    for k in range(K):
        c, info = lapack.zpotrf(Xs[k], lower=1, clean=1)
        if info != 0:
            continue
        d = np.abs(np.diagonal(c))
        if d.min() <= 1e-7 * max(d.max(), _EPS):
            continue
        M, info = lapack.zhegst(Yn[k], c, lower=1)
        if info != 0:
            continue
        if vectors:
            # Only the top pair (MRRR subset: a third of a full eigh); lambda_lo unknown.
            w, W = linalg.eigh(M, lower=True, subset_by_index=[m - 1, m - 1], driver='evr',
                               check_finite=False)
            x, info = lapack.ztrtrs(c, W[:, 0], lower=1, trans=2)   # L^* x = w
            if info != 0:
                continue
            z[k] = x
            mu[k] = (np.nan, w[0])
        else:
            w = np.linalg.eigvalsh(M, UPLO='L')
            mu[k] = (w[0], w[-1])
        ok[k] = True
    return mu, z, ok


def _lowest_pairs(A):
    """Return the two lowest eigenvalues (K, 2) and their vectors (K, m, 2) of Hermitian A."""
    K, m = A.shape[0], A.shape[-1]
    if m < _LOOP_SIZE or m < 3:
        w, v = np.linalg.eigh(A)
        return w[:, :2], v[:, :, :2]
    w = np.empty((K, 2))
    v = np.empty((K, m, 2), dtype=complex)
    for k in range(K):
        w[k], v[k] = linalg.eigh(A[k], subset_by_index=[0, 1], driver='evr',
                                 check_finite=False)
    return w, v


def _definite_batched(Xs, Yn, vectors):
    K = Xs.shape[0]
    ok = np.ones(K, dtype=bool)
    L = np.zeros_like(Xs)
    _cholesky_split(Xs, L, ok, np.arange(K))
    # Reject factorizations too close to singular to be trusted.
    diag = np.abs(np.diagonal(L, axis1=1, axis2=2))
    ok &= diag.min(axis=1) > 1e-7 * np.maximum(diag.max(axis=1), _EPS)
    Linv = np.linalg.inv(L)
    LinvH = np.conj(np.swapaxes(Linv, -1, -2))
    M = _hermitian(Linv @ Yn @ LinvH)
    if vectors:
        mu, W = np.linalg.eigh(M)
        z = np.einsum('kij,kj->ki', LinvH, W[:, :, -1])
    else:
        mu = np.linalg.eigvalsh(M)
        z = None
    return mu, z, ok


def max_lambda(X, Y, max_iter=60, shift=None, vectors=True, polish=True, fallback_shift=None,
               newton=True):
    """
    Solve Lemma 2 for each pair of a stack of Hermitian pencils.

    Parameters
    ----------
    X, Y : (K, m, m) or (m, m) complex array_like
        Hermitian matrices (symmetrized here; scipy's ``eigh`` does not check).
    max_iter : int
        Newton iterations at most.
    shift : float or (K,) array, optional
        A guess of a point of L, i.e. of a lambda with X - lambda Y positive
        definite (0 when X itself is; the objectives provide one for input
        power, see :meth:`Objective.definite_shift`).  Where the guess holds,
        one Cholesky factorization and one Hermitian eigenproblem solve the
        pencil; elsewhere Newton's method on f runs.
    vectors : bool
        Compute the optimizers z (else only lambda; faster for a grid).
    polish : bool
        Verify the Cholesky estimate with one Newton step (one more
        eigendecomposition); without it the estimate's accuracy is that of
        the Cholesky factor (condition number times machine precision).
    fallback_shift : float, (K,) array or a list of them, optional
        Further guesses, tried in turn by Cholesky where ``shift`` fails
        before Newton's method runs there (nan entries skip a pencil).
        Continuation along a frequency grid passes the middle of the
        neighbours' L as ``shift`` and points closer to their lambda here.
    newton : bool
        False leaves the feasible pencils where no shift gave a Cholesky
        factor unsolved (status FAILED, lam nan) instead of running Newton
        there.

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
    to_n = sy / sx                      # lambda_n = lambda * sy / sx

    lam = np.full(K, np.nan)
    z_out = np.full((K, m), np.nan, dtype=complex)
    status = np.full(K, FAILED)

    shift_n = np.zeros(K) if shift is None else np.broadcast_to(
        np.asarray(shift, dtype=float), (K,)) * to_n
    est, z_est, mu_max, pd, lower_n = _definite_estimate(Xn, Yn, shift_n, vectors or polish)
    fallbacks = [] if fallback_shift is None else (
        list(fallback_shift) if isinstance(fallback_shift, (list, tuple)) else [fallback_shift])
    for fallback in fallbacks:
        if np.all(pd):
            break
        retry = np.flatnonzero(~pd)
        fb = np.broadcast_to(np.asarray(fallback, dtype=float), (K,))[retry] * to_n[retry]
        ok_fb = np.isfinite(fb)
        retry, fb = retry[ok_fb], fb[ok_fb]
        if retry.size == 0:
            continue
        e2, z2, m2, p2, l2 = _definite_estimate(Xn[retry], Yn[retry], fb, vectors or polish)
        est[retry], mu_max[retry], pd[retry], lower_n[retry] = e2, m2, p2, l2
        if z_est is not None:
            z_est[retry] = z2
    lower = np.where(pd, lower_n / to_n, np.nan)
    infeasible_pd = pd & (mu_max <= 1e2 * _EPS * m)
    status[infeasible_pd] = INFEASIBLE
    fast = pd & ~infeasible_pd
    if not polish and np.any(fast):
        idx = np.flatnonzero(fast)
        status[idx] = OK
        lam[idx] = est[idx] / to_n[idx]
        if vectors:
            zk = z_est[idx]
            q = _quad(zk, Y[idx])
            z_out[idx] = zk / np.sqrt(np.where(q > 0, q, np.nan))[:, None]
    if polish and np.any(fast):
        # One Newton step verifies the Cholesky estimate (f ~ 0 there) and polishes it.
        idx = np.flatnonzero(fast)
        w, v = _lowest_pairs(Xn[idx] - est[idx, None, None] * Yn[idx])
        f = w[:, 0]
        zv = v[:, :, 0]
        slope = _quad(zv, Yn[idx])
        gap = w[:, 1] - w[:, 0] if m > 1 else np.ones(idx.size)
        tol = 1e3 * _EPS * m * (1.0 + np.abs(est[idx]))
        good = (np.abs(f) <= tol) & (slope > 0) & (gap > 1e-9 * (1.0 + np.abs(est[idx])))
        for j in np.flatnonzero(good):
            k = idx[j]
            zk = zv[j]
            q = np.real(np.vdot(zk, Y[k] @ zk))
            if q <= 0:
                continue
            status[k] = OK
            lam[k] = (est[k] + f[j] / slope[j]) / to_n[k]
            z_out[k] = zk / np.sqrt(q)
        fast[idx[good]] = status[idx[good]] != OK   # keep the failures for Newton
        fast[idx[~good]] = True
    done = status == OK
    rest = np.flatnonzero(~pd & ~done) if not polish else np.flatnonzero(
        ~infeasible_pd & ~done)
    if rest.size and not newton:
        # Still classify the infeasible ones (Y has no positive eigenvalue): cheap.
        top = np.linalg.eigvalsh(Yn[rest])[:, -1]
        status[rest[top <= 1e2 * _EPS * m]] = INFEASIBLE
    if rest.size == 0 or not newton:
        return PencilSolution(lam, z_out, status, 1, lower)
    sub = _newton(Xn[rest], Yn[rest], np.where(fast[rest], est[rest], np.nan), max_iter)
    lam_n, z_sub, st_sub, iterations = sub
    for j, k in enumerate(rest):
        status[k] = st_sub[j]
        if st_sub[j] != OK:
            continue
        zk = z_sub[j]
        q = np.real(np.vdot(zk, Y[k] @ zk))
        if q <= 0:
            status[k] = FAILED
            continue
        z_out[k] = zk / np.sqrt(q)
        lam[k] = lam_n[j] / to_n[k]
    return PencilSolution(lam, z_out, status, iterations + 1, lower)


def _newton(Xn, Yn, start_hint, max_iter):
    """Newton's method on f(lambda) = lambda_min(X - lambda Y) (see the module docstring)."""
    K, m = Xn.shape[0], Xn.shape[-1]
    status = np.full(K, FAILED)
    if m >= _LOOP_SIZE:       # only the top pair of Y is used
        wy = np.zeros((K, 1))
        vy = np.zeros((K, m, 1), dtype=complex)
        for k in range(K):
            wy[k], vy[k] = linalg.eigh(Yn[k], subset_by_index=[m - 1, m - 1], driver='evr',
                                       check_finite=False)
    else:
        wy, vy = np.linalg.eigh(Yn)
    feasible = wy[:, -1] > 1e2 * _EPS * m
    status[~feasible] = INFEASIBLE
    # Rayleigh upper bound: the top eigenvector of Y is feasible after scaling.
    y = vy[:, :, -1]
    upper = _quad(y, Xn) / np.where(feasible, wy[:, -1], 1.0)
    start = np.where(np.isfinite(start_hint), np.minimum(start_hint, upper), upper)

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
        w, v = _lowest_pairs(Xn[active] - lam_a[:, None, None] * Yn[active])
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

    z_out = np.full((K, m), np.nan, dtype=complex)
    for k, (w, v) in converged_z.items():
        tol_rep = 1e-9 * (1.0 + abs(lam_n[k]))
        if w.size < m and w[-1] <= w[0] + tol_rep:
            # Maybe repeated beyond the pairs computed: the whole spectrum decides.
            w, v = np.linalg.eigh(Xn[k] - lam_n[k] * Yn[k])
        cluster = np.flatnonzero(w <= w[0] + tol_rep)
        if cluster.size == 1:
            z_out[k] = v[:, 0]
        else:  # repeated lambda_o: best direction in the eigenspace
            E = v[:, cluster]
            _, vy_e = np.linalg.eigh(_hermitian(E.conj().T @ Yn[k] @ E))
            z_out[k] = E @ vy_e[:, -1]
    return lam_n, z_out, status, iterations
