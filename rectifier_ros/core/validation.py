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

"""Input coercion and checks shared by the core (validate, then compute)."""

import numpy as np

from .errors import InvalidArgumentError, InvalidModelError

#: Relative tolerance used for symmetry and semidefiniteness checks.
STRUCTURE_RTOL = 1e-9


def _has_complex(value):
    """Return True if a nested list/tuple holds a complex number."""
    if isinstance(value, (complex, np.complexfloating)):
        return True
    if isinstance(value, np.ndarray):
        return np.iscomplexobj(value)
    if isinstance(value, (list, tuple)):
        return any(_has_complex(v) for v in value)
    return False


def as_real_array(value, name, shape=None, error=InvalidModelError):
    """
    Return ``value`` as a finite float array, checking its shape.

    ``shape`` may contain ``None`` for a free dimension.
    """
    if _has_complex(value):
        raise error(f'{name} must be a real numeric array (complex values given)')
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise error(f'{name} must be a real numeric array ({exc})') from None
    if shape is not None:
        if arr.ndim != len(shape) or any(
                s is not None and s != a for s, a in zip(shape, arr.shape)):
            want = '(' + ', '.join('*' if s is None else str(s) for s in shape) + ')'
            raise error(f'{name} has shape {arr.shape}; expected {want}')
    if not np.all(np.isfinite(arr)):
        raise error(f'{name} must be finite (found NaN or Inf)')
    return arr


def as_positive_scalar(value, name, error=InvalidModelError, allow_zero=False):
    """Return ``value`` as a finite float that is > 0 (or >= 0)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise error(f'{name} must be a real number, got {value!r}') from None
    if not np.isfinite(x):
        raise error(f'{name} must be finite, got {x}')
    if x < 0 or (x == 0 and not allow_zero):
        bound = '>= 0' if allow_zero else '> 0'
        raise error(f'{name} must be {bound}, got {x}')
    return x


def check_symmetric(arr, name, error=InvalidModelError):
    """Raise unless ``arr`` (..., n, n) is symmetric to relative 1e-9."""
    scale = max(np.max(np.abs(arr), initial=0.0), np.finfo(float).tiny)
    asym = np.max(np.abs(arr - np.swapaxes(arr, -1, -2)), initial=0.0)
    if asym > STRUCTURE_RTOL * scale:
        raise error(f'{name} must be symmetric (max |M - M^T| = {asym:.3g}, '
                    f'max |M| = {scale:.3g})')
    return 0.5 * (arr + np.swapaxes(arr, -1, -2))


def check_psd(arr, name, error=InvalidModelError):
    """Raise unless the symmetric matrix ``arr`` is positive semidefinite."""
    if arr.size == 0:
        return arr
    eig = np.linalg.eigvalsh(arr)
    scale = max(np.max(np.abs(eig)), np.finfo(float).tiny)
    if eig[0] < -1e-8 * scale:
        raise error(f'{name} must be positive semidefinite (smallest eigenvalue '
                    f'{eig[0]:.3g}, largest {eig[-1]:.3g})')
    return arr


def check_speed(speed):
    """Return the signed target speed as a float; zero is rejected."""
    try:
        v = float(speed)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f'speed must be a real number, got {speed!r}') from None
    if not np.isfinite(v):
        raise InvalidArgumentError(f'speed must be finite, got {v}')
    if v == 0.0:
        raise InvalidArgumentError(
            'speed must be nonzero: the optimal gait at zero average speed is no motion')
    return v


def check_frequency_range(frequency_range):
    """Return ``(lo, hi)`` with 0 < lo < hi < inf."""
    try:
        lo, hi = (float(x) for x in frequency_range)
    except (TypeError, ValueError):
        raise InvalidArgumentError(
            f'frequency range must be a pair (lo, hi), got {frequency_range!r}') from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise InvalidArgumentError(f'frequency range must be finite, got ({lo}, {hi})')
    if lo <= 0:
        raise InvalidArgumentError(f'frequency range must be positive, got lower end {lo}')
    if hi <= lo:
        raise InvalidArgumentError(
            f'frequency range is empty or reversed: ({lo}, {hi}); expected lo < hi')
    return lo, hi


def positive_finite(value, name):
    """Return ``value`` as a positive finite float, or raise InvalidArgumentError naming it."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f'{name} must be a real number, got {value!r}') from None
    if not np.isfinite(x) or x <= 0:
        raise InvalidArgumentError(f'{name} must be positive and finite, got {x}')
    return x


def check_frequency(omega):
    """Return a single positive, finite frequency in rad/s."""
    return positive_finite(omega, 'frequency')
