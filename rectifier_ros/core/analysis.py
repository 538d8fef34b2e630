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

"""
Analyses beside the optimal gait: basic gait (2.8), Lemma 5, natural modes.

The steady speed of an imposed motion (4.10) is
:func:`rectifier_ros.core.solver.steady_speed`, re-exported here.
"""

from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize

from .errors import InvalidArgumentError
from .gait import Gait
from .objectives import shape_weight
from .solver import steady_speed
from .validation import as_real_array, check_frequency, check_speed

__all__ = ['basic_gait', 'BasicGait', 'min_perturbation_gait', 'natural_modes',
           'NaturalModes', 'steady_speed']


@dataclass(frozen=True, eq=False)
class BasicGait:
    r"""
    The basic gait (2.8) at one frequency.

    ``thrust_ratio`` is the maximum of :math:`j\omega\hat\vartheta^*
    S\hat\vartheta / \hat\vartheta^* M\hat\vartheta` (= omega lambda_o)
    in the requested direction; ``gait`` carries the shape normalized to
    ``theta_hat^* M theta_hat = 1`` (or scaled to a speed) with the least-squares
    input :math:`\hat u = B^+ Z\hat\vartheta`.
    """

    omega: float
    thrust_ratio: float
    gait: Gait


def _subspace_basis(model, subspace):
    if subspace is None:
        return np.eye(model.n)
    sub = np.asarray(subspace)
    if sub.ndim == 1:
        idx = sub.astype(int)
        if np.any(idx < 0) or np.any(idx >= model.n) or len(set(idx)) != idx.size:
            raise InvalidArgumentError('subspace indices must be distinct and in range')
        E = np.zeros((model.n, idx.size))
        E[idx, np.arange(idx.size)] = 1.0
        return E
    E = as_real_array(sub, 'subspace', (model.n, None), error=InvalidArgumentError)
    q, _ = np.linalg.qr(E)
    return q


def basic_gait(model, omega, weight=None, subspace=None, direction=1.0, speed=None):
    r"""
    Return the basic gait (2.8): maximum thrust per weighted amplitude at ``omega``.

    Parameters
    ----------
    model : BilinearRectifier
        The model.
    omega : float
        Frequency (rad/s).
    weight : None, str or array_like
        Amplitude weighting :math:`M = W^\top W` as in
        :func:`rectifier_ros.core.objectives.shape_weight` (None: identity,
        i.e. :math:`\|\hat\vartheta\|^2` as in (2.8); a name such as
        ``'curvature'`` picks ``model.weights``).
    subspace : None, index list or (n, r) array
        Restrict the shape to these coordinates / this span (the batoid's
        body-fixed case).
    direction : float
        Sign of the desired thrust along the first axis.
    speed : float, optional
        Scale the gait so that (4.10) predicts this speed.

    """
    w = check_frequency(omega)
    E = _subspace_basis(model, subspace)
    M = np.eye(model.n) if weight is None else shape_weight(model, weight)
    Ms = E.T @ M @ E
    Ss = E.T @ (1j * w * model.skew) @ E
    sign = 1.0 if float(direction) >= 0 else -1.0
    try:
        vals, vecs = linalg.eigh(sign * Ss, Ms)
    except linalg.LinAlgError:
        raise InvalidArgumentError('the amplitude weighting is singular on the chosen '
                                   'subspace; restrict the subspace or add weight') from None
    xi = vecs[:, -1]
    theta_hat = E @ xi
    theta_hat = theta_hat / np.sqrt(np.real(np.vdot(theta_hat, M @ theta_hat)))
    ratio = float(vals[-1])
    if speed is not None:
        v = check_speed(speed)
        num = np.real(np.vdot(theta_hat, 1j * w * model.skew @ theta_hat))
        q = np.real(np.vdot(theta_hat, model.Qd @ theta_hat))
        s2 = 2 * model.a1 * v / (num - v * q) if num != v * q else -1.0
        if s2 <= 0:
            raise InvalidArgumentError(f'the basic gait at {w:g} rad/s cannot reach {v:g}')
        theta_hat = theta_hat * np.sqrt(s2)
    Z = model.impedance(w, 0.0 if speed is None else float(speed))
    u_hat = np.linalg.lstsq(model.B.astype(complex), Z @ theta_hat, rcond=None)[0]
    gait = Gait(omega=w, u_hat=u_hat, theta_hat=theta_hat, eta=model.eta, B=model.B,
                speed=steady_speed(model, theta_hat, w),
                speed_target=float('nan') if speed is None else float(speed),
                objective='basic', joint_names=model.actuator_names)
    return BasicGait(omega=w, thrust_ratio=ratio, gait=gait)


def min_perturbation_gait(model, theta_obs, omega, speed):
    r"""
    Lemma 5: the gait closest to an observed shape that reaches ``speed``.

    Solves :math:`\min_u \|P u - \vartheta_o\|^2` s.t. :math:`u^*Y u = 1`
    (4.12).  The stationary points are
    :math:`u(\lambda) = (P^*P + \lambda Y)^{-1}P^*\vartheta_o`; the global
    minimum has :math:`P^*P + \lambda Y \succeq 0` (S-procedure, as in
    Lemma 2), on which interval :math:`u(\lambda)^*Yu(\lambda)` decreases
    monotonically, so the multiplier is its unique root of
    :math:`u^*Yu = 1` there.
    """
    w = check_frequency(omega)
    v = check_speed(speed)
    th_o = np.asarray(theta_obs, dtype=complex).reshape(-1)
    if th_o.shape != (model.n,) or not np.all(np.isfinite(th_o)):
        raise InvalidArgumentError(f'theta_obs must be a finite ({model.n},) vector')
    P = model.transfer(w, v)
    H = 1j * w * model.skew - v * model.Qd
    Y = P.conj().T @ H @ P / (2 * model.a1 * v)
    Y = 0.5 * (Y + Y.conj().T)
    G = P.conj().T @ P
    G = 0.5 * (G + G.conj().T)
    b = P.conj().T @ th_o
    mu = linalg.eigh(Y, G, eigvals_only=True)
    if mu[-1] <= 0:
        raise InvalidArgumentError(f'no gait reaches {v:g} m/s at {w:g} rad/s')
    lam_lo = -1.0 / mu[-1]
    lam_hi = -1.0 / mu[0] if mu[0] < 0 else np.inf

    def u_of(lam):
        return linalg.solve(G + lam * Y, b, assume_a='her')

    def g(lam):
        u = u_of(lam)
        return np.real(np.vdot(u, Y @ u)) - 1.0

    span = (lam_hi - lam_lo) if np.isfinite(lam_hi) else abs(lam_lo) + 1.0
    a = lam_lo + 1e-12 * span
    bnd = lam_hi - 1e-12 * span if np.isfinite(lam_hi) else lam_lo + 1e6 * span
    ga, gb = g(a), g(bnd)
    if ga > 0 > gb:
        lam = optimize.brentq(g, a, bnd, xtol=1e-14 * span, maxiter=500)
        u = u_of(lam)
    else:
        # Hard case: theta_obs has no component on the extreme eigenvector;
        # add the null direction of G + lam_lo Y to meet the constraint.
        vals, vecs = linalg.eigh(Y, G)
        e = vecs[:, -1]
        u0 = np.linalg.lstsq(G + lam_lo * Y, b, rcond=None)[0]
        q0 = np.real(np.vdot(u0, Y @ u0))
        qe = np.real(np.vdot(e, Y @ e))
        tau = np.sqrt(max(1.0 - q0, 0.0) / qe)
        u = u0 + tau * e
    theta_hat = P @ u
    return Gait(omega=w, u_hat=u, theta_hat=theta_hat, eta=model.eta, B=model.B,
                cost=float(np.linalg.norm(theta_hat - th_o) ** 2),
                speed=steady_speed(model, theta_hat, w), speed_target=v,
                objective='min_perturbation', joint_names=model.actuator_names)


@dataclass(frozen=True, eq=False)
class NaturalModes:
    """Undamped natural modes: ``K v = omega^2 J v``, ascending frequencies (rad/s)."""

    frequencies: np.ndarray
    shapes: np.ndarray     # (n, count), J-orthonormal columns
    rigid: int             # number of zero-frequency (rigid) modes skipped


def natural_modes(model, count=10, skip_rigid=True, rtol=1e-9):
    """
    First ``count`` undamped natural modes of ``J theta'' + K theta = 0``.

    Rigid modes (zero frequency within ``rtol`` of the largest) are skipped
    unless ``skip_rigid`` is false.
    """
    count = int(count)
    if count < 1:
        raise InvalidArgumentError('count must be at least 1')
    try:
        vals, vecs = linalg.eigh(model.K, model.J)
    except linalg.LinAlgError:
        raise InvalidArgumentError('natural modes need a positive definite inertia J') from None
    scale = max(abs(vals).max(), np.finfo(float).tiny)
    rigid = np.abs(vals) <= rtol * scale
    keep = ~rigid if skip_rigid else np.ones_like(rigid)
    freqs = np.sqrt(np.clip(vals[keep], 0, None))[:count]
    return NaturalModes(frequencies=freqs, shapes=vecs[:, keep][:, :count],
                        rigid=int(rigid.sum()) if skip_rigid else 0)
