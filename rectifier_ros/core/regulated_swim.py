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
A CPG driving a body-frame plant's joints, with the twist regulator in the loop (no ROS).

The deterministic, simulated-time counterpart of oscillator -> plant_sim ->
odom -> oscillator: every ``tick`` the CPG's output is sampled at the RK4
stages of the plant's steps (:meth:`CPG.preview`) and prescribes the joints
of a :class:`~rectifier_ros.models.link_chain.BodyFramePlant` (shape mode: the
heading and the centre of mass move by the nonlinear dynamics, as behind the
plant node's stiff joint servo); then the CPG advances.  The world pose of
the centre of mass is the trapezoidal integral of :math:`R(\psi)v_b` over the
plant's steps.  ``base_link`` is the body frame turned by ``alpha`` about z
(:math:`\pi` for the leech, whose model axis points head to tail): yaw
:math:`\psi + \alpha`, forward speed the body velocity turned by
:math:`-\alpha`.  Every ``odom_interval`` the pose goes to the
:class:`~rectifier_ros.core.cpg_regulation.CPGRegulation` (unless the
caller's ``odom`` predicate drops it) and its trims go to the CPG at once.
"""

import math

import numpy as np

from .stepper import PlantStepper


class RegulatedSwim:
    """
    The loop of the module docstring.

    Parameters
    ----------
    plant : BodyFramePlant
    cpg : CPG
        Set up with its gait and started.
    regulation : CPGRegulation or None
        None: open loop (the CPG's trims stay as they are).
    alpha : float
        Angle of base_link's +x in the body axes (rad).
    dt, tick, odom_interval : float
        Plant step, CPG tick and odometry interval (s); ``tick`` and
        ``odom_interval`` are whole multiples of ``dt``.

    """

    def __init__(self, plant, cpg, regulation=None, alpha=math.pi, dt=1e-3, tick=5e-3,
                 odom_interval=5e-3):
        """Start at the CPG's output, at rest, at the origin, heading 0."""
        self.plant, self.cpg, self.regulation = plant, cpg, regulation
        self.alpha = float(alpha)
        self.sub = max(1, int(round(tick / dt)))
        self.dt = tick / self.sub
        self.odom_every = max(1, int(round(odom_interval / tick)))
        x0 = plant.initial_state()
        n = plant.n
        start = cpg.preview([0.0])
        x0[:n], x0[n:2 * n] = start.position[0], start.velocity[0]
        self.stepper = PlantStepper(plant, self.dt, 'shape', x0)
        self.rho = plant.frame.yaw_radius
        self.time = 0.0
        self.xy = np.zeros(2)
        self._ticks = 0
        self.log = []

    def pose(self):
        """Return base_link's ``(x, y, yaw, forward speed, yaw rate)`` now."""
        n = self.plant.n
        x = self.stepper._x
        psi = x[2 * n + 2] / self.rho
        _, psi_dot, _ = self.plant._unpack(x[:n], x[n:2 * n], x[2 * n + 3:])
        vb = x[2 * n + 3:2 * n + 5]
        c, s = math.cos(self.alpha), math.sin(self.alpha)
        forward = c * vb[0] + s * vb[1]
        return self.xy[0], self.xy[1], psi + self.alpha, forward, float(psi_dot)

    def _velocity_world(self):
        n = self.plant.n
        x = self.stepper._x
        psi = x[2 * n + 2] / self.rho
        return (x[2 * n + 3] + 1j * x[2 * n + 4]) * complex(math.cos(psi), math.sin(psi))

    def run(self, duration, odom=None, on_tick=None):
        """
        Advance by ``duration`` (s); ``odom(t)`` False drops that pose.

        ``on_tick(self)`` is called after each tick.

        Appends ``(t, x, y, yaw, forward speed, yaw rate, factor, curvature)``
        per odometry interval to :attr:`log`.
        """
        cpg, sub, h = self.cpg, self.sub, self.dt
        offsets = np.arange(2 * sub + 1) * (0.5 * h)
        end = self.time + duration - 0.5 * h
        while self.time < end:
            out = cpg.preview(offsets)
            pos, vel = out.position, out.velocity
            for j in range(sub):
                v0 = self._velocity_world()
                a = 2 * j
                self.stepper._shape_staged((pos[a], vel[a]), (pos[a + 1], vel[a + 1]),
                                           (pos[a + 2], vel[a + 2]))
                dz = 0.5 * (v0 + self._velocity_world()) * h
                self.xy += (dz.real, dz.imag)
            cpg.step(sub * h)
            self.time = self.stepper.t
            self._ticks += 1
            if on_tick is not None:
                on_tick(self)
            if self._ticks % self.odom_every:
                continue
            x, y, yaw, forward, rate = self.pose()
            reg = self.regulation
            factor, kappa = (reg.played(cpg) if reg is not None
                             else (cpg.regulation[0], math.nan))
            self.log.append((self.time, x, y, yaw, forward, rate, factor, kappa))
            if reg is None or (odom is not None and not odom(self.time)):
                if reg is not None:
                    self._apply(reg.update(cpg, self.time))
                continue
            reg.on_odometry(cpg, self.time, x, y, yaw)
            self._apply(reg.update(cpg, self.time))
        return self

    def _apply(self, trims):
        if trims is not None:
            self.cpg.set_regulation(*trims)

    def period_averages(self, t0, t1, period):
        """Mean forward speed and yaw rate over whole periods of ``[t0, t1]`` (from the log)."""
        arr = np.asarray(self.log)
        k = max(1, int((t1 - t0) / period + 1e-9))
        edges = t0 + period * np.arange(k + 1)
        x = np.interp(edges, arr[:, 0], arr[:, 1])
        y = np.interp(edges, arr[:, 0], arr[:, 2])
        yaw = np.interp(edges, arr[:, 0], arr[:, 3])
        dpsi = np.diff(yaw)
        psi_m = 0.5 * (yaw[1:] + yaw[:-1])
        sinc = np.where(np.abs(dpsi) > 1e-9, np.sin(dpsi / 2) / (dpsi / 2 + 1e-300), 1.0)
        speed = (np.cos(psi_m) * np.diff(x) + np.sin(psi_m) * np.diff(y)) / (period * sinc)
        return speed, dpsi / period
