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
Actuator references of the plant node: what a joint servo or a prescribed shape follows.

A reference has ``position(t)``, ``velocity(t)`` (its exact derivative),
``stopped(t)`` (held where it is at ``t``), an optional feedforward input
``u_ff`` (:func:`sample_feedforward` at given times: the splice's changes at
its commands' times) and, where it can, a vectorized ``sample(times)``:

* :class:`HeldReference`: one command extrapolated (Taylor, to second
  order) over a hold window, then held;
* :class:`BlendedReference`: a switch between two references, their
  difference faded out by the cubic Hermite basis;
* :class:`CrossFade`: a convex blend from one reference into another;
* :class:`SplicedReference`: a reference followed up to a time, then a
  cubic Hermite segment into a command at its own (later) time.

:func:`sample_reference` samples any of them at many times.
"""

import numpy as np


class HeldReference:
    r"""
    A commanded actuator trajectory between commands: extrapolate, then hold.

    After a command :math:`(\phi_c, \dot\phi_c, \ddot\phi_c)` valid at
    :math:`t_c` and for :math:`s = \min(\max(t - t_c, 0), h)`,

    .. math::

        \phi(t) = \phi_c + \dot\phi_c \frac{\sin\omega s}{\omega}
        + \ddot\phi_c \frac{1 - \cos\omega s}{\omega^2}, \qquad
        \dot\phi(t) = \dot\phi_c \cos\omega s + \ddot\phi_c
        \frac{\sin\omega s}{\omega} \text{ for } t - t_c < h, \text{ else } 0,

    the harmonic of frequency :math:`\omega` (``omega``) through the
    command's position, velocity and acceleration: exact for a harmonic
    stream of that frequency whatever its centre, bounded for every
    :math:`s` (:math:`|\phi - \phi_c| \le |\dot\phi_c|/\omega +
    2|\ddot\phi_c|/\omega^2`) and, for :math:`\omega = 0`, the Taylor
    extrapolation :math:`\phi_c + \dot\phi_c s + \tfrac12\ddot\phi_c s^2`.
    The reference follows the commanded motion through the hold window ``h``
    (delivery delay plus a command interval or two) and then holds its
    position: continuous in position.  ``u_ff`` is an optional feedforward input.
    """

    def __init__(self, phi, phi_dot=None, t_c=0.0, hold=0.0, u_ff=None, phi_ddot=None,
                 omega=0.0):
        self.phi = np.array(phi, dtype=float)
        zero = np.zeros_like(self.phi)
        self.phi_dot = zero if phi_dot is None else np.array(phi_dot, dtype=float)
        self.phi_ddot = zero if phi_ddot is None else np.array(phi_ddot, dtype=float)
        self.t_c = float(t_c)
        self.hold = max(float(hold), 0.0)
        self.u_ff = None if u_ff is None else np.array(u_ff, dtype=float)
        self.omega = max(float(omega), 0.0)
        self._zero = zero

    def _basis(self, s):
        """Return ``(S, C, cos)``: sin(w s)/w, (1 - cos(w s))/w^2, cos(w s) (Taylor at w = 0)."""
        w = self.omega
        if w * self.hold < 1e-4:
            return s, 0.5 * s * s, 1.0 - 0.5 * (w * s) ** 2
        return np.sin(w * s) / w, (1.0 - np.cos(w * s)) / (w * w), np.cos(w * s)

    def position(self, t):
        """Return the reference position at ``t``."""
        S, C, _ = self._basis(min(max(t - self.t_c, 0.0), self.hold))
        return self.phi + S * self.phi_dot + C * self.phi_ddot

    def velocity(self, t):
        """Return the reference velocity at ``t``."""
        s = t - self.t_c
        if s >= self.hold:
            return self._zero
        S, _, c = self._basis(max(s, 0.0))
        return c * self.phi_dot + S * self.phi_ddot

    def expanded_about(self, t):
        """
        Return the same extrapolation written about an earlier time ``t <= t_c``.

        The harmonic (or quadratic) through the command, evaluated back at
        ``t``, held until the same instant ``t_c + hold``.
        """
        a = self.t_c - t
        if a <= 0:
            return self
        w = self.omega
        S, C, c = self._basis(-a)
        phi = self.phi + S * self.phi_dot + C * self.phi_ddot
        phi_dot = c * self.phi_dot + S * self.phi_ddot
        phi_ddot = c * self.phi_ddot + (w * w * a if w * self.hold < 1e-4
                                        else w * np.sin(w * a)) * self.phi_dot
        return HeldReference(phi, phi_dot, t, self.hold + a, self.u_ff, phi_ddot, w)

    def stopped(self, t):
        """Return the reference held at its position at ``t``, with no feedforward."""
        return HeldReference(self.position(t), None, t, 0.0, None)

    def sample(self, times):
        """Return ``(positions, velocities)``, (T, l) each, at the times ``times`` (T,)."""
        d = np.asarray(times, dtype=float)[:, None] - self.t_c
        S, C, _ = self._basis(np.clip(d, 0.0, self.hold))
        pos = self.phi + S * self.phi_dot + C * self.phi_ddot
        Sv, _, c = self._basis(np.maximum(d, 0.0))
        vel = np.where(d >= self.hold, 0.0, c * self.phi_dot + Sv * self.phi_ddot)
        return pos, vel


class BlendedReference:
    r"""
    Switch from one reference to another with position and velocity continuous.

    At the switch time :math:`t_s` the new reference ``new`` and the old one
    differ by :math:`\Delta p, \Delta v`; over the blend time :math:`T_b`
    the difference is faded out with the cubic Hermite basis
    (:math:`\sigma = (t - t_s)/T_b`)

    .. math::

        r(t) = r_{new}(t) + h_{00}(\sigma)\Delta p + T_b h_{10}(\sigma)\Delta v,
        \quad h_{00} = 2\sigma^3 - 3\sigma^2 + 1,\; h_{10} = \sigma^3 - 2\sigma^2 + \sigma,

    and the velocity is its exact derivative, so that a prescribed shape
    stays consistent with its own rate (the thrust term of (2.6),
    :math:`A(\vartheta)^\top\dot\vartheta`, then integrates the path that is
    actually followed, without the jumps of a piecewise extrapolation).
    """

    def __init__(self, new, old, t_s, blend):
        self.new = new
        self.t_s = float(t_s)
        self.blend = max(float(blend), 1e-12)
        self.dp = old.position(t_s) - new.position(t_s)
        self.dv = old.velocity(t_s) - new.velocity(t_s)
        self.u_ff = new.u_ff

    def position(self, t):
        """Return the reference position at ``t``."""
        s = (t - self.t_s) / self.blend
        if s >= 1.0:
            return self.new.position(t)
        s = max(s, 0.0)
        return (self.new.position(t) + (2 * s ** 3 - 3 * s ** 2 + 1) * self.dp
                + (self.blend * (s ** 3 - 2 * s ** 2 + s)) * self.dv)

    def velocity(self, t):
        """Return the reference velocity at ``t`` (the derivative of :meth:`position`)."""
        s = (t - self.t_s) / self.blend
        if s >= 1.0:
            return self.new.velocity(t)
        s = max(s, 0.0)
        return (self.new.velocity(t) + ((6 * s ** 2 - 6 * s) / self.blend) * self.dp
                + (3 * s ** 2 - 4 * s + 1) * self.dv)

    def stopped(self, t):
        """Return a reference held at the position at ``t``, with no feedforward."""
        return HeldReference(self.position(t), None, t, 0.0, None)

    def feedforward(self, times):
        """Return the feedforward at ``times``: the new reference's."""
        return sample_feedforward(self.new, times)

    def sample(self, times):
        """Return ``(positions, velocities)``, (T, l) each, at the times ``times`` (T,)."""
        times = np.asarray(times, dtype=float)
        pos, vel = sample_reference(self.new, times)
        s = (times - self.t_s) / self.blend
        if s[0] >= 1.0 and np.all(s >= 1.0):
            return pos, vel
        # Hermite basis in Horner form; s >= 1 rows get zero weights (the blend is over).
        on = s < 1.0
        s = np.where(on, np.maximum(s, 0.0), 1.0)
        b = self.blend
        h = np.empty((4, s.size))
        h[0] = (2.0 * s - 3.0) * s * s + 1.0          # h00
        h[1] = b * ((s - 2.0) * s + 1.0) * s          # T_b h10
        h[2] = (6.0 * s - 6.0) * s / b                # h00'
        h[3] = (3.0 * s - 4.0) * s + 1.0              # T_b h10' / T_b
        h[:, ~on] = 0.0
        dpdv = np.stack((self.dp, self.dv))
        pos += h[:2].T @ dpdv
        vel += h[2:].T @ dpdv
        return pos, vel


class CrossFade:
    r"""
    Fade from the reference ``old`` into ``new``: :math:`r = r_o + \alpha(r_n - r_o)`.

    With :math:`\sigma = (t - t_s)/T` clipped to [0, 1] and the smoothstep
    :math:`\alpha = 3\sigma^2 - 2\sigma^3` (:math:`\alpha' = 0` at both
    ends), position and velocity are continuous at :math:`t_s` and
    :math:`t_s + T`, the velocity

    .. math::

        \dot r = \dot r_o + \alpha(\dot r_n - \dot r_o) + \dot\alpha (r_n - r_o),
        \qquad |\dot\alpha| \le \tfrac{3}{2T},

    is the exact derivative of the position, and every joint of the
    reference stays between the two references at every instant (a convex
    combination): joining a fast stream from rest never carries the
    reference beyond the stream's own range, whatever the stream's frequency
    (an offset faded out beneath the moving stream adds to it, up to twice
    its amplitude half a period into the blend).
    """

    def __init__(self, new, old, t_s, blend):
        self.new, self.old = new, old
        self.t_s = float(t_s)
        self.blend = max(float(blend), 1e-12)
        self.u_ff = new.u_ff

    @property
    def end(self):
        """Return the time the fade is complete."""
        return self.t_s + self.blend

    def _alpha(self, t):
        s = np.clip((np.asarray(t, dtype=float) - self.t_s) / self.blend, 0.0, 1.0)
        on = (s > 0.0) & (s < 1.0)
        return (3.0 - 2.0 * s) * s * s, np.where(on, 6.0 * s * (1.0 - s) / self.blend, 0.0)

    def position(self, t):
        """Return the reference position at ``t``."""
        if t >= self.t_s + self.blend:
            return self.new.position(t)
        a, _ = self._alpha(t)
        p_old = self.old.position(t)
        return p_old + a * (self.new.position(t) - p_old)

    def velocity(self, t):
        """Return the reference velocity at ``t`` (the derivative of :meth:`position`)."""
        if t >= self.t_s + self.blend:
            return self.new.velocity(t)
        a, da = self._alpha(t)
        p_old, v_old = self.old.position(t), self.old.velocity(t)
        return (v_old + a * (self.new.velocity(t) - v_old)
                + da * (self.new.position(t) - p_old))

    def stopped(self, t):
        """Return a reference held at the position at ``t``, with no feedforward."""
        return HeldReference(self.position(t), None, t, 0.0, None)

    def feedforward(self, times):
        """Return the feedforward at ``times``: the new reference's."""
        return sample_feedforward(self.new, times)

    def sample(self, times):
        """Return ``(positions, velocities)``, (T, l) each, at the times ``times`` (T,)."""
        times = np.asarray(times, dtype=float)
        pos, vel = sample_reference(self.new, times)
        if times[0] >= self.end and np.all(times >= self.end):
            return pos, vel
        p_old, v_old = sample_reference(self.old, times)
        a, da = self._alpha(times)
        a, da = a[:, None], da[:, None]
        gap = pos - p_old
        return p_old + a * gap, v_old + a * (vel - v_old) + da * gap


class SplicedReference:
    r"""
    Follow ``old`` until :math:`t_a`, then join the command ``new`` at its own time :math:`t_c`.

    On :math:`[t_a, t_c]` the reference is the cubic Hermite segment
    (:math:`\sigma = (t - t_a)/T`, :math:`T = t_c - t_a`)

    .. math::

        r(t) = h_{00}(\sigma) p_a + T h_{10}(\sigma) v_a + h_{01}(\sigma) \phi_c
        + T h_{11}(\sigma) \dot\phi_c,

    :math:`h_{01} = 3\sigma^2 - 2\sigma^3`, :math:`h_{11} = \sigma^3 - \sigma^2`,
    from the position and velocity :math:`p_a, v_a` of ``old`` at :math:`t_a`
    to those of the command, ``new`` (a :class:`HeldReference` valid from its
    ``t_c``) from :math:`t_c` on: position and velocity continuous, the
    velocity the exact derivative.  Between two commands of a harmonic stream
    (:math:`\omega T \le \pi/2`) the segment is the stream up to
    :math:`(\omega T)^4 A/384`, so a command placed ahead of the integrator
    (which lags its pacing and steps through the command times later) is
    followed at its own time instead of being moved, with a jump, to the
    integrator's time.  ``old`` is evaluated only before :math:`t_a`.  No
    reference is evaluated before the integrator's time ``now``, so a new
    splice cuts the chain below its first link that starts at or before
    ``now`` (:func:`_drop_history`): a chain is as long as the commands ahead
    of the integrator, however long the integrator lags.  Sampling walks the
    chain down (plain attribute reads) to the links the times reach and
    evaluates only those, so its cost does not grow with the chain.
    """

    def __init__(self, new, old, t_a, now):
        self.new = new
        self.t_a = float(t_a)
        self.t_c = float(new.t_c)
        self.span = max(self.t_c - self.t_a, 1e-12)
        self.p_a = np.array(old.position(self.t_a), dtype=float)
        self.v_a = np.array(old.velocity(self.t_a), dtype=float)
        self.old = None
        if self.t_a > now:
            self.old = old
            _drop_history(old, now)
        self.u_ff = new.u_ff
        u_a = sample_feedforward(old, np.array([self.t_a]))
        self.u_a = self.u_ff if u_a is None or self.u_ff is None else np.reshape(
            u_a, (-1, self.u_ff.size))[-1]

    def _reached(self, times):
        """Return the link of the chain the latest of ``times`` reaches (or an older reference)."""
        node = self
        latest = float(np.max(times)) if np.size(times) else -np.inf
        while isinstance(node, SplicedReference) and node.old is not None and latest < node.t_a:
            node = node.old
        return node

    def _segment(self, s):
        """Positions and velocities of the Hermite segment at ``s`` (column, in [0, 1])."""
        T = self.span
        s2, s3 = s * s, s * s * s
        pos = ((2 * s3 - 3 * s2 + 1) * self.p_a + (T * (s3 - 2 * s2 + s)) * self.v_a
               + (3 * s2 - 2 * s3) * self.new.phi + (T * (s3 - s2)) * self.new.phi_dot)
        vel = ((6 * s2 - 6 * s) / T * (self.p_a - self.new.phi)
               + (3 * s2 - 4 * s + 1) * self.v_a + (3 * s2 - 2 * s) * self.new.phi_dot)
        return pos, vel

    def position(self, t):
        """Return the reference position at ``t``."""
        return self.sample(np.array([float(t)]))[0][0]

    def velocity(self, t):
        """Return the reference velocity at ``t`` (the derivative of :meth:`position`)."""
        return self.sample(np.array([float(t)]))[1][0]

    def stopped(self, t):
        """Return a reference held at the position at ``t``, with no feedforward."""
        return HeldReference(self.position(t), None, t, 0.0, None)

    def feedforward(self, times):
        """
        Return each command's feedforward from its own time on, (T, l) at ``times``, or None.

        The command's ``u_ff`` from :math:`t_c` on, the one in force at
        :math:`t_a` across the segment, ``old``'s before :math:`t_a`.
        """
        if self.u_ff is None:
            return None
        times = np.asarray(times, dtype=float)
        node = self._reached(times)
        if node is not self:
            return sample_feedforward(node, times)
        out = np.empty((times.size, self.u_ff.size))
        out[:] = self.u_ff
        out[times < self.t_c] = self.u_a
        before = times < self.t_a
        if self.old is not None and np.any(before):
            ff = sample_feedforward(self.old, times[before])
            if ff is not None:
                out[before] = ff
        return out

    def sample(self, times):
        """Return ``(positions, velocities)``, (T, l) each, at the times ``times`` (T,)."""
        times = np.asarray(times, dtype=float)
        node = self._reached(times)
        if node is not self:
            return sample_reference(node, times)
        pos, vel = sample_reference(self.new, times)
        on = times < self.t_c
        if not np.any(on):
            return pos, vel
        s = np.clip((times[on] - self.t_a) / self.span, 0.0, 1.0)[:, None]
        pos[on], vel[on] = self._segment(s)
        before = times < self.t_a
        if self.old is not None and np.any(before):
            pos[before], vel[before] = sample_reference(self.old, times[before])
        return pos, vel


def _drop_history(reference, now):
    """Cut a chain of splices below its first link that starts at or before ``now``."""
    node = reference
    while isinstance(node, SplicedReference) and node.old is not None:
        if node.t_a <= now:
            node.old = None
            return
        node = node.old


def sample_feedforward(reference, times):
    """
    Return the feedforward input of any reference at ``times``: None, (l,) or (T, l).

    ``reference.feedforward(times)`` where it has one (it may change with
    time), else its constant ``u_ff``.
    """
    feedforward = getattr(reference, 'feedforward', None)
    if callable(feedforward):
        return feedforward(np.asarray(times, dtype=float))
    return reference.u_ff


def sample_reference(reference, times):
    """Positions and velocities (T, l) of any reference at ``times`` (vectorized if it can)."""
    sample = getattr(reference, 'sample', None)
    if callable(sample):
        pos, vel = sample(times)
        return np.array(pos, dtype=float), np.array(vel, dtype=float)
    pos = np.array([reference.position(t) for t in times], dtype=float)
    vel = np.array([reference.velocity(t) for t in times], dtype=float)
    return pos, vel
