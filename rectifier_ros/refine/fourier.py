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
Periodic signals on a uniform grid: Fourier collocation, harmonic costs, complex step.

A periodic signal of period :math:`T = 2\pi/\omega` is sampled at the
``N`` (odd) phases :math:`\tau_i = 2\pi i/N`, :math:`t_i = \tau_i/\omega`.
Its trigonometric interpolant is differentiated exactly by the spectral
matrix :math:`D` (``d/d tau``), so :math:`\dot x = \omega D x` and
:math:`\ddot x = \omega^2 D^2 x`; for smooth signals the error falls
exponentially with ``N``.

The cycle-average cost of a periodic :math:`x(t) = x_0 + \sum_{k \ge 1}
\Re[\hat x_k e^{jk\omega t}]` under an objective :math:`\Pi(j\omega) =
\sum_p \omega^p M_p` is, by Lemma 6 applied harmonic by harmonic,

.. math::

    x_0^\top \Pi(0) x_0 + \tfrac12 \sum_{k \ge 1} \hat x_k^* \Pi(jk\omega) \hat x_k,

which for a single harmonic is the quadratic cost (3.1) of the bilinear
theory and for the objectives of Table 3.1 equals the time average of the
integrand (power: :math:`\dot\theta^\top B u`; torque rate:
:math:`\|\dot u\|^2`; ...) evaluated on the whole periodic motion.

Everything here uses real arithmetic on possibly complex arrays only through
analytic operations (sums, products, sin, cos, matrix products), so a
complex-step perturbation (:func:`complex_step_jacobian`) differentiates it
to rounding error.
"""

import math

import numpy as np

from ..core.errors import InvalidArgumentError
from ..core.objectives import PolynomialObjective, WeightedSum

#: Complex step: its truncation error is O(h^2) = 1e-60 relative, no cancellation.
COMPLEX_STEP = 1e-30


def phases(count):
    """Return the ``count`` (odd) collocation phases ``2 pi i / count`` (rad)."""
    count = int(count)
    if count < 3 or count % 2 == 0:
        raise InvalidArgumentError(f'the number of collocation points must be odd and >= 3, '
                                   f'got {count}')
    return 2.0 * np.pi * np.arange(count) / count


def differentiation_matrix(count):
    r"""
    Spectral derivative ``d/d tau`` on ``count`` (odd) periodic samples, (count, count).

    :math:`D_{ij} = \tfrac12 (-1)^{i-j} / \sin((i - j)\pi/N)`, zero diagonal
    (Trefethen, *Spectral Methods in MATLAB*, ch. 3, odd N): it differentiates
    every trigonometric polynomial of degree ``(N - 1)/2`` exactly.
    """
    phases(count)
    k = np.arange(count)
    diff = k[:, None] - k[None, :]
    with np.errstate(divide='ignore'):
        D = 0.5 * (-1.0) ** diff / np.sin(diff * np.pi / count)
    D[k, k] = 0.0
    return D


def harmonic_basis(count):
    """
    Return ``(cos, sin)`` matrices (K, count) with K = (count - 1)/2 harmonics.

    For samples ``x`` (count, m): ``x_hat_k = (2/N) (cos @ x - j sin @ x)[k-1]``
    so that ``x(t) = mean(x) + sum_k Re[x_hat_k e^{j k tau}]``.
    """
    tau = phases(count)
    k = np.arange(1, (count - 1) // 2 + 1)
    return np.cos(k[:, None] * tau[None, :]), np.sin(k[:, None] * tau[None, :])


def polynomial_terms(objective, model):
    r"""
    Flatten an objective into ``[(p, weight * M_p), ...]`` with :math:`\Pi = \sum \omega^p M_p`.

    Works for :class:`~rectifier_ros.core.objectives.PolynomialObjective` and
    nonnegative :class:`~rectifier_ros.core.objectives.WeightedSum` of them
    (every objective of Table 3.1 and the blend (3.2)).
    """
    if isinstance(objective, PolynomialObjective):
        return sorted(objective.coefficients(model).items(), key=lambda kv: kv[0])
    if isinstance(objective, WeightedSum):
        out = []
        for w, o in objective.terms:
            if w > 0:
                out.extend((p, w * M) for p, M in polynomial_terms(o, model))
        return out
    raise InvalidArgumentError(
        f'objective {getattr(objective, "name", objective)!r} is not polynomial in omega; '
        'its cost on a periodic motion with harmonics is not defined here')


def _mm(a, M):
    """Return ``a @ M`` for a batch ``a`` (..., k) as one 2-D product."""
    lead = a.shape[:-1]
    return (a.reshape(math.prod(lead), a.shape[-1]) @ M).reshape(lead + (M.shape[1],))


class HarmonicCost:
    r"""
    The cycle-average cost of periodic samples under :math:`\Pi(j\omega) = \sum_p \omega^p M_p`.

    ``cost(omega, x)`` with ``x`` (..., count, m) samples of :math:`[\vartheta; u]`
    returns :math:`x_0^\top \Pi(0) x_0 + \frac12\sum_k \hat x_k^*\Pi(jk\omega)\hat x_k`
    (module docstring), broadcast over leading dimensions, complex-step safe.
    """

    def __init__(self, terms, count):
        self.count = int(count)
        self.cos, self.sin = harmonic_basis(self.count)
        self.k = np.arange(1, self.cos.shape[0] + 1, dtype=float)
        self.terms = [(int(p), np.real(M), np.imag(M)) for p, M in terms]

    def transform(self, x):
        """Return ``(mean, a, b)``: ``x_hat_k = a_k + j b_k``, (..., m) and (..., K, m)."""
        scale = 2.0 / self.count
        mean = np.mean(x, axis=-2)
        xt = np.moveaxis(x, -2, -1)
        a = scale * np.moveaxis(_mm(xt, self.cos.T), -1, -2)
        b = -scale * np.moveaxis(_mm(xt, self.sin.T), -1, -2)
        return mean, a, b

    def cost(self, omega, x):
        """Cycle-average cost of the samples ``x`` (..., count, m) at frequency ``omega``."""
        mean, a, b = self.transform(x)
        total = 0.0
        for p, Mr, Mi in self.terms:
            if p == 0:
                total = total + np.sum(_mm(mean, Mr) * mean, axis=-1)
            # x^* M x = a'Mr a + b'Mr b + 2 b'Mi a for Hermitian M = Mr + j Mi.
            quad = np.sum(_mm(a, Mr) * a + _mm(b, Mr) * b + 2.0 * _mm(a, Mi.T) * b, axis=-1)
            weight = 0.5 * self.k ** p
            total = total + (omega ** p if p else 1.0) * np.sum(weight * quad, axis=-1)
        return total

    def gradient(self, omega, x):
        """Return ``d cost / d x`` (count, m) for real samples ``x`` (count, m)."""
        mean, a, b = self.transform(x)
        ga = np.zeros_like(a)
        gb = np.zeros_like(b)
        g0 = np.zeros_like(mean)
        for p, Mr, Mi in self.terms:
            if p == 0:
                g0 = g0 + 2.0 * (Mr @ mean)
            weight = (0.5 * self.k ** p * (omega ** p if p else 1.0))[:, None]
            # d/da (a'Mr a + b'Mr b + 2 b'Mi a) = 2 Mr a + 2 Mi' b; d/db = 2 Mr b + 2 Mi a.
            ga = ga + weight * 2.0 * (a @ Mr.T + b @ Mi)
            gb = gb + weight * 2.0 * (b @ Mr.T + a @ Mi.T)
        scale = 2.0 / self.count
        return (g0[None, :] / self.count + scale * (self.cos.T @ ga)
                - scale * (self.sin.T @ gb))


def complex_step_jacobian(fun, z, h=COMPLEX_STEP):
    """
    Jacobian ``d fun / d z`` (m, len(z)) of a real-analytic ``fun`` by the complex step.

    ``fun`` takes a batch ``Z`` (k, len(z)) of (complex) points and returns
    (k, m); all ``len(z)`` perturbed points are evaluated in one call.
    """
    z = np.asarray(z, dtype=float)
    Z = z[None, :] + 1j * h * np.eye(z.size)
    return np.imag(fun(Z)).T / h
