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
Sub-stepped RK4 steps, the spectral radius estimate and StreamedPlant (no ROS).

A scalar plant whose damping grows with its speed, theta'' = -k theta - (d0 + d1
theta'^2) theta' + u (dissipative: its exact motion stays bounded), has the Jacobian
entry -(d0 + 3 d1 theta'^2): stiff while it moves fast, mild at rest, as a link chain
is when a fast stroke curls it.
"""

import math

import numpy as np
import pytest
from rectifier_ros.core.command_stream import CommandStream
from rectifier_ros.core.model import BilinearRectifier
from rectifier_ros.core.plant import BilinearPlant, Plant
from rectifier_ros.core.reference import HeldReference
from rectifier_ros.core.servo import JointServo, servo_gains
from rectifier_ros.core.stability import spectral_radius
from rectifier_ros.core.stepper import PlantStepper, SimulationDivergedError
from rectifier_ros.core.streamed_plant import StreamedPlant


class SpeedDamped(Plant):
    """theta'' = -k theta - (d0 + d1 theta'^2) theta' + u; v' = -v + theta' (n = p = l = 1)."""

    def __init__(self, k=100.0, d0=10.0, d1=1.0, blow_up_at=math.inf):
        self.n = self.p = self.n_actuators = 1
        self.eta = np.zeros(1)
        self.B = np.eye(1)
        self.k, self.d0, self.d1, self.blow_up_at = k, d0, d1, blow_up_at

    def accelerations(self, theta, theta_dot, v, u):
        if abs(theta[0]) > self.blow_up_at:
            return np.array([np.nan]), np.array([np.nan])
        acc = -self.k * theta - (self.d0 + self.d1 * theta_dot ** 2) * theta_dot + u
        return acc, self.velocity_rate(theta, theta_dot, v)

    def velocity_rate(self, theta, theta_dot, v):
        return -v + theta_dot


def chain():
    B = np.array([[1.0, 0.0], [-1.0, 1.0], [0.0, -1.0]])
    lam = np.array([[0.0, 0.4, 0.1], [-0.4, 0.0, 0.4], [-0.1, -0.4, 0.0]])
    return BilinearRectifier(J=0.01 * np.eye(3), D=np.eye(3), K=np.zeros((3, 3)), B=B,
                             Lambda=lam[None], Q0=[[1.0]], m=0.5)


@pytest.mark.parametrize('compiled', [False, True], ids=['numpy', 'kernel'])
def test_substeps_are_finer_steps_on_the_same_grid(compiled):
    # m substeps of dt / m per step are m n RK4 steps of dt / m (to rounding, 1e-12), with
    # the time and step count on the grid of dt; held, u(t) and servo inputs.
    model = chain()
    plant = BilinearPlant(model)
    kp, kd = servo_gains(model.J, plant.B, model.D, 200.0)
    ref = HeldReference([0.2, -0.1], [3.0, 1.0], 0.0, 1.0)
    x0 = plant.initial_state(theta_dot=[1.0, 0.0, -1.0])
    for kind in ('held', 'callable', 'servo'):
        coarse = PlantStepper(plant, 2e-3, x0=x0, compiled=compiled)
        fine = PlantStepper(plant, 5e-4, x0=x0, compiled=compiled)
        coarse.substeps = 4
        if kind == 'held':
            coarse.step(u=[0.1, -0.2], n=25)
            fine.step(u=[0.1, -0.2], n=100)
        elif kind == 'callable':
            coarse.step(u=lambda t: np.array([math.sin(9 * t), 0.0]), n=25)
            fine.step(u=lambda t: np.array([math.sin(9 * t), 0.0]), n=100)
        else:
            coarse.step(control=JointServo(plant.B, kp, kd, plant.n, ref), n=25)
            fine.step(control=JointServo(plant.B, kp, kd, plant.n, ref), n=100)
        np.testing.assert_allclose(coarse.x, fine.x, rtol=0, atol=1e-12)
        np.testing.assert_allclose(coarse.u, fine.u, rtol=0, atol=1e-12)
        assert coarse.steps == 25 and coarse.t == pytest.approx(0.05, abs=1e-15)


def test_a_non_finite_substep_keeps_the_last_whole_step():
    plant = SpeedDamped(blow_up_at=0.05)
    st = PlantStepper(plant, 1e-3, x0=plant.initial_state(theta_dot=[1.0]))
    st.substeps = 3
    with pytest.raises(SimulationDivergedError, match='substeps'):
        st.step(n=200)
    assert np.all(np.isfinite(st.x)) and abs(st.theta[0]) <= 0.05
    assert st.t == pytest.approx(st.steps * 1e-3)


def test_spectral_radius_converges_warm_started():
    # A linear field with eigenvalues -1000, -10 +- 50j, -1: rho -> 1000 (power iteration
    # on a dominant real eigenvalue converges like (51 / 1000)^k).
    rng = np.random.default_rng(1)
    Q = np.linalg.qr(rng.normal(size=(4, 4)))[0]
    lam = np.array([[-1000.0, 0, 0, 0], [0, -10.0, 50.0, 0], [0, -50.0, -10.0, 0],
                    [0, 0, 0, -1.0]])
    A = Q @ lam @ Q.T
    v = None
    for _ in range(5):
        rho, v = spectral_radius(lambda x: A @ x, np.ones(4), v=v)
    assert rho == pytest.approx(1000.0, rel=1e-6)
    assert spectral_radius(lambda x: 0 * x, np.ones(4))[0] == 0.0


def run_speed_damped(adaptive, duration=0.5):
    """Hold the speed-damped plant at theta = 0 from theta' = 60 (d1 theta'^2 dt = 3.6)."""
    plant = SpeedDamped()
    kp, kd = np.array([[100.0]]), np.array([[1.0]])
    servo = JointServo(plant.B, kp, kd, 1, HeldReference([0.0]))
    commands = CommandStream([0.0], 1e-3, 0.01, 10.0, 0.1)
    stepper = PlantStepper(plant, 1e-3, x0=plant.initial_state(theta_dot=[60.0]))
    driver = StreamedPlant(stepper, commands, servo, adaptive=adaptive)
    driver.advance(int(round(duration / 1e-3)))
    return driver


def test_substeps_from_the_spectral_radius_keep_a_stiffening_plant_finite():
    # At theta' = 60 the speed term gives |lambda| ~ 3 d1 theta'^2 = 10800 1/s: RK4 at
    # 1 ms is unstable (h |lambda| = 10.8 > 2.8) and, without substeps, non-finite; the
    # plant recovers (last finite state, shape held).  With substeps chosen from the
    # spectral radius (dt rho / m <= 1: ~11 at first, 1 once slow) the motion is the
    # converged one: a 1e-5 s reference solution to 1e-5 (RK4's local error at h rho = 1
    # is ~1e-2 of the fast transient, which decays within milliseconds).
    fixed = run_speed_damped(False)
    assert fixed.recoveries >= 1 and 'non-finite' in fixed.last_recovery
    assert np.all(np.isfinite(fixed.stepper.x))
    adaptive = run_speed_damped(True)
    assert adaptive.recoveries == 0 and adaptive.substeps_max >= 8
    plant = SpeedDamped()
    servo = JointServo(plant.B, np.array([[100.0]]), np.array([[1.0]]), 1,
                       HeldReference([0.0]))
    exact = PlantStepper(plant, 1e-5, x0=plant.initial_state(theta_dot=[60.0]))
    exact.step(control=servo, n=50_000)
    np.testing.assert_allclose(adaptive.stepper.x, exact.x, atol=1e-5)


def test_recovery_returns_to_the_last_finite_state_and_holds_it():
    # A plant whose right-hand side is NaN beyond |theta| = 0.3, driven towards 1 rad: the
    # chunk that crosses is dropped even at the most substeps; the plant is at rest in the
    # shape at its start (finite, within 0.3), the reference holds that shape, time goes
    # on, and the next command's stream is engaged.
    plant = SpeedDamped(d1=0.0, blow_up_at=0.3)
    servo = JointServo(plant.B, np.array([[400.0]]), np.array([[40.0]]), 1,
                       HeldReference([0.0]))
    commands = CommandStream([0.0], 1e-3, 0.01, 10.0, 0.05)
    messages = []
    driver = StreamedPlant(PlantStepper(plant, 1e-3), commands, servo, max_substeps=4,
                           on_recovery=messages.append)
    driver.command(0, position=[1.0], velocity=[0.0])
    driver.advance(300)
    assert driver.recoveries >= 1 and messages and 'last finite state' in messages[0]
    theta = driver.stepper.theta[0]
    assert driver.recoveries == 1 and driver.stepper.t == pytest.approx(0.3)
    assert math.isfinite(theta) and abs(theta) <= 0.3
    held = commands.reference.position(driver.stepper.t)[0]
    assert abs(held) <= 0.3 and not commands.active
    driver.command(0, position=[0.0], velocity=[0.0])
    driver.advance(300)
    assert abs(driver.stepper.theta[0]) < 0.05


def test_a_stream_faster_than_the_plant_follows_is_refused_then_a_slower_one_engaged():
    # max_frequency 100 rad/s, 100 Hz commands: a 150 rad/s stream is refused after its
    # first differenced acceleration (the reference held, the reason given), a 50 rad/s
    # one after it accepted again (below 0.9 of the bound) and engaged from the held shape.
    cs = CommandStream([0.0, 0.0], 1e-3, 0.01, 0.5, 0.2, max_frequency=100.0)
    lag = np.array([0.0, 1.0])

    def send(t, w):
        ref = cs.command(t, 0, position=0.3 * np.cos(w * t + lag),
                         velocity=-0.3 * w * np.sin(w * t + lag))
        return ref
    for k in range(20):
        send(0.01 * k, 150.0)
    assert cs.refusal.startswith('refusing the command stream: its frequency ~')
    assert cs.frequency == pytest.approx(150.0, rel=0.02) and cs.refused == 1
    held = cs.reference.position(0.2)
    np.testing.assert_allclose(cs.reference.position(0.5), held)
    for k in range(20, 100):
        send(0.01 * k, 50.0)
    assert cs.refusal == '' and cs.frequency == pytest.approx(50.0, rel=0.02)
    t = 0.99
    np.testing.assert_allclose(cs.reference.position(t + 0.005),
                               0.3 * np.cos(50.0 * (t + 0.005) + lag), atol=2e-3)
