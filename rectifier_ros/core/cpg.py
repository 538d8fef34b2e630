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

The target is a gait (Theorem 1) per actuator,
:math:`\phi_i(t) = \phi_{0,i} + \Re[\hat\phi_i e^{j\omega t}]`, and the
input :math:`u_i(t) = \Re[\hat u_i e^{j\omega t}]`.  The CPG has

* a rhythm phase :math:`\theta`, :math:`\dot\theta = \omega + f`
  (:math:`f` the optional sensory phase correction);
* per actuator a phase :math:`\psi_i = \theta + \delta_i - e_i`, where
  :math:`\delta_i` holds the planned phase :math:`\arg\hat\phi_i` (up to
  a common rotation) and the phase error :math:`e_i` decays;
* per actuator an amplitude :math:`r_i` and an offset :math:`c_i`; the
  input phasor :math:`U_i` in the frame of :math:`\theta` and its offset.

Every one of :math:`\omega, r_i, c_i, e_i, U_i` obeys the same critically
damped second-order law toward its target :math:`x^*`,

.. math::

    \ddot x = a\left(\tfrac{a}{4}(x^* - x) - \dot x\right),
    \qquad \lambda = a/2,

so that a target step moves position and velocity continuously with a
bounded acceleration (:math:`\ddot x` jumps by :math:`\lambda^2\Delta x^*`).
The phase loop couples each actuator to the shared rhythm: its linearized
error obeys the law above exactly (not only near lock), so it settles in a
guaranteed time, and the planned phase differences
:math:`\psi_i - \psi_j \to \delta_i - \delta_j` hold afterwards.  (A
Kuramoto ring coupling would also lock but can linger near splay states for
an unbounded time.)  The law is integrated in closed form,

.. math::

    x(t) - x^* = \bigl(y_0 + (\dot x_0 + \lambda y_0) t\bigr) e^{-\lambda t},
    \qquad y_0 = x_0 - x^*,

which is exact for any step, deterministic and vectorizes over time.

Settling: from rest, :math:`|x(t) - x^*| \le (1 + \lambda t)e^{-\lambda t}
|x_0 - x^*|`; :math:`\lambda` is chosen so that this bound equals
``settle_tolerance`` (default 1e-3, i.e. 0.1 % of the step) at
``transition_time``.

The output is
:math:`\phi_i = c_i + r_i\cos\psi_i`, with

.. math::

    \dot\phi_i = \dot c_i + \dot r_i\cos\psi_i - r_i\dot\psi_i\sin\psi_i,\\
    \ddot\phi_i = \ddot c_i + \ddot r_i\cos\psi_i - 2\dot r_i\dot\psi_i\sin\psi_i
        - r_i\ddot\psi_i\sin\psi_i - r_i\dot\psi_i^2\cos\psi_i,

and the effort :math:`u_i = u_{0,i} + \Re[U_i e^{j\theta}]`.

Safety: per-joint limits :math:`|\phi_i| \le P_i`, :math:`|\dot\phi_i| \le
V_i`, :math:`|\ddot\phi_i| \le A_i`.  The amplitude of the whole gait is
scaled by the largest :math:`s \le 1` with (margin :math:`m`)

.. math::

    |\phi_{0,i}| + s r_i \le (1-m)P_i, \quad s r_i\omega \le (1-m)V_i, \quad
    s r_i\omega^2 \le (1-m)A_i,

and the average speed of the bilinear model (4.10),
:math:`v = \vartheta^*S\vartheta / (\vartheta^*Q_1\vartheta + 2a_1)`, drops to
:math:`v(s)/v(1) = s^2 (D + 2a_1)/(s^2 D + 2a_1) \in [s^2, 1]`
(:math:`D = \vartheta^*Q_1\vartheta \ge 0`): :math:`s^2` times the planned
speed when :math:`D \ll 2a_1`, and never less.  A last-resort
limiter (:class:`SafetyLimiter`) then guarantees the limits sample by sample
during transitions without any jump.
"""

from dataclasses import dataclass
import math

import numpy as np

from .errors import InvalidArgumentError

#: Relative settling tolerance reached at ``transition_time`` (from rest).
SETTLE_TOLERANCE = 1e-3
#: Default fraction of each limit kept free for transitions.
LIMIT_MARGIN = 0.1
TWO_PI = 2.0 * np.pi


def settling_rate(transition_time, tolerance=SETTLE_TOLERANCE):
    r"""
    Return :math:`\lambda` with :math:`(1 + \lambda T)e^{-\lambda T} = tol` at T.

    Solves :math:`\log(1 + x) - x = \log(tol)` for :math:`x = \lambda T` by
    Newton's method (the left side is concave and decreasing for x > 0).
    """
    T = _positive(transition_time, 'transition_time')
    tol = float(tolerance)
    if not 0.0 < tol < 1.0:
        raise InvalidArgumentError(f'settle_tolerance must be in (0, 1), got {tolerance!r}')
    target = math.log(tol)
    x = 1.0 - target
    for _ in range(60):
        g = math.log1p(x) - x - target
        step = g / (-x / (1.0 + x))
        x -= step
        if abs(step) < 1e-14 * x:
            break
    return x / T


def _positive(value, name):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f'{name} must be a real number, got {value!r}') from None
    if not math.isfinite(x) or x <= 0:
        raise InvalidArgumentError(f'{name} must be positive and finite, got {x}')
    return x


def _vector(value, n, name, dtype=float, default=0.0):
    if value is None:
        return np.full(n, default, dtype=dtype)
    try:
        arr = np.array(value, dtype=dtype).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(f'{name} must be numeric ({exc})') from None
    if arr.size != n:
        raise InvalidArgumentError(f'{name} has {arr.size} entries; expected {n}')
    if not np.all(np.isfinite(arr)):
        raise InvalidArgumentError(f'{name} must be finite (found NaN or Inf)')
    return arr


def wrap_angle(x):
    """Wrap angles to ``[-pi, pi)``."""
    return (np.asarray(x) + np.pi) % TWO_PI - np.pi


@dataclass(frozen=True, eq=False)
class GaitTarget:
    """
    The gait the CPG converges to (actuator space).

    Attributes
    ----------
    omega : float
        Frequency (rad/s), > 0.
    offset : (l,) ndarray
        Nominal actuator displacements ``phi_0`` (e.g. ``B^T eta``).
    phi_hat : (l,) complex ndarray
        Displacement phasors.
    u_hat, u_offset : (l,) ndarray, optional
        Input phasor and mean (zeros by default).
    names : tuple of str
        Joint names (may be empty).
    speed : float
        Predicted average speed of the gait (m/s), nan when unknown.

    """

    omega: float
    offset: np.ndarray
    phi_hat: np.ndarray
    u_hat: np.ndarray = None
    u_offset: np.ndarray = None
    names: tuple = ()
    speed: float = float('nan')

    def __post_init__(self):
        omega = _positive(self.omega, 'gait omega')
        phi_hat = np.array(self.phi_hat, dtype=complex).reshape(-1)
        n = phi_hat.size
        if n == 0:
            raise InvalidArgumentError('gait phi_hat must have at least one actuator')
        if not np.all(np.isfinite(phi_hat)):
            raise InvalidArgumentError('gait phi_hat must be finite (found NaN or Inf)')
        offset = _vector(self.offset, n, 'gait offset')
        u_hat = _vector(self.u_hat, n, 'gait u_hat', complex)
        u_offset = _vector(self.u_offset, n, 'gait u_offset')
        names = tuple(str(x) for x in self.names)
        if names and len(names) != n:
            raise InvalidArgumentError(f'gait names has {len(names)} entries; expected {n}')
        for attr, value in (('omega', omega), ('phi_hat', phi_hat), ('offset', offset),
                            ('u_hat', u_hat), ('u_offset', u_offset), ('names', names),
                            ('speed', float(self.speed))):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, attr, value)

    @property
    def n_joints(self):
        """Count of actuators."""
        return self.phi_hat.size

    @property
    def amplitudes(self):
        """``|phi_hat|`` per actuator."""
        return np.abs(self.phi_hat)

    @classmethod
    def from_gait(cls, gait):
        """Build the target of a :class:`rectifier_ros.core.gait.Gait`."""
        return cls(omega=gait.omega, offset=gait.phi_offset, phi_hat=gait.phi_hat,
                   u_hat=gait.u_hat, names=gait.joint_names, speed=gait.speed)

    @classmethod
    def from_fit(cls, fit, names=(), speed=float('nan')):
        """Build the target of a :class:`rectifier_ros.core.harmonic.TrajectoryFit`."""
        return cls(omega=fit.omega, offset=fit.offset, phi_hat=fit.phi_hat,
                   u_hat=fit.u_hat, u_offset=fit.u_offset, names=names, speed=speed)


@dataclass(frozen=True, eq=False)
class JointLimits:
    """Symmetric per-joint limits ``|phi| <= position`` etc.; ``inf`` = none."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def __post_init__(self):
        sizes = set()
        for name in ('position', 'velocity', 'acceleration'):
            arr = np.array(getattr(self, name), dtype=float).reshape(-1)
            if np.any(np.isnan(arr)) or np.any(arr <= 0):
                raise InvalidArgumentError(f'{name} limits must be positive (inf = none)')
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
            sizes.add(arr.size)
        if len(sizes) != 1:
            raise InvalidArgumentError('position, velocity and acceleration limits differ '
                                       'in length')
        finite = bool(np.isfinite(self.position).any() or np.isfinite(self.velocity).any()
                      or np.isfinite(self.acceleration).any())
        object.__setattr__(self, '_any_finite', finite)

    @classmethod
    def none(cls, n_joints):
        """No limit on any of ``n_joints`` joints."""
        inf = np.full(int(n_joints), np.inf)
        return cls(inf, inf, inf)

    @classmethod
    def from_sequences(cls, n_joints, position=(), velocity=(), acceleration=()):
        """
        Build from parameter lists: empty = none, one value = all joints, else per joint.

        Raises
        ------
        InvalidArgumentError
            Naming the list (``position_limits`` ...) that has the wrong
            length or a non-positive / NaN value.

        """
        out = []
        for name, values in (('position_limits', position), ('velocity_limits', velocity),
                             ('acceleration_limits', acceleration)):
            try:
                arr = np.array(list(values), dtype=float)
            except (TypeError, ValueError):
                raise InvalidArgumentError(f'{name} must be a list of numbers') from None
            if arr.size == 0:
                arr = np.full(n_joints, np.inf)
            elif arr.size == 1:
                arr = np.full(n_joints, arr[0])
            elif arr.size != n_joints:
                raise InvalidArgumentError(
                    f'{name} has {arr.size} entries; expected 0, 1 or {n_joints} (one per joint)')
            if np.any(np.isnan(arr)) or np.any(arr <= 0):
                raise InvalidArgumentError(f'{name} must be positive (found {arr.min()})')
            out.append(arr)
        return cls(*out)

    @property
    def n_joints(self):
        """Count of joints."""
        return self.position.size

    @property
    def any_finite(self):
        """Whether any limit is set."""
        return self._any_finite


def amplitude_scale_for_limits(amplitudes, offsets, omega, limits, margin=LIMIT_MARGIN):
    """
    Largest uniform amplitude scale ``s <= 1`` that keeps a gait within limits.

    Implements ``|phi_0| + s r <= (1-m) P``, ``s r omega <= (1-m) V`` and
    ``s r omega^2 <= (1-m) A`` per joint (module docstring).  Offsets beyond
    ``(1-m) P`` are clamped first (then ``s = 0`` for that joint).

    Returns
    -------
    s : float
    offsets : (l,) ndarray
        The offsets after clamping.
    binding : str
        Which limit sets ``s`` (empty when ``s == 1``).

    """
    r = np.asarray(amplitudes, dtype=float)
    keep = 1.0 - float(margin)
    P, V, A = (keep * x for x in (limits.position, limits.velocity, limits.acceleration))
    c = np.clip(np.asarray(offsets, dtype=float), -P, P)
    moving = r > 0
    with np.errstate(divide='ignore', invalid='ignore'):
        cand = {
            'position': np.where(moving, (P - np.abs(c)) / r, np.inf),
            'velocity': np.where(moving, V / (r * omega), np.inf),
            'acceleration': np.where(moving, A / (r * omega ** 2), np.inf),
        }
    s, binding = 1.0, ''
    for kind, values in cand.items():
        k = int(np.argmin(values))
        if values[k] < s:
            s, binding = float(values[k]), f'{kind} limit of joint {k}'
    if np.any(c != np.asarray(offsets, dtype=float)):
        binding = (binding + '; ' if binding else '') + 'nominal posture clamped'
    return max(s, 0.0), c, binding


class SafetyLimiter:
    """
    Last-resort, continuity-keeping enforcement of joint limits.

    Passes the raw CPG output through unchanged while it is within the
    limits.  Otherwise it integrates its own output with an acceleration in
    ``[-A, A]``, a velocity in ``[-V, V]`` and a velocity toward a position
    limit no larger than the braking bound
    ``v'^2 / (2A) + v' dt / 2 <= P - p - v dt / 2 - A dt^2 / 2``
    (discrete stopping distance, see ``_braking_bounds``); the position is
    finally clipped to ``[-P, P]`` (a no-op unless round-off).  The
    deviation from the raw output then decays back to zero with the CPG
    law at twice its rate, so the output never jumps: per step
    ``|dp| <= max(V, |v|) dt`` and ``|dv| <= A dt``.
    Only if the limits themselves shrink under the output can it lie
    outside them for a while: it is then brought back at acceleration A,
    never clipped (a clip would be a jump).
    """

    #: Deviations below this (relative) are snapped to zero.
    SNAP = 1e-12

    def __init__(self, n_joints):
        """Create a limiter for ``n_joints`` joints, not yet initialized."""
        self.n_joints = int(n_joints)
        self.reset()

    def reset(self):
        """Forget the last output; the next sample initializes the limiter."""
        self.p = None
        self.v = None
        self.a = None
        self.e = np.zeros(self.n_joints)
        self.ed = np.zeros(self.n_joints)
        self.engaged = False

    def copy(self):
        """Return an independent duplicate, for previews."""
        out = SafetyLimiter(self.n_joints)
        for name in ('p', 'v', 'a'):
            val = getattr(self, name)
            setattr(out, name, None if val is None else val.copy())
        out.e = self.e.copy()
        out.ed = self.ed.copy()
        out.engaged = self.engaged
        return out

    @property
    def active(self):
        """Per joint, whether the output currently deviates from the raw CPG."""
        return (self.e != 0) | (self.ed != 0)

    def _prepare(self, limits):
        """Cache finite stand-ins of the limits for both directions (2l,)."""
        if getattr(self, '_cached', None) is not limits:
            P = np.tile(limits.position, 2)
            A = np.tile(limits.acceleration, 2)
            self._fa = np.isfinite(A)
            self._Pf = np.where(np.isfinite(P), P, 1e200)
            self._Af = np.where(self._fa, A, 0.0)
            self._cached = limits
        return self._Pf, self._Af, self._fa

    def _braking_bounds(self, limits, dt):
        """
        Largest next velocity toward +P and toward -P that can still stop.

        With ``p' = p + (v + v') dt / 2`` and braking at A in later steps of
        the same length, the discrete stopping distance from ``v' >= 0`` is
        at most ``v'^2 / (2A) + A dt^2 / 8``.  Requiring ``p'`` plus it (with
        ``A dt^2 / 2`` to spare) to stay below P gives
        ``v' <= (-A dt + sqrt(A^2 dt^2 + 8 A D)) / 2`` with
        ``D = D0 - A dt^2 / 2``, ``D0 = P - p - v dt / 2``.  Closer than that
        (``D < 0``) the output may not approach the limit, ``v' <= 0``, and
        never pass it, ``v' <= 2 D0 / dt``; with ``A = inf`` only the latter.
        """
        Pf, Af, fa = self._prepare(limits)
        n = self.n_joints
        p2 = np.empty(2 * n)
        p2[:n], p2[n:] = self.p, -self.p
        v2 = np.empty(2 * n)
        v2[:n], v2[n:] = self.v, -self.v
        adt = Af * dt
        D0 = Pf - p2 - v2 * (0.5 * dt)
        D = D0 - adt * (0.5 * dt)
        root = 0.5 * (np.sqrt(np.maximum(adt * adt + 8.0 * Af * D, 0.0)) - adt)
        reach = D0 * (2.0 / dt)
        hi = np.where(fa, np.where(D >= 0, root, np.minimum(reach, 0.0)), reach)
        return hi[:n], -hi[n:]

    def step(self, limits, lam, phi, phid, phidd, dt):
        """Return the limited ``(p, v, a)`` for the raw sample at the new time."""
        if self.p is None or dt <= 0:
            if self.p is not None:
                return self.p, self.v, self.a
            P, V, A = limits.position, limits.velocity, limits.acceleration
            self.p, self.v = np.clip(phi, -P, P), np.clip(phid, -V, V)
            self.a = np.clip(phidd, -A, A)
            self.e, self.ed = self.p - phi, self.v - phid
            self.engaged = bool(self.active.any())
            return self.p, self.v, self.a
        engaged = self.engaged
        if not engaged and not limits.any_finite:
            self.p, self.v, self.a = phi, phid, phidd
            return phi, phid, phidd
        P, V, A = limits.position, limits.velocity, limits.acceleration
        if engaged:
            lam2 = 2.0 * lam
            E = math.exp(-lam2 * dt)
            B = self.ed + lam2 * self.e
            e_c = (self.e + B * dt) * E
            ed_c = (self.ed - lam2 * B * dt) * E
            p_c = phi + e_c
            v_c = phid + ed_c
            a_c = phidd - 2 * lam2 * ed_c - lam2 * lam2 * e_c
        else:
            p_c, v_c, a_c = phi, phid, phidd
        hi, lo = self._braking_bounds(limits, dt)
        # Hard bounds: the velocity limit and the acceleration window (they
        # intersect unless the limits shrank under the output: then the
        # acceleration window wins and the velocity is brought back).
        w_lo, w_hi = self.v - A * dt, self.v + A * dt
        h_lo, h_hi = np.maximum(-V, w_lo), np.minimum(V, w_hi)
        empty = h_lo > h_hi
        if empty.any():
            h_lo = np.where(empty, np.clip(-V, w_lo, w_hi), h_lo)
            h_hi = np.where(empty, np.clip(V, w_lo, w_hi), h_hi)
        ok = ((np.abs(p_c) <= P) & (v_c >= lo) & (v_c <= hi) & (v_c >= h_lo)
              & (v_c <= h_hi) & (np.abs(a_c) <= A))
        if ok.all():
            p, v, a = p_c, v_c, a_c
        else:
            # Braking bounds are preferred, hard bounds always hold.
            v_l = np.clip(np.clip(v_c, lo, np.maximum(lo, hi)), h_lo, h_hi)
            # Never further outside a limit than before (limits may have shrunk).
            p_l = np.clip(self.p + 0.5 * (self.v + v_l) * dt, np.minimum(-P, self.p),
                          np.maximum(P, self.p))
            a_l = (v_l - self.v) / dt
            p, v, a = (np.where(ok, x, y) for x, y in ((p_c, p_l), (v_c, v_l), (a_c, a_l)))
            engaged = True
        if engaged:
            e, ed = p - phi, v - phid
            snap = ((np.abs(e) <= self.SNAP * (1 + np.abs(phi)))
                    & (np.abs(ed) <= self.SNAP * (1 + np.abs(phid))))
            if snap.any():
                e[snap], ed[snap] = 0.0, 0.0
                p = np.where(snap, phi, p)
                v = np.where(snap, phid, v)
            self.e, self.ed = e, ed
            self.engaged = bool(self.active.any())
        self.p, self.v, self.a = p, v, a
        return p, v, a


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
        self._T = _positive(transition_time, 'transition_time')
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
        self._scale = 1.0
        self._binding = ''
        self._last_change = -math.inf
        self.time = 0.0
        self._limiter = SafetyLimiter(n)
        self._last = None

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
        T = _positive(transition_time, 'transition_time')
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

    def set_limits(self, limits, margin=None):
        """Set the joint limits (and optionally the margin); targets are rescaled."""
        if not isinstance(limits, JointLimits) or limits.n_joints != self.n_joints:
            raise InvalidArgumentError(f'limits must be JointLimits for {self.n_joints} joints')
        if margin is not None:
            m = float(margin)
            if not 0.0 <= m <= 0.9:
                raise InvalidArgumentError(f'limit_margin must be in [0, 0.9], got {margin!r}')
            self._margin = m
        self._limits = limits
        if getattr(self, '_target', None) is not None:
            self._update_targets()

    @property
    def limits(self):
        """Joint limits in force (:class:`JointLimits`)."""
        return self._limits

    def set_scales(self, amplitude_scale=None, frequency_scale=None):
        """Scale the target amplitude and/or frequency (smooth transition)."""
        if amplitude_scale is not None:
            a = float(amplitude_scale)
            if not math.isfinite(a) or a < 0:
                raise InvalidArgumentError(f'amplitude_scale must be >= 0, got {a}')
            self._amp_scale = a
        if frequency_scale is not None:
            self._freq_scale = _positive(frequency_scale, 'frequency_scale')
        if self._target is not None:
            self._update_targets()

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

    def set_gait(self, target, initial_position=None):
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
        base = np.angle(target.phi_hat)
        if self._target is None:
            start = _vector(initial_position, self.n_joints, 'initial_position',
                            default=np.nan)
            if np.isnan(start).all():
                start = target.offset
            self._z[:] = 0.0
            self._zd[:] = 0.0
            self._z[0] = target.omega * self._freq_scale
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

    def start(self):
        """Fade the gait in (from wherever the output is) within transition_time."""
        if self._target is None:
            raise InvalidArgumentError('cannot start: no gait has been set')
        if not self._running:
            self._running = True
            self._update_targets()

    def stop(self):
        """Fade the amplitude to zero and the offset to the nominal posture."""
        if self._running:
            self._running = False
            if self._target is not None:
                self._update_targets()

    def _update_targets(self):
        tg = self._target
        omega = tg.omega * self._freq_scale
        amp = tg.amplitudes * self._amp_scale
        s, offsets, binding = amplitude_scale_for_limits(amp, tg.offset, omega,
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
        """Closed-form state after ``dt`` (scalar, or (k, 1) array)."""
        lam = self._lam
        z, zd, zt = self._z, self._zd, self._zt
        y = z - zt
        B = zd + lam * y
        E = np.exp(-lam * dt)
        z_new = zt + (y + B * dt) * E
        zd_new = (zd - lam * B * dt) * E
        zdd_new = -2.0 * lam * zd_new - lam * lam * (z_new - zt)
        omm = -np.expm1(-lam * dt)
        theta = (self._theta + zt[0] * dt + y[0] * omm / lam
                 + B[0] * (omm / (lam * lam) - dt * E / lam) + self._fb * dt)
        return z_new, zd_new, zdd_new, theta

    def _step_state(self, dt):
        """
        Closed-form state after a scalar ``dt``, fused for the 1 kHz path.

        With ``y = x - x*``: ``y(dt) = E((1 + lam dt) y + dt y')`` and
        ``y'(dt) = E((1 - lam dt) y' - lam^2 dt y)``, ``E = exp(-lam dt)``.
        """
        lam = self._lam
        ldt = lam * dt
        E = math.exp(-ldt)
        z, zd, zt = self._z, self._zd, self._zt
        y = z - zt
        w = (E * (1.0 + ldt)) * y
        w += (E * dt) * zd
        zd_new = (-E * lam * ldt) * y
        zd_new += (E * (1.0 - ldt)) * zd
        zdd = (-2.0 * lam) * zd_new
        zdd -= (lam * lam) * w
        y0, zd0 = float(y[0]), float(zd[0])
        omm = -math.expm1(-ldt)
        theta = (self._theta + float(zt[0]) * dt + y0 * omm / lam
                 + (zd0 + lam * y0) * (omm / (lam * lam) - dt * E / lam) + self._fb * dt)
        return zt + w, zd_new, zdd, theta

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
        z, zd, zdd, theta = self._step_state(dt)
        self._z, self._zd = z, zd
        self._theta = theta % TWO_PI
        self.time += dt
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
        z, zd, zdd, theta = self._propagate(dts[:, None])
        pos, vel, acc, eff = self._raw(z, zd, zdd, theta)
        limiter = self._limiter if commit else self._limiter.copy()
        p, v, a = np.empty_like(pos), np.empty_like(vel), np.empty_like(acc)
        prev = 0.0
        for k in range(dts.size):
            p[k], v[k], a[k] = limiter.step(self._limits, self._lam, pos[k], vel[k], acc[k],
                                            dts[k] - prev)
            prev = dts[k]
        if commit:
            self._z, self._zd = z[-1].copy(), zd[-1].copy()
            self._theta = float(theta[-1, 0]) % TWO_PI
            self.time += float(dts[-1])
            self._last = CPGSample(self.time, p[-1], v[-1], a[-1], eff[-1])
        return CPGSample(t0 + dts, p, v, a, eff)

    def preview(self, offsets):
        """
        Return the outputs at ``time + offsets`` without changing the state.

        ``offsets`` (k,) are non-decreasing, >= 0.  The limiter runs on a
        copy, so consecutive windows agree where they overlap (no target
        change in between): windows are phase-continuous.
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
