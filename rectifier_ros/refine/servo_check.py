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

"""
A gait's speed on the nonlinear plant behind a PD joint servo, as the plant node runs it.

An independent check of the joint-prescribed periodic motion (:mod:`.collocation`):
the full plant (2.3) in torque mode, integrated by RK4 from the gait's shape
at rest, with ``u = Kp (phi_r - B^T theta) + Kd (phi_dot_r - B^T theta_dot)``
and the gains of :func:`~rectifier_ros.core.simulate.servo_gains` (plant_sim's
shape mode for a link chain), optionally plus the gait's torque as feedforward.
As the bandwidth grows the joints follow the reference exactly and the speed
tends to the collocation's.
"""

import numpy as np

from ..core.servo import JointServo, servo_gains
from ..core.stability import rk4_step_limit
from ..core.stepper import PlantStepper, SimulationDivergedError


class _FeedforwardServo(JointServo):
    """The servo plus the gait's torque ``u(t)`` as feedforward (plant_sim's ``effort``)."""

    def __init__(self, B, kp, kd, n, reference, gait):
        super().__init__(B, kp, kd, n, reference)
        self.gait = gait

    def affine(self, times, size):
        """Return ``(U, G)`` of :meth:`JointServo.affine` with ``u(t)`` added to ``U``."""
        U, G = super().affine(times, size)
        return U + self.gait.sample(np.asarray(times, dtype=float))['u'], G

    def __call__(self, t, x):
        """Return the servo input plus the feedforward at ``t``."""
        return super().__call__(t, x) + self.gait.sample(t)['u']


class GaitReference:
    """The joint angles of a :class:`~rectifier_ros.core.gait.Gait` as a servo reference."""

    u_ff = None

    def __init__(self, gait):
        self.gait = gait

    def position(self, t):
        """Return the joint angles at ``t``."""
        return self.gait.sample(t)['phi']

    def velocity(self, t):
        """Return the joint rates at ``t``."""
        return self.gait.sample(t)['phi_dot']

    def sample(self, times):
        """Return ``(positions, velocities)`` at ``times``."""
        s = self.gait.sample(np.asarray(times, dtype=float))
        return s['phi'], s['phi_dot']


def servo_speed(plant, model, gait, bandwidth=200.0, feedforward=False, settle=1.5,
                average=0.5):
    """
    Return the speed of ``gait`` behind the servo, along its heading, after ``settle`` s.

    The speed is the length of the displacement over the whole periods of the last
    ``average`` s (at least one) divided by their time, signed by its x component
    (the start leaves the body turned by a few degrees; the slowest transient of the
    leech decays in ~0.1 s).  ``model`` is the bilinear model whose ``J`` and ``D``
    set the gains.  ``feedforward``: add the gait's input ``u(t) = Re[u_hat
    e^{j omega t}]``, as plant_sim does with the ``effort`` of the commands (its
    ``servo_feedforward``).  The RK4 step divides the period into a whole number of steps,
    at most a quarter of the closed loop's stability limit at the start
    (:func:`rk4_step_limit`) and ``period / 200``; a run that diverges (the limit is
    local) is repeated with half the step, up to three times.
    """
    kp, kd = servo_gains(model.J, plant.B, model.D, bandwidth)
    ref = GaitReference(gait)
    servo = (_FeedforwardServo(plant.B, kp, kd, plant.n, ref, gait) if feedforward
             else JointServo(plant.B, kp, kd, plant.n, ref))
    s0 = gait.sample(0.0)
    x0 = plant.initial_state(theta=s0['theta'], theta_dot=s0['theta_dot'])
    limit = rk4_step_limit(plant, 'torque', x=x0, control=servo)
    steps = int(np.ceil(gait.period / min(0.25 * limit, gait.period / 200)))
    last = max(1, int(np.ceil(average / gait.period)))
    periods = int(np.ceil(settle / gait.period)) + last
    for attempt in range(4):
        try:
            w = _run(plant, servo, x0, gait.period / steps, steps, periods)
            break
        except SimulationDivergedError:
            if attempt == 3:
                raise
            steps *= 2
    d = w[-1] - w[-1 - last]
    return float(np.copysign(np.linalg.norm(d), d[0]) / (last * gait.period))


def _run(plant, servo, x0, dt, steps, periods):
    """Return the positions ``w`` at the start of every period."""
    stepper = PlantStepper(plant, dt, 'torque', x0=x0)
    w = [stepper.w]
    for _ in range(periods):
        stepper.step(control=servo, n=steps)
        w.append(stepper.w)
    return w
