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
    """Return (M + M^*) / 2 of a stack of square matrices, as one new array."""
    out = np.empty_like(M, dtype=complex)
    np.conjugate(np.swapaxes(M, -1, -2), out=out)
    out += M
    out *= 0.5
    return out


def _quad(z, M):
    """Return Re(z_k^* M_k z_k) for stacked z (K, m), M (K, m, m)."""
    return np.einsum('ki,kij,kj->k', z.conj(), M, z).real


def _shift_table(shift, fallbacks, scale):
    """
    Return the shifts to try, times ``scale`` (K,), as K lists of Python floats.

    ``shift`` and each of ``fallbacks`` is a scalar or a (K,) array: a few
    per pencil, where numpy's cost per call would exceed the arithmetic.
    """
    K = scale.size
    rows = [0.0 if shift is None else shift] + fallbacks
    table = np.empty((len(rows), K))
    for i, value in enumerate(rows):
        if np.ndim(value) and np.size(value) != K:
            raise ValueError(f'a shift has {np.size(value)} entries for {K} pencils')
        table[i] = value
    return (table * scale).T.tolist()


def _cholesky_estimate(Xk, Yk, shift, vectors):
    """
    Cholesky path for one pencil: lambda = shift + 1/mu_max(L^-1 Y L^-*), X - shift Y = L L^*.

    Returns None where X - shift Y is not safely positive definite, else
    ``(lam, mu_max, lower, z)``: z (unnormalized, only with ``vectors``) is the
    optimizer.  Since L^-1 Y L^-* is congruent to Y, mu_max <= 0 means Y has
    no positive eigenvalue; its smallest eigenvalue mu_min gives the lower end
    of L, shift + 1/mu_min (-inf when mu_min >= 0; nan with ``vectors``, where
    only the top eigenpair is computed).  One LAPACK sequence per pencil:
    potrf, hegst (L^-1 Y L^-* in one call), then the eigenvalues.
    """
    c, info = lapack.zpotrf(Xk - shift * Yk, lower=1, clean=1)
    if info != 0:
        return None
    d = np.abs(c.diagonal()).tolist()
    if min(d) <= 1e-7 * max(max(d), _EPS):      # too close to singular to trust
        return None
    M, info = lapack.zhegst(Yk, c, lower=1)
    if info != 0:
        return None
    m = Xk.shape[-1]
    z = None
    if vectors:
        # Only the top pair (MRRR subset: a third of a full eigh); lambda_lo unknown.
        w, W, _, _, info = lapack.zheevr(M, compute_v=1, range='I', lower=1, il=m, iu=m)
        if info != 0:
            return None
        z, info = lapack.ztrtrs(c, W[:, 0], lower=1, trans=2)   # L^* z = w
        if info != 0:
            return None
        mu_min, mu_max = np.nan, float(w[0])
    else:
        w, _, info = lapack.zheevd(M, compute_v=0, lower=1, overwrite_a=1)
        if info != 0:
            return None
        mu_min, mu_max = float(w[0]), float(w[-1])
    lam = shift + 1.0 / mu_max if mu_max > 0 else shift
    lower = shift + 1.0 / mu_min if mu_min < 0 else (np.nan if mu_min != mu_min else -np.inf)
    return lam, mu_max, lower, z


#: Below this order the lowest eigenpairs come from the full decomposition (heevd, what
#: ``numpy.linalg.eigh`` computes), from it on from the MRRR subset (heevr): the phase
#: of an eigenvector, hence of the gait, is each driver's own convention.
_SUBSET_SIZE = 32


def _lowest_pair(A):
    """Return the two lowest eigenvalues (2,) (one when m = 1) and their vectors of Hermitian A."""
    m = A.shape[-1]
    if m >= _SUBSET_SIZE:
        w, v, _, _, info = lapack.zheevr(A, compute_v=1, range='I', lower=1, il=1, iu=2)
        if info == 0:
            return w[:2], v[:, :2]
    else:
        w, v, info = lapack.zheevd(A, compute_v=1, lower=1)
        if info == 0:
            return w[:2], v[:, :2]
    w, v = np.linalg.eigh(A)
    return w[:2], v[:, :2]


def _lowest_pairs(A):
    """Return the two lowest eigenvalues (K, 2) and their vectors (K, m, 2) of Hermitian A."""
    K, m = A.shape[0], A.shape[-1]
    if m < 3:
        w, v = np.linalg.eigh(A)
        return w[:, :2], v[:, :, :2]
    w = np.empty((K, 2))
    v = np.empty((K, m, 2), dtype=complex)
    for k in range(K):
        w[k], v[k] = _lowest_pair(A[k])
    return w, v


def _top_eigenvalue(A):
    """Return the largest eigenvalue (K,) of each Hermitian A[k]."""
    K, m = A.shape[0], A.shape[-1]
    out = np.empty(K)
    for k in range(K):
        w, _, _, _, info = lapack.zheevr(A[k], compute_v=0, range='I', lower=1, il=m, iu=m)
        out[k] = w[0] if info == 0 else np.linalg.eigvalsh(A[k])[-1]
    return out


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
    return max_lambda_pair(np.stack((X, Y)), max_iter, shift, vectors, polish,
                           fallback_shift, newton)


def max_lambda_pair(pair, max_iter=60, shift=None, vectors=True, polish=True,
                    fallback_shift=None, newton=True):
    """:func:`max_lambda` of the pencils X = pair[0], Y = pair[1] ((2, K, m, m) complex)."""
    # The Hermitian parts (one array formed), each scaled to unit Frobenius norm in place.
    Xn, Yn = normalized = _hermitian(pair)
    K, m = Xn.shape[0], Xn.shape[-1]
    flat = normalized.reshape(2, K, m * m)
    squares = (np.einsum('ski,ski->sk', flat.real, flat.real)
               + np.einsum('ski,ski->sk', flat.imag, flat.imag))
    sx, sy = norms = np.maximum(np.sqrt(squares), np.finfo(float).tiny)
    normalized /= norms[:, :, None, None]
    to_n = sy / sx                      # lambda_n = lambda * sy / sx

    # lambda, the lower end of L and the Cholesky estimates (normalized) that need Newton.
    lam, lower, est = np.full((3, K), np.nan)
    z_out = np.full((K, m), np.nan, dtype=complex)
    status = np.full(K, FAILED)
    fallbacks = [] if fallback_shift is None else (
        list(fallback_shift) if isinstance(fallback_shift, (list, tuple)) else [fallback_shift])
    shifts = _shift_table(shift, fallbacks, to_n)     # normalized shifts per pencil
    infeasible_tol = 1e2 * _EPS * m
    rest = []
    for k in range(K):
        hit = None
        for sk in shifts[k]:
            if sk == sk and abs(sk) != np.inf:
                hit = _cholesky_estimate(Xn[k], Yn[k], sk, vectors or polish)
                if hit is not None:
                    break
        if hit is None:
            rest.append(k)
            continue
        e, mu_max, lo, zk = hit
        lower[k] = lo / to_n[k]
        if mu_max <= infeasible_tol:
            status[k] = INFEASIBLE
            continue
        if not polish:
            status[k] = OK
            lam[k] = e / to_n[k]
            if vectors:
                q = sy[k] * np.real(np.vdot(zk, Yn[k] @ zk))
                z_out[k] = zk / np.sqrt(q) if q > 0 else np.nan
            continue
        # One Newton step verifies the Cholesky estimate (f ~ 0 there) and polishes it.
        w, v = _lowest_pair(Xn[k] - e * Yn[k])
        f = float(w[0])
        zv = v[:, 0]
        slope = np.real(np.vdot(zv, Yn[k] @ zv))
        gap = float(w[1] - w[0]) if m > 1 else 1.0
        scale = 1.0 + abs(e)
        if abs(f) <= 1e3 * _EPS * m * scale and slope > 0 and gap > 1e-9 * scale:
            q = sy[k] * slope
            if q > 0:
                status[k] = OK
                lam[k] = (e + f / slope) / to_n[k]
                z_out[k] = zv / np.sqrt(q)
                continue
        est[k] = e                      # Newton starts from the estimate
        rest.append(k)
    rest = np.array(rest, dtype=int)
    if rest.size and not newton:
        # Still classify the infeasible ones (Y has no positive eigenvalue): cheap.
        top = _top_eigenvalue(Yn[rest])
        status[rest[top <= infeasible_tol]] = INFEASIBLE
    if rest.size == 0 or not newton:
        return PencilSolution(lam, z_out, status, 1, lower)
    sub = _newton(Xn[rest], Yn[rest], est[rest], max_iter)
    lam_n, z_sub, st_sub, iterations = sub
    for j, k in enumerate(rest):
        status[k] = st_sub[j]
        if st_sub[j] != OK:
            continue
        zk = z_sub[j]
        q = sy[k] * np.real(np.vdot(zk, Yn[k] @ zk))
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
    wy = np.zeros((K, 1))                   # only the top pair of Y is used
    vy = np.zeros((K, m, 1), dtype=complex)
    for k in range(K):
        w, v, _, _, info = lapack.zheevr(Yn[k], compute_v=1, range='I', lower=1, il=m, iu=m)
        if info != 0:
            w, v = np.linalg.eigh(Yn[k])
            w, v = w[-1:], v[:, -1:]
        wy[k], vy[k] = w[:1], v[:, :1]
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
