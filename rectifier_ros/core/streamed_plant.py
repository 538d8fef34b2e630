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
A plant driven by a command stream, stepped so that it stays finite (no ROS).

:class:`StreamedPlant` is what the plant node integrates: a
:class:`~rectifier_ros.core.stepper.PlantStepper`, the
:class:`~rectifier_ros.core.command_stream.CommandStream` that turns the
commands into a reference or an input, and (shape mode with fewer
actuators than shape variables) the :class:`~rectifier_ros.core.servo.JointServo`
that follows that reference in torque mode.

The explicit RK4 step is stable while :math:`h\,|\lambda| \lesssim 2.5` for
every eigenvalue of the closed-loop Jacobian. For a nonlinear plant those
eigenvalues depend on the state: a link chain curled by a fast, large stroke
has a closed-loop spectral radius many times that at rest (leech, servo at
200 rad/s: 240 1/s at rest, ~4000 1/s with its joints curled to 1.4 rad), so
a step size chosen at rest is unstable there. Each chunk of steps (at most
``chunk_steps``) is therefore divided into substeps from the spectral radius
:math:`\rho` at its start
(:func:`~rectifier_ros.core.stability.spectral_radius`, warm-started power
iteration; the closed loop's, so the servo gains are in it) and from the
stream's frequency :math:`\omega`, ``substeps = max(ceil(dt rho /
TARGET_STEP_RADIUS), ceil(dt omega / MAX_PHASE_PER_SUBSTEP))``; after the
chunk :math:`\rho` is estimated again (at once if the chunk ran within a
quarter of ``ACCEPT_STEP_RADIUS``, else every ``ESTIMATE_INTERVAL`` or when
the shape's speed has grown), and a chunk that ended beyond
``ACCEPT_STEP_RADIUS`` or non-finite is taken again from its start with more
substeps (up to ``max_substeps``). A chunk that is non-finite even then is
dropped: the plant returns to the state at its start (the last finite state)
at rest, holds that shape, engages the stream again (:attr:`recoveries`) and
steps on; should that fail too, from the nominal posture at rest.
"""

import math

import numpy as np

from .stability import spectral_radius
from .stepper import SimulationDivergedError

#: ``dt / substeps * rho`` aimed at when the substeps of a chunk are chosen.
TARGET_STEP_RADIUS = 1.0
#: A chunk whose ``dt / substeps * rho`` at its end exceeds this is taken again.
ACCEPT_STEP_RADIUS = 2.0
#: Most substeps per step.
MAX_SUBSTEPS = 64
#: Most phase (rad) of the command stream's frequency per substep (accuracy).
MAX_PHASE_PER_SUBSTEP = 0.2
#: The spectral radius is estimated again after at most this much integrator time (s) ...
ESTIMATE_INTERVAL = 0.05
#: ... or once the largest shape velocity has grown by this factor since the estimate.
ESTIMATE_VELOCITY_GROWTH = 1.25


class StreamedPlant:
    """
    A plant under a command stream: reference or input, servo, sub-stepped RK4 steps.

    Parameters
    ----------
    stepper : PlantStepper
        The integrator (shape mode: the shape prescribed as ``theta = b_inv_t phi``).
    commands : CommandStream
        The commands' reference (shape mode) or input (torque mode).
    servo : JointServo, optional
        Torque-mode feedback following the commands' reference.
    b_inv_t : (n, l) array_like, optional
        Shape mode with the shape prescribed: ``B^-T``.
    adaptive : bool
        Choose the substeps of every chunk from the spectral radius (torque
        mode); False keeps one RK4 step per step.
    chunk_steps : int
        Most steps of one chunk.
    max_substeps : int
        Most substeps per step.
    on_timeout : callable, optional
        Called (no arguments) when the command stream times out.
    on_recovery : callable, optional
        Called with a message when a non-finite chunk was dropped.

    """

    def __init__(self, stepper, commands, servo=None, b_inv_t=None, adaptive=True,
                 chunk_steps=10, max_substeps=MAX_SUBSTEPS, on_timeout=None,
                 on_recovery=None):
        self.stepper, self.commands, self.servo = stepper, commands, servo
        self.b_inv_t = None if b_inv_t is None else np.asarray(b_inv_t, dtype=float)
        self.adaptive = bool(adaptive) and stepper.mode == 'torque'
        self.chunk_steps = max(1, int(chunk_steps))
        self.max_substeps = max(1, int(max_substeps))
        self.on_timeout, self.on_recovery = on_timeout, on_recovery
        self.recoveries = 0
        self.last_recovery = ''
        self.retries = 0
        self.substeps_max = 1
        self._forget_estimate()
        self._sync()

    # -- commands ---------------------------------------------------------------------
    def _sync(self):
        if self.servo is not None:
            self.servo.reference = self.commands.reference

    def command(self, stamp_ns, position=None, velocity=None, effort=None):
        """Take in a command arriving now (see :meth:`CommandStream.command`)."""
        out = self.commands.command(self.stepper.t, stamp_ns, position, velocity, effort)
        self._sync()
        return out

    def clear(self, rest=None):
        """Forget every command and hold ``rest`` (see :meth:`CommandStream.clear`)."""
        self.commands.clear(rest)
        self._sync()

    def reset(self, x0=None):
        """Return the plant to ``x0`` (default: nominal posture at rest) at t = 0, no commands."""
        self.stepper.reset(x0)
        self.clear()
        self._forget_estimate()

    @property
    def spectral_radius_last(self):
        """Return the last closed-loop spectral radius estimate (1/s; 0 before the first)."""
        return 0.0 if self._rho is None else float(self._rho)

    def _forget_estimate(self):
        self._rho, self._v = None, None
        self._rho_t = -math.inf
        self._rho_speed = 0.0

    # -- stepping ---------------------------------------------------------------------
    def advance(self, steps):
        """Integrate ``steps`` steps, switching at the command timeout instant."""
        commands, stepper = self.commands, self.stepper
        while steps > 0:
            k = commands.steps_before_timeout(stepper.t, steps)
            if k == 0:
                commands.expire(stepper.t)
                self._sync()
                if self.on_timeout is not None:
                    self.on_timeout()
                continue
            k = min(k, self.chunk_steps)
            self._chunk(k)
            steps -= k

    def _step(self, k):
        stepper, commands = self.stepper, self.commands
        if self.b_inv_t is not None:
            ref, bit = commands.reference, self.b_inv_t
            stepper.step(theta=lambda t: bit @ ref.position(t),
                         theta_dot=lambda t: bit @ ref.velocity(t), n=k)
        elif self.servo is not None:
            stepper.step(control=self.servo, n=k)
        else:
            stepper.step(u=commands.u, n=k)

    def _closed_loop(self):
        """Return the right-hand side ``f(x)`` of the closed loop at the current time."""
        plant, t, servo, u = self.stepper.plant, self.stepper.t, self.servo, self.commands.u
        if servo is not None:
            return lambda x: plant.rhs_torque(t, x, servo(t, x))
        u = np.zeros(plant.n_actuators) if u is None else u
        return lambda x: plant.rhs_torque(t, x, u)

    def spectral_radius(self, force=False):
        """Return the closed-loop spectral radius estimate at the current state (1/s)."""
        stepper = self.stepper
        speed = float(np.max(np.abs(stepper.theta_dot), initial=0.0))
        due = (self._rho is None or force or stepper.t - self._rho_t >= ESTIMATE_INTERVAL
               or speed > ESTIMATE_VELOCITY_GROWTH * max(self._rho_speed, 1e-9))
        if due:
            with np.errstate(over='ignore', invalid='ignore'):
                rho, self._v = spectral_radius(self._closed_loop(), stepper.x, v=self._v)
            self._rho, self._rho_t, self._rho_speed = rho, stepper.t, speed
        return self._rho

    def _substeps_for(self, rho):
        """Substeps for stability (``dt rho``) and accuracy (the stream's phase per step)."""
        if not math.isfinite(rho):
            return self.max_substeps
        dt = self.stepper.dt
        need = max(math.ceil(dt * rho / TARGET_STEP_RADIUS - 1e-9),
                   math.ceil(dt * self.commands.frequency / MAX_PHASE_PER_SUBSTEP - 1e-9))
        return min(max(need, 1), self.max_substeps)

    def _chunk(self, k):
        """Take ``k`` steps; a chunk that stays non-finite is dropped and stepping resumes."""
        for fallback in ('the last finite state, at rest', 'the nominal posture, at rest'):
            exc = self._integrate(k)
            if exc is None:
                return
            self._recover(fallback, exc)
        self._integrate(k)      # a plant non-finite even at rest: leave it there this chunk

    def _integrate(self, k):
        """Take ``k`` steps in adaptive substeps; None, or the error of a dropped chunk."""
        stepper = self.stepper
        start = stepper.snapshot()
        m = self._substeps_for(self.spectral_radius()) if self.adaptive else 1
        while True:
            stepper.substeps = m
            try:
                self._step(k)
            except SimulationDivergedError as exc:
                stepper.restore(start)
                self._forget_estimate()
                if not self.adaptive or m >= self.max_substeps:
                    return exc
                self.retries += 1
                m = min(4 * m, self.max_substeps)
                continue
            if not self.adaptive:
                return None
            # Estimated again at once when the chunk ran near the limit; otherwise when due
            # (ESTIMATE_INTERVAL, or the shape's speed grew by ESTIMATE_VELOCITY_GROWTH).
            near = stepper.dt / m * (self._rho or 0.0) > 0.25 * ACCEPT_STEP_RADIUS
            rho = self.spectral_radius(force=near)
            if stepper.dt / m * rho > ACCEPT_STEP_RADIUS and m < self.max_substeps:
                stepper.restore(start)
                self.retries += 1
                m = min(max(2 * m, self._substeps_for(rho)), self.max_substeps)
                continue
            self.substeps_max = max(self.substeps_max, m)
            return None

    def _recover(self, fallback, exc):
        """After a dropped chunk: go to ``fallback``, hold that shape, say so."""
        stepper = self.stepper
        x, k, u = stepper.snapshot()
        n = stepper.plant.n
        if fallback.startswith('the nominal'):
            x = stepper.plant.initial_state()
        else:
            x[n:2 * n] = 0.0              # the shape's velocities: the plant at rest there
        stepper.restore((x, k, np.zeros_like(u)))
        self.commands.hold(stepper.plant.B.T @ stepper.theta)
        self._sync()
        self._forget_estimate()
        self.recoveries += 1
        self.last_recovery = (f'{exc} (in up to {self.max_substeps} substeps per step): the '
                              f'plant returned to {fallback} (t = {stepper.t:.6g} s), holds '
                              'that shape and engages the command stream again')
        if self.on_recovery is not None:
            self.on_recovery(self.last_recovery)
