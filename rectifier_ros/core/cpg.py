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
A central pattern generator that plays sinusoidal gaits with smooth transitions.

The target is a gait (:class:`~rectifier_ros.core.cpg_target.GaitTarget`:
Theorem 1 per actuator,
:math:`\phi_i(t) = \phi_{0,i} + \Re[\hat\phi_i e^{j\omega t}]`, and the
input :math:`u_i(t) = \Re[\hat u_i e^{j\omega t}]`).  The CPG has

* a rhythm phase :math:`\theta`, :math:`\dot\theta = \omega + f`
  (:math:`f` the optional sensory phase correction);
* per actuator a phase :math:`\psi_i = \theta + \delta_i - e_i`, where
  :math:`\delta_i` holds the planned phase :math:`\arg\hat\phi_i` (up to
  a common rotation) and the phase error :math:`e_i` decays;
* per actuator an amplitude :math:`r_i` and an offset :math:`c_i`; the
  input phasor :math:`U_i` in the frame of :math:`\theta` and its offset.

Every one of :math:`\omega, r_i, c_i, e_i, U_i` obeys the same critically
damped second-order law toward its target (:mod:`~rectifier_ros.core.cpg_law`),
integrated in closed form, so that a target step moves position and velocity
continuously with a bounded acceleration (:math:`\ddot x` jumps by
:math:`\lambda^2\Delta x^*`).  The phase loop couples each actuator to the
shared rhythm: its linearized error obeys the law exactly (not only near
lock), so it settles in a guaranteed time, and the planned phase differences
:math:`\psi_i - \psi_j \to \delta_i - \delta_j` hold afterwards.  (A
Kuramoto ring coupling would also lock but can linger near splay states for
an unbounded time.)  :math:`\lambda` is chosen so that a step from rest is
within ``settle_tolerance`` (default 1e-3, i.e. 0.1 % of the step) at
``transition_time``.

The output is
:math:`\phi_i = c_i + r_i\cos\psi_i`, with

.. math::

    \dot\phi_i = \dot c_i + \dot r_i\cos\psi_i - r_i\dot\psi_i\sin\psi_i,\\
    \ddot\phi_i = \ddot c_i + \ddot r_i\cos\psi_i - 2\dot r_i\dot\psi_i\sin\psi_i
        - r_i\ddot\psi_i\sin\psi_i - r_i\dot\psi_i^2\cos\psi_i,

and the effort :math:`u_i = u_{0,i} + \Re[U_i e^{j\theta}]`.  Joint limits
scale the amplitude and a last-resort limiter enforces them sample by sample
(:mod:`~rectifier_ros.core.cpg_limits`).

A change (gait, scales, limits, start, stop) applies at once, or at a later
time ``at`` of the CPG's clock: it then waits in a schedule, :meth:`CPG.step`
and :meth:`CPG.advance` apply it when they pass ``at``, and
:meth:`CPG.preview` plays it on a copy, so a preview is the output the CPG
will have (the motion promised to a trajectory controller does not change
after it is sent).
"""

import copy
import math

import numpy as np

from .cpg_law import damped_integral, damped_step, positive, SETTLE_TOLERANCE, settling_rate
from .cpg_limits import amplitude_scale_for_limits, JointLimits, LIMIT_MARGIN, SafetyLimiter
from .cpg_target import GaitTarget, TWO_PI, vector, wrap_angle
from .errors import InvalidArgumentError

__all__ = ('CPG', 'CPGSample', 'GaitTarget', 'JointLimits', 'LIMIT_MARGIN', 'SETTLE_TOLERANCE',
           'SafetyLimiter', 'amplitude_scale_for_limits', 'settling_rate', 'wrap_angle')


class CPGSample:
    """Output of the CPG at ``time`` (arrays (l,), or (k, l) for windows)."""

    __slots__ = ('time', 'position', 'velocity', 'acceleration', 'effort')

    def __init__(self, time, position, velocity, acceleration, effort):
        """Hold one sample (or a window) of the output."""
        self.time = time
        self.position = position
        self.velocity = velocity
        self.acceleration = acceleration
        self.effort = effort


class CPG:
    """
    Coupled phase/amplitude oscillators converging smoothly to a target gait.

    See the module docstring for the dynamics.  Typical use::

        cpg = CPG(n_joints, transition_time=2.0)
        cpg.set_gait(GaitTarget.from_gait(gait))
        cpg.start()
        out = cpg.step(0.01)  # position, velocity, acceleration, effort

    Every change (:meth:`set_gait`, :meth:`set_scales`, :meth:`set_limits`,
    :meth:`start`, :meth:`stop`) is checked when it is made and applies at
    once, or with ``at`` at that time of the CPG clock :attr:`time` (queued
    until :meth:`step` or :meth:`advance` reaches it, included in
    :meth:`preview`; a time not after :attr:`time`, or any change before the
    first gait, applies at once).

    Parameters
    ----------
    n_joints : int
        Number of actuators ``l``.
    transition_time : float
        Time (s) within which a target change settles to
        ``settle_tolerance`` of the step (from rest).
    limits : JointLimits, optional
        Per-joint limits (default none).
    limit_margin : float
        Fraction of each limit kept free for transitions, in [0, 0.9].
    feedback_gain : float
        Sensory phase-correction gain (rad/s), 0 (off) to ``lambda``.
    settle_tolerance : float
        Relative settling tolerance at ``transition_time``.

    """

    def __init__(self, n_joints, transition_time=2.0, limits=None, limit_margin=LIMIT_MARGIN,
                 feedback_gain=0.0, settle_tolerance=SETTLE_TOLERANCE):
        """Create an idle CPG (no gait yet)."""
        n = int(n_joints)
        if n < 1:
            raise InvalidArgumentError(f'n_joints must be >= 1, got {n_joints!r}')
        self.n_joints = n
        self._tol = float(settle_tolerance)
        self._T = positive(transition_time, 'transition_time')
        self._lam = settling_rate(self._T, self._tol)
        self._limits = JointLimits.none(n)
        self._margin = LIMIT_MARGIN
        self._fb_gain = 0.0
        self.set_limits(limits if limits is not None else JointLimits.none(n), limit_margin)
        self.set_feedback_gain(feedback_gain)
        size = 1 + 6 * n
        self._z, self._zd, self._zt = np.zeros(size), np.zeros(size), np.zeros(size)
        self._sl = {name: slice(1 + k * n, 1 + (k + 1) * n)
                    for k, name in enumerate(('r', 'c', 'e', 'ur', 'ui', 'u0'))}
        self._theta = 0.0
        self._fb = 0.0
        self._delta = np.zeros(n)
        self._rho = 0.0
        self._target = None
        self._running = False
        self._amp_scale = 1.0
        self._freq_scale = 1.0
        self._trim_freq = 1.0
        self._bias = np.zeros(n)
        self._scale = 1.0
        self._binding = ''
        self._last_change = -math.inf
        self.time = 0.0
        self._limiter = SafetyLimiter(n)
        self._last = None
        self._pending = []

    # -- configuration -------------------------------------------------------
    @property
    def transition_time(self):
        """Settling time (s) of a target change."""
        return self._T

    @property
    def rate(self):
        r"""Decay rate :math:`\lambda = a/2` (1/s) of every transition."""
        return self._lam

    def set_transition_time(self, transition_time):
        """Change the settling time; the state stays continuous."""
        T = positive(transition_time, 'transition_time')
        lam = settling_rate(T, self._tol)
        if self._fb_gain > lam:
            raise InvalidArgumentError(
                f'feedback_gain {self._fb_gain} exceeds the transition rate {lam:.3g} 1/s '
                f'of transition_time {T}: lower the gain or shorten the transition')
        self._T, self._lam = T, lam

    def set_feedback_gain(self, gain):
        """
        Set the sensory phase-correction gain (rad/s); 0 disables feedback.

        The gain must not exceed ``rate``: the phase loop through the
        second-order follower keeps a phase margin above 60 degrees then.
        """
        try:
            k = float(gain)
        except (TypeError, ValueError):
            raise InvalidArgumentError(f'feedback_gain must be a number, got {gain!r}') from None
        if not math.isfinite(k) or k < 0:
            raise InvalidArgumentError(f'feedback_gain must be >= 0, got {k}')
        if k > self._lam:
            raise InvalidArgumentError(
                f'feedback_gain {k} exceeds the transition rate {self._lam:.3g} 1/s '
                f'(transition_time {self._T}); the entrainment loop would be poorly damped')
        self._fb_gain = k
        if k == 0.0:
            self.clear_feedback()

    def set_limits(self, limits, margin=None, at=None):
        """Set the joint limits (and optionally the margin); targets are rescaled."""
        if not isinstance(limits, JointLimits) or limits.n_joints != self.n_joints:
            raise InvalidArgumentError(f'limits must be JointLimits for {self.n_joints} joints')
        if margin is not None:
            m = float(margin)
            if not 0.0 <= m <= 0.9:
                raise InvalidArgumentError(f'limit_margin must be in [0, 0.9], got {margin!r}')
            margin = m
        if self._defer(at, 'set_limits', limits, margin):
            return
        if margin is not None:
            self._margin = margin
        self._limits = limits
        if getattr(self, '_target', None) is not None:
            self._update_targets()

    @property
    def limits(self):
        """Joint limits in force (:class:`JointLimits`)."""
        return self._limits

    def set_scales(self, amplitude_scale=None, frequency_scale=None, at=None):
        """Scale the target amplitude and/or frequency (smooth transition)."""
        if amplitude_scale is not None:
            amplitude_scale = float(amplitude_scale)
            if not math.isfinite(amplitude_scale) or amplitude_scale < 0:
                raise InvalidArgumentError(
                    f'amplitude_scale must be >= 0, got {amplitude_scale}')
        if frequency_scale is not None:
            frequency_scale = positive(frequency_scale, 'frequency_scale')
        if self._defer(at, 'set_scales', amplitude_scale, frequency_scale):
            return
        if amplitude_scale is not None:
            self._amp_scale = amplitude_scale
        if frequency_scale is not None:
            self._freq_scale = frequency_scale
        if self._target is not None:
            self._update_targets()

    def set_regulation(self, frequency_factor=None, offset_bias=None, at=None):
        """
        Trim the motion for a closed loop (smooth transition, :meth:`settled` kept).

        ``frequency_factor`` (> 0) multiplies the target frequency on top of
        ``frequency_scale``; ``offset_bias`` (l,) is added to the target
        offsets while the CPG runs (a stopped CPG fades to the nominal
        posture).  Both follow the CPG law like any target; being continual
        corrections they do not restart :attr:`settled`.
        """
        if frequency_factor is not None:
            frequency_factor = positive(frequency_factor, 'frequency_factor')
        if offset_bias is not None:
            offset_bias = vector(offset_bias, self.n_joints, 'offset_bias')
        if self._defer(at, 'set_regulation', frequency_factor, offset_bias):
            return
        if frequency_factor is not None:
            self._trim_freq = frequency_factor
        if offset_bias is not None:
            self._bias = offset_bias
        if self._target is not None:
            self._update_targets(restart=False)

    @property
    def amplitude_scale(self):
        """Amplitude scale in force (:meth:`set_scales`)."""
        return self._amp_scale

    @property
    def limit_margin(self):
        """Fraction of each limit kept free for transitions."""
        return self._margin

    @property
    def regulation(self):
        """Trims in force: ``(frequency_factor, offset_bias)`` (see :meth:`set_regulation`)."""
        return self._trim_freq, self._bias.copy()

    # -- gait, start and stop --------------------------------------------------
    @property
    def target(self):
        """Gait being converged to (:class:`GaitTarget`; None before the first)."""
        return self._target

    @property
    def initialized(self):
        """Whether a gait has been set."""
        return self._target is not None

    @property
    def running(self):
        """Whether the CPG oscillates (or fades in) rather than rests."""
        return self._running

    def set_gait(self, target, initial_position=None, at=None):
        """
        Converge to a new gait; the first one initializes the state at rest.

        On the first call the output starts at ``initial_position`` (default
        the gait's nominal posture) with zero amplitude.  Later calls keep
        every phase, amplitude and offset continuous and re-express the
        phase targets: the planned phases are rotated as a whole by the
        angle that best matches the current phases (amplitude weighted), so
        only the phase *differences* of the new gait are imposed.
        """
        if not isinstance(target, GaitTarget):
            raise InvalidArgumentError('target must be a GaitTarget')
        if target.n_joints != self.n_joints:
            raise InvalidArgumentError(
                f'gait has {target.n_joints} actuators; this CPG drives {self.n_joints}')
        if self._defer(at, 'set_gait', target, initial_position):
            return
        base = np.angle(target.phi_hat)
        if self._target is None:
            start = vector(initial_position, self.n_joints, 'initial_position',
                           default=np.nan)
            if np.isnan(start).all():
                start = target.offset
            self._z[:] = 0.0
            self._zd[:] = 0.0
            self._z[0] = target.omega * self._freq_scale * self._trim_freq
            self._z[self._sl['c']] = start
            self._z[self._sl['u0']] = target.u_offset
            self._theta, self._rho, self._delta = 0.0, 0.0, base
        else:
            e = self._z[self._sl['e']]
            psi_rel = self._delta - e
            w = np.abs(self._target.phi_hat) * target.amplitudes
            if not w.any():
                w = target.amplitudes
            rot = np.sum(w * np.exp(1j * (psi_rel - base)))
            self._rho = float(np.angle(rot)) if abs(rot) > 0 else 0.0
            delta = base + self._rho
            self._z[self._sl['e']] = wrap_angle(delta - psi_rel)
            self._delta = delta
        self._target = target
        self._update_targets()

    def start(self, at=None):
        """Fade the gait in (from wherever the output is) within transition_time."""
        if self._target is None:
            raise InvalidArgumentError('cannot start: no gait has been set')
        if self._defer(at, 'start'):
            return
        if not self._running:
            self._running = True
            self._update_targets()

    def stop(self, at=None):
        """Fade the amplitude to zero and the offset to the nominal posture."""
        if self._defer(at, 'stop'):
            return
        if self._running:
            self._running = False
            if self._target is not None:
                self._update_targets()

    def _defer(self, at, method, *args):
        """
        Queue ``method(*args)`` for CPG time ``at``; False when it applies now.

        A change applies now when ``at`` is None or not after :attr:`time`,
        and before the first gait (nothing moves yet).  Queued changes apply
        in time order, ties in the order they were made, when :meth:`step`
        or :meth:`advance` reaches ``at``; :meth:`preview` includes them.
        """
        if at is None:
            return False
        at = float(at)
        if not math.isfinite(at):
            raise InvalidArgumentError(f'at must be a finite time, got {at}')
        if at <= self.time or self._target is None:
            return False
        k = len(self._pending)
        while k > 0 and self._pending[k - 1][0] > at:
            k -= 1
        self._pending.insert(k, (at, method, args))
        return True

    @property
    def pending_changes(self):
        """Time (s, CPG clock) of each queued change, in the order they apply."""
        return tuple(at for at, _, _ in self._pending)

    def _move(self, dt):
        """Advance the state by ``dt`` >= 0 (no output, no limiter)."""
        z, zd, _, theta = self._propagate(max(dt, 0.0))
        self._z, self._zd = z, zd
        self._theta = theta % TWO_PI
        self.time += dt

    def _apply_due(self, at):
        """Move the state to ``at`` and apply every change queued for it."""
        self._move(at - self.time)
        self.time = at
        while self._pending and self._pending[0][0] <= at:
            _, method, args = self._pending.pop(0)
            getattr(self, method)(*args)

    def _update_targets(self, restart=True):
        tg = self._target
        omega = tg.omega * self._freq_scale * self._trim_freq
        amp = tg.amplitudes * self._amp_scale
        offset = tg.offset + self._bias if self._running else tg.offset
        s, offsets, binding = amplitude_scale_for_limits(amp, offset, omega,
                                                         self._limits, self._margin)
        self._scale, self._binding = s, binding
        gain = s * self._amp_scale if self._running else 0.0
        zt, sl = self._zt, self._sl
        zt[0] = omega
        zt[sl['r']] = (s * amp) if self._running else 0.0
        zt[sl['c']] = offsets
        zt[sl['e']] = 0.0
        u = gain * tg.u_hat * np.exp(1j * self._rho)
        zt[sl['ur']] = u.real
        zt[sl['ui']] = u.imag
        zt[sl['u0']] = tg.u_offset
        if restart:
            self._last_change = self.time

    # -- feedback ----------------------------------------------------------------
    def set_feedback(self, measured_position, mask=None):
        r"""
        Update the phase correction from measured joint positions.

        With :math:`y_i` the measurement and weights :math:`r_i`,

        .. math::

            f = k\,\mathrm{clip}\Bigl(\frac{2\sum_i r_i (y_i - c_i)(-\sin\psi_i)}
                {\sum_i r_i^2}, -1, 1\Bigr),

        which averages to :math:`k\sin\varepsilon` when the body moves as
        :math:`c_i + r_i\cos(\psi_i + \varepsilon)`: the rhythm advances
        toward the measured phase (Adler's equation
        :math:`\dot\varepsilon = \Delta\omega - k\sin\varepsilon`, which
        locks stably for :math:`|\Delta\omega| < k`).  ``mask`` selects the
        joints measured.  The rhythm speed jumps, the actuator phase
        velocities stay continuous.
        """
        if self._fb_gain == 0.0 or self._target is None:
            return 0.0
        y = np.asarray(measured_position, dtype=float)
        valid = np.isfinite(y) if mask is None else (np.asarray(mask, bool) & np.isfinite(y))
        r = self._z[self._sl['r']]
        w = np.where(valid, r, 0.0)
        den = float(np.sum(w * w))
        if den <= 1e-24:
            fb = 0.0
        else:
            psi = self._theta + self._delta - self._z[self._sl['e']]
            dev = np.where(valid, y - self._z[self._sl['c']], 0.0)
            fb = self._fb_gain * float(np.clip(2 * np.sum(w * dev * -np.sin(psi)) / den, -1, 1))
        self._zd[self._sl['e']] += fb - self._fb
        self._fb = fb
        return fb

    def clear_feedback(self):
        """Drop the phase correction (e.g. when measurements go stale)."""
        if getattr(self, '_fb', 0.0) != 0.0:
            self._zd[self._sl['e']] -= self._fb
            self._fb = 0.0

    @property
    def feedback(self):
        """Phase correction f in force (rad/s)."""
        return self._fb

    # -- integration ---------------------------------------------------------------
    def _propagate(self, dt):
        """
        Closed-form state after ``dt`` (scalar, or (k, 1) array for a window).

        Every entry of ``z`` follows its target by the law of
        :func:`~rectifier_ros.core.cpg_law.damped_step`; the rhythm phase is
        its integral, ``theta + omega* dt + int (omega - omega*) + f dt``.
        """
        lam = self._lam
        zt = self._zt
        y = self._z - zt
        w, zd_new, zdd_new = damped_step(y, self._zd, lam, dt)
        theta = (self._theta + float(zt[0]) * dt
                 + damped_integral(float(y[0]), float(self._zd[0]), lam, dt) + self._fb * dt)
        return zt + w, zd_new, zdd_new, theta

    def _raw(self, z, zd, zdd, theta):
        """Unlimited output of a state (broadcasts over a leading time axis)."""
        sl = self._sl
        sr, sc, se = sl['r'], sl['c'], sl['e']
        r, rd, rdd = z[..., sr], zd[..., sr], zdd[..., sr]
        c, cd, cdd = z[..., sc], zd[..., sc], zdd[..., sc]
        e, ed, edd = z[..., se], zd[..., se], zdd[..., se]
        psi = (theta + self._delta) - e
        psid = (z[..., 0:1] + self._fb) - ed
        psidd = zd[..., 0:1] - edd
        cs, sn = np.cos(psi), np.sin(psi)
        r_cs, r_sn = r * cs, r * sn
        pos = c + r_cs
        vel = cd + rd * cs - psid * r_sn
        acc = cdd + rdd * cs - (2.0 * rd * psid) * sn - psidd * r_sn - (psid * psid) * r_cs
        if np.ndim(theta) == 0:
            ct, st = math.cos(theta), math.sin(theta)
        else:
            ct, st = np.cos(theta), np.sin(theta)
        eff = z[..., sl['u0']] + z[..., sl['ur']] * ct - z[..., sl['ui']] * st
        return pos, vel, acc, eff

    def _require_gait(self):
        if self._target is None:
            raise InvalidArgumentError('the CPG has no gait yet: call set_gait first')

    def step(self, dt):
        """
        Advance by ``dt`` >= 0 seconds and return the :class:`CPGSample` there.

        Deterministic: the closed-form solution does not depend on how the
        interval is split (up to round-off), only the limiter is sampled.
        """
        self._require_gait()
        dt = float(dt)
        if not math.isfinite(dt) or dt < 0:
            raise InvalidArgumentError(f'dt must be finite and >= 0, got {dt}')
        end = self.time + dt
        while self._pending and self._pending[0][0] <= end:
            self._apply_due(self._pending[0][0])
        z, zd, zdd, theta = self._propagate(max(end - self.time, 0.0))
        self._z, self._zd = z, zd
        self._theta = theta % TWO_PI
        self.time = end
        pos, vel, acc, eff = self._raw(z, zd, zdd, self._theta)
        p, v, a = self._limiter.step(self._limits, self._lam, pos, vel, acc, dt)
        self._last = CPGSample(self.time, p, v, a, eff)
        return self._last

    def _window(self, offsets, commit):
        self._require_gait()
        dts = np.asarray(offsets, dtype=float).reshape(-1)
        if dts.size == 0 or not np.all(np.isfinite(dts)) or dts[0] < 0 or np.any(
                np.diff(dts) < 0):
            raise InvalidArgumentError('times must be finite, >= 0 and non-decreasing')
        t0 = self.time
        if self._pending and self._pending[0][0] <= t0 + dts[-1]:
            if not commit:
                return self._copy()._window(dts, commit=True)
            pos, vel, acc, eff = self._scheduled_samples(dts)
        else:
            z, zd, zdd, theta = self._propagate(dts[:, None])
            pos, vel, acc, eff = self._raw(z, zd, zdd, theta)
            if commit:
                self._z, self._zd = z[-1].copy(), zd[-1].copy()
                self._theta = float(theta[-1, 0]) % TWO_PI
                self.time += float(dts[-1])
        limiter = self._limiter if commit else self._limiter.copy()
        p, v, a = np.empty_like(pos), np.empty_like(vel), np.empty_like(acc)
        prev = 0.0
        for k in range(dts.size):
            p[k], v[k], a[k] = limiter.step(self._limits, self._lam, pos[k], vel[k], acc[k],
                                            dts[k] - prev)
            prev = dts[k]
        if commit:
            self._last = CPGSample(self.time, p[-1], v[-1], a[-1], eff[-1])
        return CPGSample(t0 + dts, p, v, a, eff)

    def _scheduled_samples(self, dts):
        """
        Unlimited outputs at ``time + dts`` through the queued changes; commits the state.

        A sample at or after a change's time is taken after it (position and
        velocity are continuous there, the acceleration steps).
        """
        t0 = self.time
        end = t0 + float(dts[-1])
        parts, i = [], 0
        while True:
            due = self._pending[0][0] if self._pending else math.inf
            j = int(np.searchsorted(dts, due - t0, side='left')) if due <= end else dts.size
            if j > i:
                rel = np.maximum(dts[i:j] - (self.time - t0), 0.0)
                parts.append(self._raw(*self._propagate(rel[:, None])))
                i = j
            if due > end:
                break
            self._apply_due(due)
        self._move(end - self.time)
        self.time = end
        return tuple(np.concatenate(field) for field in zip(*parts))

    def _copy(self):
        """Independent duplicate of the state, schedule and limiter (for previews)."""
        out = copy.copy(self)
        for name in ('_z', '_zd', '_zt', '_delta'):
            setattr(out, name, getattr(self, name).copy())
        out._pending = list(self._pending)
        out._limiter = self._limiter.copy()
        return out

    def preview(self, offsets):
        """
        Return the outputs at ``time + offsets`` without changing the state.

        ``offsets`` (k,) are non-decreasing, >= 0.  The limiter runs on a
        copy and queued changes apply at their times, so consecutive windows
        agree where they overlap unless a change made at once falls between
        them: windows are phase-continuous.
        """
        return self._window(offsets, commit=False)

    def advance(self, offsets):
        """Vectorized :meth:`step` through ``time + offsets``; returns every sample."""
        return self._window(offsets, commit=True)

    # -- introspection ---------------------------------------------------------------
    @property
    def last(self):
        """Last :class:`CPGSample` returned by :meth:`step` (None before)."""
        return self._last

    @property
    def omega(self):
        """Frequency state (rad/s)."""
        return float(self._z[0])

    @property
    def amplitudes(self):
        """Amplitude states ``r_i``."""
        return self._z[self._sl['r']].copy()

    @property
    def offsets(self):
        """Offset states ``c_i``."""
        return self._z[self._sl['c']].copy()

    @property
    def phases(self):
        """Actuator phases ``psi_i`` wrapped to [-pi, pi)."""
        return wrap_angle(self._theta + self._delta - self._z[self._sl['e']])

    @property
    def target_phases(self):
        """Phases the actuators converge to, ``theta + delta_i`` (wrapped)."""
        return wrap_angle(self._theta + self._delta)

    @property
    def target_amplitudes(self):
        """Amplitude targets (zero when stopped)."""
        return self._zt[self._sl['r']].copy()

    @property
    def target_offsets(self):
        """Offset targets (the nominal posture, clamped to the limits)."""
        return self._zt[self._sl['c']].copy()

    @property
    def target_omega(self):
        """Frequency target (rad/s)."""
        return float(self._zt[0])

    @property
    def limit_scale(self):
        """Amplitude scale s <= 1 imposed by the limits."""
        return self._scale

    @property
    def limit_binding(self):
        """Which limit sets :attr:`limit_scale` (empty when none)."""
        return self._binding

    @property
    def speed_ratio(self):
        """
        Approximate achieved / planned speed, ``(s * amplitude_scale)^2``.

        By (4.10) the ratio is ``s^2`` for small amplitudes and a lower bound
        otherwise (for amplitude scales <= 1); the effect of
        ``frequency_scale`` needs the model and is not included.
        """
        return (self._scale * self._amp_scale) ** 2 if self._running else 0.0

    @property
    def achievable_speed(self):
        """``speed_ratio`` times the gait's predicted speed (nan when unknown)."""
        if self._target is None:
            return float('nan')
        return self.speed_ratio * self._target.speed

    @property
    def limiter_active(self):
        """Whether the safety limiter currently modifies the output."""
        return bool(self._limiter.active.any())

    @property
    def settled(self):
        """Whether ``transition_time`` has passed since the last target change."""
        return self.time - self._last_change >= self._T * (1 - 1e-9)

    @property
    def state(self):
        """One of 'idle', 'starting', 'running', 'stopping', 'stopped'."""
        if self._target is None:
            return 'idle'
        if self._running:
            return 'running' if self.settled else 'starting'
        return 'stopped' if self.settled else 'stopping'

    def steady_output(self):
        """
        Return the output the CPG converges to at the current rhythm phase.

        Returns ``(position, velocity)`` of the target gait with the current
        ``theta`` (what :meth:`step` returns once every transient is gone).
        """
        self._require_gait()
        zt, sl = self._zt, self._sl
        psi = self._theta + self._delta
        r = zt[sl['r']]
        return zt[sl['c']] + r * np.cos(psi), -r * (zt[0] + self._fb) * np.sin(psi)
