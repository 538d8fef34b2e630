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
Closed-loop regulation of a swimmer's period-averaged twist from odometry (no ROS).

**Estimate.**  Odometry samples ``(t, x, y, yaw)`` give the pose of
``base_link`` in ``odom`` (REP 103/105: yaw counter-clockwise).  Over the last
gait period :math:`[t - T, t]` (:math:`T = 2\pi/\omega`, the frequency the
CPG plays) the pose at both ends is interpolated linearly in time between
the samples around it, and

.. math::

    \bar\omega_z = \frac{\psi(t) - \psi(t-T)}{T},\qquad
    \bar v = \frac{R(-\psi_m)\,\Delta p}{T\,\mathrm{sinc}(\Delta\psi/2)},
    \quad \psi_m = \tfrac12(\psi(t) + \psi(t-T)),

with :math:`\psi` unwrapped.  For a constant body twist (a steady turn) both
are exact: the chord :math:`\Delta p` of an arc turned by :math:`\Delta\psi`
is :math:`R(\psi_m)\,vT\,\mathrm{sinc}(\Delta\psi/2)`.  For the periodic
motion of a gait the yaw average is exact (both ends at the same phase) and
the speed is the period average up to the heading's oscillation within the
period (second order).  Only the two ends enter, so irregular sample spacing
and samples lost inside the window do not bias the estimate; the ends need
samples no further apart than ``max_gap`` of a period around them (else the
window is not used).  The mean heading of the window (for the heading hold)
is the trapezoidal average of the samples' yaw; each sample carries the
frequency factor and curvature the CPG played since the previous one, and
their window averages weight each by its interval.

**Correction** (once per gait period, integral action).  Speed, through the
CPG's frequency factor :math:`f` (time scaling: the period-averaged speed of
the nonlinear leech is proportional to :math:`f` to 0.2 %,
``docs/regulation.md``):

.. math::

    \log f_{k+1} = \log\bar f_k + k_v\log(v^*/\bar v),

an integrator on the logarithmic speed error whose state is referred to
:math:`\bar f_k`, the factor the CPG actually played over the window
(back-calculation: the integrator tracks the actuator, so it cannot wind up
while the CPG's transition lags or a bound holds it).  For a plant
:math:`v = Gf`, :math:`\log f_k - \log(v^*/G) = (1-k_v)^k(\log f_0 - \log(v^*/G))`.
Yaw rate, through a curvature bias :math:`\kappa` of the joint offsets
(:math:`\Delta\phi_i = -\kappa(\ell_i + \ell_{i+1})`, the steering bias of
:mod:`~rectifier_ros.models.link_chain.turning`), whose effect is
:math:`\partial\bar\omega_z/\partial\kappa = \sigma\,\bar v` (a curved body
swimming forward yaws in proportion to its speed; :math:`\sigma` measured):

.. math::

    \kappa_{k+1} = \bar\kappa_k + k_\omega\,\frac{\omega_{\mathrm{ref}} - \bar\omega_z}
        {\sigma\bar v},\qquad
    \omega_{\mathrm{ref}} = \omega^* \text{ or, for } \omega^* = 0,\;
    -k_\psi\,\mathrm{wrap}(\bar\psi - \psi_{\mathrm{ref}})/T

(the straight heading hold: proportional on the heading error, the
integrator keeping the bias that cancels any yaw drift; :math:`\psi_{\mathrm{ref}}`
is the mean heading of the first window after the gait transition, once a
previous turn has faded out; until then the yaw rate is regulated to 0).

**Bounds.**  :math:`f \in [f_{\min}, f_{\max}]` with :math:`f_{\max}` also the
largest factor at which the CPG's joint velocity and acceleration limits
leave the amplitude unscaled (beyond it a faster rhythm would shrink the
stroke and slow the body); :math:`|\kappa|` within ``curvature_max`` and the
position limits.  A correction that would pass a bound stops at it and
:attr:`RegulatorStatus.saturated` names the bound (conditional integration:
the state stays at the bound, so it leaves it at the first update at which the
error changes sign).  Updates are skipped (the factor and bias held) while
the gait is in transition, before a window is covered, and while odometry
is missing for longer than ``odom_timeout`` (state ``odom_dropout``).
"""

from dataclasses import dataclass
import math

import numpy as np

from .errors import InvalidArgumentError

#: Speed ratios v / v* below this (including a wrong sign) count as this.
MIN_SPEED_RATIO = 0.25
#: States of the regulator.
STATES = ('off', 'no_target', 'waiting', 'regulating', 'odom_dropout')


@dataclass(frozen=True)
class RegulatorConfig:
    """
    Parameters of :class:`TwistRegulator` (module docstring).

    Gains are the fraction of the error corrected per update (one gait period).
    """

    enabled: bool = True
    speed_gain: float = 0.8
    yaw_gain: float = 0.7
    heading_gain: float = 0.3
    frequency_scale_min: float = 0.5
    frequency_scale_max: float = 2.0
    curvature_max: float = 10.0
    yaw_sensitivity: float = -1.18
    odom_timeout: float = 0.5
    max_gap: float = 0.25
    keep_on_new_target: bool = True
    transition_hold: float = 0.5

    def __post_init__(self):
        for name in ('speed_gain', 'yaw_gain'):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise InvalidArgumentError(f'{name} must be in [0, 1], got {getattr(self, name)}')
        if not 0.0 <= self.heading_gain <= 1.0:
            raise InvalidArgumentError(f'heading_gain must be in [0, 1], got {self.heading_gain}')
        if not 0.0 < self.frequency_scale_min <= 1.0 <= self.frequency_scale_max < math.inf:
            raise InvalidArgumentError(
                'frequency scale bounds must satisfy 0 < frequency_scale_min <= 1 <= '
                f'frequency_scale_max (got {self.frequency_scale_min}, '
                f'{self.frequency_scale_max})')
        if not 0.0 <= self.transition_hold <= 1.0:
            raise InvalidArgumentError(
                f'transition_hold must be in [0, 1], got {self.transition_hold}')
        for name in ('curvature_max', 'odom_timeout', 'max_gap'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidArgumentError(f'{name} must be positive and finite, got {value}')
        if not (math.isfinite(self.yaw_sensitivity) and self.yaw_sensitivity != 0):
            raise InvalidArgumentError('yaw_sensitivity must be finite and nonzero')


@dataclass(frozen=True)
class RegulatorStatus:
    """What the regulator commands and reports (the /diagnostics keys)."""

    frequency_scale: float
    curvature_bias: float
    state: str
    speed_measured: float
    yaw_rate_measured: float
    saturated: str
    odom_dropouts: int
    updates: int
    heading_error: float

    def values(self):
        """Return the diagnostics ``{key: value}`` (``regulator_state``, ...)."""
        return {'frequency_scale': self.frequency_scale, 'curvature_bias': self.curvature_bias,
                'regulator_state': self.state, 'speed_measured': self.speed_measured,
                'yaw_rate_measured': self.yaw_rate_measured,
                'regulator_saturated': self.saturated or 'no',
                'odom_dropouts': self.odom_dropouts, 'regulator_updates': self.updates,
                'heading_error': self.heading_error}


def chord_twist(start, end):
    r"""
    Mean forward speed and yaw rate between two poses ``(t, x, y, yaw)`` (module docstring).

    :math:`\bar v = (R(-\psi_m)\Delta p)_x / (\Delta t\,\mathrm{sinc}(\Delta\psi/2))`,
    :math:`\bar\omega_z = \Delta\psi/\Delta t`, ``yaw`` unwrapped; exact for a
    constant body twist.
    """
    dt = float(end[0] - start[0])
    dpsi = float(end[3] - start[3])
    psi_m = 0.5 * float(end[3] + start[3])
    dx, dy = float(end[1] - start[1]), float(end[2] - start[2])
    sinc = math.sin(dpsi / 2) / (dpsi / 2) if abs(dpsi) > 1e-9 else 1.0
    return (math.cos(psi_m) * dx + math.sin(psi_m) * dy) / (dt * sinc), dpsi / dt


def curvature_bounds(offsets, amplitudes, direction, position_limits, margin):
    r"""
    Range of :math:`\kappa` with :math:`|c_i + \kappa g_i| + r_i \le (1-m)P_i` for every joint.

    ``direction`` is :math:`g` (the joint offsets per unit curvature); returns
    ``(lo, hi)``, ``(-inf, inf)`` without position limits, and an empty range
    (``lo > hi``) when the gait alone already exceeds a limit.
    """
    c, r, g = (np.asarray(a, dtype=float) for a in (offsets, amplitudes, direction))
    room = (1.0 - float(margin)) * np.asarray(position_limits, dtype=float) - r
    lo, hi = -math.inf, math.inf
    for ci, gi, ri in zip(c, g, room):
        if not math.isfinite(ri) or gi == 0.0:
            continue
        a, b = sorted(((-ri - ci) / gi, (ri - ci) / gi))
        lo, hi = max(lo, a), min(hi, b)
    return lo, hi


class TwistRegulator:
    """
    Period-averaged twist estimate and integral correction (module docstring).

    Feed odometry with :meth:`add_sample` (with the factor and bias the CPG
    actually plays at that time), a new target with :meth:`set_target`, gait
    transitions with :meth:`hold_until`, and call :meth:`update` often (every
    sample or tick): it corrects once per gait period and returns the
    :class:`RegulatorStatus` in force.
    """

    def __init__(self, config=None):
        """Create a regulator without a target, at factor 1 and no bias."""
        self.config = config or RegulatorConfig()
        self._f, self._kappa = 1.0, 0.0
        self._target = None
        self._samples = []
        self._last_update = -math.inf
        self._hold_until = -math.inf
        self._heading_from = -math.inf
        self._heading_ref = None
        self._dropouts, self._updates = 0, 0
        self._in_dropout = False
        self._measured = (math.nan, math.nan)
        self._heading_error = math.nan
        self._saturated = ''
        self._state = 'no_target'

    # -- inputs ----------------------------------------------------------------------
    def configure(self, config):
        """Change the parameters; disabling returns factor 1 and no bias."""
        self.config = config
        if not config.enabled:
            self._f, self._kappa, self._saturated = 1.0, 0.0, ''

    def set_target(self, speed, yaw_rate, time):
        """
        Regulate to a new twist (base_link forward speed m/s, yaw rate rad/s) from ``time``.

        With ``keep_on_new_target`` the factor carries over (the model's miss
        is much the same ratio for the next gait) and the bias is kept in
        proportion to the yaw rate (kept as is after a straight target, whose
        bias only cancels a drift; 0 for a straight target after a turn);
        otherwise they reset to 1 and 0.  The heading reference is captured
        anew for a straight target.
        """
        speed, yaw_rate = float(speed), float(yaw_rate)
        if not (math.isfinite(speed) and math.isfinite(yaw_rate)):
            raise InvalidArgumentError('target speed and yaw rate must be finite')
        old = self._target
        self._target = (speed, yaw_rate)
        self._heading_ref = None
        self._last_update = float(time)
        if not self.config.keep_on_new_target:
            self._f, self._kappa = 1.0, 0.0
        elif old is not None and old[1] != 0.0:
            # The bias is the turn's share of the model's miss: in proportion to the yaw rate.
            self._kappa *= yaw_rate / old[1]
        self._saturated = ''

    def clear_target(self):
        """Regulate to nothing (a gait without a target): the trims in force are held."""
        self._target = None

    @property
    def target(self):
        """``(speed, yaw_rate)`` regulated to, or None."""
        return self._target

    def hold_until(self, time, heading_from=None):
        """
        Use no window that starts before ``time``.

        ``heading_from``: the heading reference of a straight target is taken
        from the first window that starts at or after it (the end of a gait
        transition, when a previous turn has faded out); until then the yaw
        rate is regulated to 0.
        """
        self._hold_until = max(self._hold_until, float(time))
        if heading_from is not None:
            self._heading_from = float(heading_from)

    def add_sample(self, time, x, y, yaw, frequency_factor=None, curvature=None):
        """
        Take in one odometry pose at ``time`` (s) and what the CPG plays then.

        ``frequency_factor`` and ``curvature`` default to the regulator's own
        command (a CPG that follows at once).  Samples out of time order are
        dropped; ``yaw`` is unwrapped against the previous sample.
        """
        t = float(time)
        if not all(math.isfinite(float(v)) for v in (t, x, y, yaw)):
            return False
        if self._samples and t <= self._samples[-1][0]:
            return False
        yaw = float(yaw)
        if self._samples:
            prev = self._samples[-1][3]
            yaw = prev + math.remainder(yaw - prev, 2 * math.pi)
        f = self._f if frequency_factor is None else float(frequency_factor)
        k = self._kappa if curvature is None else float(curvature)
        self._samples.append((t, float(x), float(y), yaw, f, k))
        return True

    # -- estimate ----------------------------------------------------------------------
    def _interpolate(self, arr, t, gap):
        """Sample row at time ``t`` (linear), or None when no samples lie close around it."""
        times = arr[:, 0]
        i = int(np.searchsorted(times, t))
        if i < len(times) and times[i] == t:
            return arr[i]
        if i == 0 or i == len(times) or times[i] - times[i - 1] > gap:
            return None
        w = (t - times[i - 1]) / (times[i] - times[i - 1])
        row = (1 - w) * arr[i - 1] + w * arr[i]
        row[4:] = arr[i, 4:]          # what was played since the previous sample
        return row

    def estimate(self, time, period):
        """
        Return the window's ``(speed, yaw_rate, mean_yaw, factor, curvature)``, or None.

        Over ``[time - period, time]`` (module docstring); factor and
        curvature are the time averages of what the CPG played.
        """
        if len(self._samples) < 2:
            return None
        arr = np.asarray(self._samples)
        t1, t0 = float(time), float(time) - period
        gap = self.config.max_gap * period
        a, b = self._interpolate(arr, t0, gap), self._interpolate(arr, t1, gap)
        if a is None or b is None:
            return None
        speed, yaw_rate = chord_twist(a[:4], b[:4])
        inside = arr[(arr[:, 0] > t0) & (arr[:, 0] < t1)]
        rows = np.vstack((a, inside, b))
        dt = np.diff(rows[:, 0])
        mean_yaw = float(dt @ (0.5 * (rows[1:, 3] + rows[:-1, 3]))) / period
        played = (dt @ rows[1:, 4:]) / period
        return speed, yaw_rate, mean_yaw, float(played[0]), float(played[1])

    # -- the correction --------------------------------------------------------------------
    def update(self, time, period, frequency_bounds=None, curvature_range=None, steer=True):
        """
        Correct once per ``period`` (s) and return the :class:`RegulatorStatus` in force.

        ``frequency_bounds`` ``(lo, hi)`` narrows the configured factor bounds
        (e.g. the CPG's velocity limits,
        :func:`~rectifier_ros.core.cpg_limits.frequency_factor_for_limits`),
        ``curvature_range`` ``(lo, hi)`` the curvature bound (:func:`curvature_bounds`);
        ``steer`` False leaves the curvature at 0 (no bias to steer with).
        """
        cfg, t = self.config, float(time)
        period = float(period)
        self._prune(t, period)
        if not cfg.enabled:
            self._f, self._kappa, self._state = 1.0, 0.0, 'off'
            return self.status()
        last = self._samples[-1][0] if self._samples else None
        if last is not None and t - last > cfg.odom_timeout:
            if not self._in_dropout:
                self._dropouts += 1
                self._in_dropout = True
                self._samples = self._samples[-1:]
            self._state = 'odom_dropout'
            return self.status()
        self._in_dropout = False
        if self._target is None:
            self._state = 'no_target'
            return self.status()
        start = max(self._last_update, self._hold_until)
        if t - period < start - 1e-12 or not (period > 0 and math.isfinite(period)):
            self._state = 'waiting' if self._state != 'regulating' else self._state
            return self.status()
        est = self.estimate(t, period)
        if est is None:
            self._state = 'waiting'
            return self.status()
        self._last_update = t
        self._correct(est, period, frequency_bounds, curvature_range, steer, t - period)
        self._updates += 1
        self._state = 'regulating'
        return self.status()

    def _correct(self, est, period, frequency_bounds, curvature_range, steer, start):
        cfg = self.config
        speed, yaw_rate, mean_yaw, f_played, k_played = est
        self._measured = (speed, yaw_rate)
        v_star, w_star = self._target
        saturated = []
        lo, hi = cfg.frequency_scale_min, cfg.frequency_scale_max
        if frequency_bounds is not None:
            lo, hi = max(lo, frequency_bounds[0]), min(hi, frequency_bounds[1])
            lo = min(lo, hi)
        if v_star != 0.0 and cfg.speed_gain > 0:
            ratio = max(speed / v_star, MIN_SPEED_RATIO)
            f = f_played * (1.0 / ratio) ** cfg.speed_gain
            if f > hi or f < lo:
                saturated.append(f'frequency_scale at {"max" if f > hi else "min"} '
                                 f'{hi if f > hi else lo:.4g}')
            self._f = min(max(f, lo), hi)
        else:
            self._f = min(max(self._f, lo), hi)
        w_ref = w_star
        self._heading_error = math.nan
        if w_star == 0.0:
            if self._heading_ref is None and start >= self._heading_from - 1e-12:
                self._heading_ref = mean_yaw
            if self._heading_ref is not None:
                self._heading_error = math.remainder(mean_yaw - self._heading_ref, 2 * math.pi)
                w_ref = -cfg.heading_gain * self._heading_error / period
        k_lo, k_hi = -cfg.curvature_max, cfg.curvature_max
        if curvature_range is not None:
            k_lo, k_hi = max(k_lo, curvature_range[0]), min(k_hi, curvature_range[1])
        gain = cfg.yaw_sensitivity * speed
        if not steer:
            self._kappa = 0.0
        elif cfg.yaw_gain > 0 and abs(speed) > MIN_SPEED_RATIO * abs(v_star) and gain != 0:
            kappa = k_played + cfg.yaw_gain * (w_ref - yaw_rate) / gain
            if k_lo > k_hi:
                saturated.append('curvature: no room within the position limits')
                kappa = self._kappa
            elif kappa > k_hi or kappa < k_lo:
                saturated.append(f'curvature_bias at {k_hi if kappa > k_hi else k_lo:.4g} 1/m')
                kappa = min(max(kappa, k_lo), k_hi)
            self._kappa = kappa
        self._saturated = '; '.join(saturated)

    def _prune(self, t, period):
        keep = t - 3.0 * max(period, self.config.odom_timeout)
        k = 0
        while k < len(self._samples) - 2 and self._samples[k + 1][0] < keep:
            k += 1
        if k:
            del self._samples[:k]

    # -- state -------------------------------------------------------------------------------
    @property
    def frequency_scale(self):
        """Factor on the gait's frequency commanded (1 when off)."""
        return self._f

    @property
    def curvature(self):
        """Curvature bias commanded (1/m; 0 when off)."""
        return self._kappa

    def status(self):
        """Return the :class:`RegulatorStatus` in force."""
        return RegulatorStatus(self._f, self._kappa, self._state, self._measured[0],
                               self._measured[1], self._saturated, self._dropouts,
                               self._updates, self._heading_error)
