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
Exact single-harmonic fit of one uniformly sampled period.

A gait (Theorem 1) is one harmonic per channel,
:math:`x(t) = x_0 + \Re[\hat x e^{j\omega t}]`.  Sampled at
:math:`t_k = t_0 + kT/N`, :math:`k = 0..N-1`, with :math:`N \ge 3`, the
discrete Fourier coefficients give it back exactly:

.. math::

    x_0 = \frac1N\sum_k x_k, \qquad
    \hat x = \frac2N\sum_k x_k e^{-j2\pi k/N}\, e^{-j\omega t_0},

because :math:`\sum_k e^{-j4\pi k/N} = 0` for :math:`N \ge 3` (for
:math:`N = 2` the conjugate term aliases onto the first harmonic).

Both sampling conventions are accepted: ``N`` points on ``[0, T)`` (the
convention of :meth:`Gait.one_period`), or ``N`` points on ``[0, T]`` whose
last point repeats the first.  The fit tries the first and falls back to the
second; a trajectory that neither reproduces to the tolerance is not a
single harmonic.

Tolerances (documented contract with the oscillator):

* time grid: every step within ``TIME_RTOL * dt + TIME_ATOL`` of the mean
  step ``dt``; ``TIME_ATOL`` = 2 ns covers the 1 ns quantization of
  ``builtin_interfaces/Duration``;
* samples: the RMS residual of every channel at most
  ``atol + rtol * peak`` with ``peak = max |samples - mean|`` over the
  field (its largest oscillation; the offset does not loosen the test).
  The defaults (``rtol`` 1e-6, ``atol`` 1e-9) sit far above double
  round-off of an exactly evaluated harmonic (~1e-15 of the largest value,
  plus ``omega * 1 ns`` of time quantization) and far below any real
  distortion: a second harmonic of relative size 1e-5 is rejected.  An
  oscillation below ``atol`` is indistinguishable from none.
"""

from dataclasses import dataclass

import numpy as np

from .errors import InvalidArgumentError

#: Relative tolerance on the uniformity of the time grid.
TIME_RTOL = 1e-6
#: Absolute tolerance on the time grid (s): Duration has 1 ns resolution.
TIME_ATOL = 2e-9
#: Default relative residual tolerance (of the peak |sample| of the field).
DEFAULT_RTOL = 1e-6
#: Default absolute residual tolerance (field units).
DEFAULT_ATOL = 1e-9


@dataclass(frozen=True, eq=False)
class HarmonicFit:
    """
    Result of :func:`fit_harmonic`.

    Attributes
    ----------
    omega : float
        Frequency ``2 pi / T`` (rad/s).
    offset : ndarray (m,)
        Mean value ``x_0`` per channel.
    phasor : complex ndarray (m,)
        First-harmonic phasor ``x_hat`` referred to ``t = 0``.
    residual : float
        Largest per-channel RMS of ``samples - fit`` over all samples.
    tolerance : float
        ``atol + rtol * max|samples - mean|``; the fit is a single harmonic when
        ``residual <= tolerance``.
    endpoint : bool
        True when the last sample was taken at ``t_0 + T`` (a repeat).

    """

    omega: float
    offset: np.ndarray
    phasor: np.ndarray
    residual: float
    tolerance: float
    endpoint: bool

    @property
    def period(self):
        """Period ``2 pi / omega`` (s)."""
        return 2.0 * np.pi / self.omega

    @property
    def is_single_harmonic(self):
        """Whether the samples are one harmonic to the tolerance."""
        return bool(self.residual <= self.tolerance)

    def evaluate(self, t):
        """Return ``x_0 + Re[x_hat exp(j omega t)]`` at times ``t`` (k,) -> (k, m)."""
        t = np.asarray(t, dtype=float)
        return self.offset + (self.phasor * np.exp(1j * self.omega * t)[..., None]).real


@dataclass(frozen=True, eq=False)
class TrajectoryFit:
    """
    Result of :func:`fit_trajectory`: a gait recovered from its samples.

    ``phi(t) = offset + Re[phi_hat e^{j omega t}]`` and
    ``u(t) = u_offset + Re[u_hat e^{j omega t}]`` (``u_hat`` and
    ``u_offset`` are None without efforts).  ``residuals`` maps each field
    to its residual, ``endpoint`` tells the sampling convention found.
    """

    omega: float
    offset: np.ndarray
    phi_hat: np.ndarray
    u_offset: np.ndarray
    u_hat: np.ndarray
    residuals: dict
    endpoint: bool

    @property
    def period(self):
        """Period ``2 pi / omega`` (s)."""
        return 2.0 * np.pi / self.omega


def _as_times(t):
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(f'times must be real numbers ({exc})') from None
    if t.ndim != 1:
        raise InvalidArgumentError(f'times must be 1-D, got shape {t.shape}')
    if t.size < 3:
        raise InvalidArgumentError(
            f'need at least 3 samples per period for an exact fit, got {t.size}')
    if not np.all(np.isfinite(t)):
        raise InvalidArgumentError('times must be finite (found NaN or Inf)')
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = int(bad[0])
        raise InvalidArgumentError(
            f'times must be strictly increasing: t[{k + 1}] = {t[k + 1]!r} '
            f'<= t[{k}] = {t[k]!r}')
    dt = (t[-1] - t[0]) / (t.size - 1)
    dev = np.abs(steps - dt)
    k = int(np.argmax(dev))
    if dev[k] > TIME_RTOL * dt + TIME_ATOL:
        raise InvalidArgumentError(
            f'times must be uniformly spaced: step {k} is {steps[k]!r} s, '
            f'mean step {dt!r} s')
    return t, dt


def _as_samples(samples, count, name):
    try:
        x = np.asarray(samples, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(f'{name} must be real numbers ({exc})') from None
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[1] == 0:
        raise InvalidArgumentError(
            f'{name} must have shape (samples, channels), got {np.shape(samples)}')
    if x.shape[0] != count:
        raise InvalidArgumentError(f'{name} has {x.shape[0]} samples for {count} times')
    if not np.all(np.isfinite(x)):
        raise InvalidArgumentError(f'{name} must be finite (found NaN or Inf)')
    return x


def _dft1(t, x, count, dt):
    """Offset and phasor from the first ``count`` samples (one period) of ``x``."""
    xs = x[:count]
    omega = 2.0 * np.pi / (count * dt)
    w = np.exp(-2j * np.pi * np.arange(count) / count)
    offset = xs.mean(axis=0)
    phasor = (2.0 / count) * (w @ xs) * np.exp(-1j * omega * t[0])
    return omega, offset, phasor


def _residual(t, x, omega, offset, phasor):
    fit = offset + (phasor * np.exp(1j * omega * t)[:, None]).real
    return np.sqrt(np.mean((x - fit) ** 2, axis=0))


def _hypotheses(t):
    """List samples per period: N points on [0, T), then N points on [0, T]."""
    return [(t.size, False)] + ([(t.size - 1, True)] if t.size >= 4 else [])


def _tolerance(x, rtol, atol):
    """Residual tolerance of a field: ``atol + rtol * max|x - mean(x)|``."""
    return atol + rtol * float(np.max(np.abs(x - x.mean(axis=0))))


def fit_harmonic(t, samples, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL, name='samples'):
    """
    Fit ``x_0 + Re[x_hat e^{j omega t}]`` to one uniformly sampled period.

    Parameters
    ----------
    t : (N,) array_like
        Strictly increasing, uniformly spaced sample times (s), N >= 3.
    samples : (N,) or (N, m) array_like
        Finite samples, one column per channel.
    rtol, atol : float
        Residual tolerance ``atol + rtol * max|samples - mean|`` (module doc).
    name : str
        Field name used in error messages.

    Returns
    -------
    HarmonicFit
        With 1-D ``offset`` and ``phasor`` of length m (1 for 1-D input).
        Check ``is_single_harmonic``; :func:`fit_trajectory` raises instead.

    Raises
    ------
    InvalidArgumentError
        Non-finite, mismatched, too few, non-increasing or non-uniform input.

    """
    t, dt = _as_times(t)
    x = _as_samples(samples, t.size, name)
    tol = _tolerance(x, rtol, atol)
    best = None
    for count, endpoint in _hypotheses(t):
        omega, offset, phasor = _dft1(t, x, count, dt)
        res = float(np.max(_residual(t, x, omega, offset, phasor)))
        fit = HarmonicFit(omega, offset, phasor, res, tol, endpoint)
        if res <= tol:
            return fit
        if best is None or res < best.residual:
            best = fit
    return best


def _check_derivative(name, t, data, omega, phi_hat, order, rtol, atol):
    """Residual of a velocity (order 1) or acceleration (order 2) field."""
    x = _as_samples(data, t.size, name)
    if x.shape[1] != phi_hat.size:
        raise InvalidArgumentError(
            f'{name} has {x.shape[1]} columns; positions have {phi_hat.size}')
    d_hat = (1j * omega) ** order * phi_hat
    res = _residual(t, x, omega, np.zeros(phi_hat.size), d_hat)
    tol = atol + rtol * max(float(np.max(np.abs(x))), float(np.max(np.abs(d_hat))))
    k = int(np.argmax(res))
    if res[k] > tol:
        raise InvalidArgumentError(
            f'{name} disagree with the derivative of the positions: residual '
            f'{res[k]:.3g} > tolerance {tol:.3g} (column {k})')
    return float(res[k])


def fit_trajectory(t, positions, velocities=None, accelerations=None, efforts=None,
                   rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL):
    """
    Recover a single-harmonic gait from one sampled period.

    Positions (and efforts, when given) are fitted by :func:`fit_harmonic`
    with one sampling convention common to both; velocities and
    accelerations, when given, must equal ``Re[(j omega)^k phi_hat
    e^{j omega t}]`` to the same tolerance rule.

    Returns
    -------
    TrajectoryFit

    Raises
    ------
    InvalidArgumentError
        Naming the field: bad shapes or times (see :func:`fit_harmonic`), a
        field that is not a single harmonic, or derivatives that disagree.

    """
    t, dt = _as_times(t)
    pos = _as_samples(positions, t.size, 'positions')
    eff = None if efforts is None else _as_samples(efforts, t.size, 'efforts')
    if eff is not None and eff.shape[1] != pos.shape[1]:
        raise InvalidArgumentError(
            f'efforts has {eff.shape[1]} columns; positions have {pos.shape[1]}')
    fields = [('positions', pos)] + ([('efforts', eff)] if eff is not None else [])
    tols = {nm: _tolerance(x, rtol, atol) for nm, x in fields}
    failure = None
    for count, endpoint in _hypotheses(t):
        fits, residuals = {}, {}
        for nm, x in fields:
            omega, offset, phasor = _dft1(t, x, count, dt)
            res = _residual(t, x, omega, offset, phasor)
            fits[nm] = (offset, phasor)
            residuals[nm] = float(np.max(res))
            if residuals[nm] > tols[nm]:
                k = int(np.argmax(res))
                msg = (f'{nm} are not a single harmonic of the sampled period: residual '
                       f'{res[k]:.3g} > tolerance {tols[nm]:.3g} (column {k})')
                if failure is None or residuals[nm] / tols[nm] < failure[0]:
                    failure = (residuals[nm] / tols[nm], msg)
                break
        else:
            offset, phi_hat = fits['positions']
            if velocities is not None:
                residuals['velocities'] = _check_derivative(
                    'velocities', t, velocities, omega, phi_hat, 1, rtol, atol)
            if accelerations is not None:
                residuals['accelerations'] = _check_derivative(
                    'accelerations', t, accelerations, omega, phi_hat, 2, rtol, atol)
            u_offset, u_hat = fits.get('efforts', (None, None))
            return TrajectoryFit(omega, offset, phi_hat, u_offset, u_hat, residuals, endpoint)
    raise InvalidArgumentError(failure[1])
