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
Joint limits of the CPG output: amplitude scaling and a last-resort limiter.

Per-joint limits :math:`|\phi_i| \le P_i`, :math:`|\dot\phi_i| \le V_i`,
:math:`|\ddot\phi_i| \le A_i`.  The amplitude of the whole gait is scaled by
the largest :math:`s \le 1` with (margin :math:`m`)

.. math::

    |\phi_{0,i}| + s r_i \le (1-m)P_i, \quad s r_i\omega \le (1-m)V_i, \quad
    s r_i\omega^2 \le (1-m)A_i

(:func:`amplitude_scale_for_limits`), and the average speed of the bilinear
model (4.10), :math:`v = \vartheta^*S\vartheta / (\vartheta^*Q_1\vartheta + 2a_1)`,
drops to :math:`v(s)/v(1) = s^2 (D + 2a_1)/(s^2 D + 2a_1) \in [s^2, 1]`
(:math:`D = \vartheta^*Q_1\vartheta \ge 0`): :math:`s^2` times the planned
speed when :math:`D \ll 2a_1`, and never less.  A last-resort limiter
(:class:`SafetyLimiter`) then guarantees the limits sample by sample during
transitions without any jump.
"""

from dataclasses import dataclass

import numpy as np

from .cpg_law import damped_step
from .errors import InvalidArgumentError

#: Default fraction of each limit kept free for transitions.
LIMIT_MARGIN = 0.1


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


def frequency_factor_for_limits(amplitudes, omega, limits, margin=LIMIT_MARGIN):
    r"""
    Largest factor :math:`f` on ``omega`` that leaves the amplitude unscaled by the limits.

    The velocity and acceleration conditions of :func:`amplitude_scale_for_limits`
    with :math:`s = 1`: :math:`r_i\omega f \le (1-m)V_i` and
    :math:`r_i\omega^2 f^2 \le (1-m)A_i` (the position condition does not
    depend on the frequency); ``inf`` when no velocity or acceleration limit binds.
    """
    r = np.asarray(amplitudes, dtype=float)
    keep = 1.0 - float(margin)
    moving = r > 0
    if not np.any(moving):
        return np.inf
    rw = r[moving] * float(omega)
    with np.errstate(divide='ignore'):
        by_velocity = keep * limits.velocity[moving] / rw
        by_acceleration = np.sqrt(keep * limits.acceleration[moving] / (rw * float(omega)))
    return float(min(np.min(by_velocity), np.min(by_acceleration)))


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
            e_c, ed_c, edd_c = damped_step(self.e, self.ed, 2.0 * lam, dt)
            p_c = phi + e_c
            v_c = phid + ed_c
            a_c = phidd + edd_c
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
