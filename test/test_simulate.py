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

"""Tests of rectifier_ros.core.{stepper,simulate,reference,servo} (no ROS)."""

import json
import math

import numpy as np
import pytest
from rectifier_ros.core.errors import InvalidArgumentError
from rectifier_ros.core.gait import Gait
from rectifier_ros.core.model import BilinearRectifier
from rectifier_ros.core.plant import BilinearPlant, Plant
from rectifier_ros.core.reference import BlendedReference, CrossFade, HeldReference
from rectifier_ros.core.reference import sample_feedforward, SplicedReference
from rectifier_ros.core.servo import JointServo, servo_gains
from rectifier_ros.core.simulate import simulate
from rectifier_ros.core.stability import rk4_step_limit
from rectifier_ros.core.stepper import PlantStepper, SimulationDivergedError
from scipy.linalg import expm

ROT = np.array([[0.0, 1.0], [-1.0, 0.0]])
OMEGA = 2 * math.pi


class LinearPlant(Plant):
    """
    n = p = l = 1 linear test plant with a closed-form solution.

    theta'' = a (theta - eta) + b theta' + c v + g u,  v' = e (theta - eta) + f theta' + h v.
    """

    def __init__(self, a=-4.0, b=-0.5, c=0.3, g=1.0, e=0.2, f=-0.7, h=-1.5, eta=0.1):
        self.n = self.p = self.n_actuators = 1
        self.eta = np.array([eta])
        self.B = np.eye(1)
        self.k = (a, b, c, g, e, f, h)

    def accelerations(self, theta, theta_dot, v, u):
        a, b, c, g, _, _, _ = self.k
        th = theta - self.eta
        return a * th + b * theta_dot + c * v + g * u, self.velocity_rate(theta, theta_dot, v)

    def velocity_rate(self, theta, theta_dot, v):
        _, _, _, _, e, f, h = self.k
        return e * (theta - self.eta) + f * theta_dot + h * v

    def exact(self, x0, t, forcing):
        """
        Exact state at ``t`` under u = 1 ('const') or u = sin(2 t) ('sin').

        Augmented linear system in z = [theta - eta, theta', w, v, s, q]: s = sin 2t and
        q = cos 2t solve s' = 2q, q' = -2s; u = 1 enters through a constant state.
        """
        a, b, c, g, e, f, h = self.k
        A = np.zeros((6, 6))
        A[0, 1] = 1.0
        A[1, :4] = [a, b, 0.0, c]
        A[2, 3] = 1.0
        A[3, :4] = [e, f, 0.0, h]
        if forcing == 'const':
            A[1, 5] = g                      # q stays 1 with A[5, :] = 0
            z0 = np.r_[x0[0] - self.eta[0], x0[1:], 0.0, 1.0]
        else:
            A[1, 4] = g
            A[4, 5], A[5, 4] = 2.0, -2.0
            z0 = np.r_[x0[0] - self.eta[0], x0[1:], 0.0, 1.0]
        z = expm(A * t) @ z0
        return np.r_[z[0] + self.eta[0], z[1:4]]


def disk_mass(point_mass=0.1, c=1.0, d=0.5, a=0.2, disk_inertia=0.2, k=0.0):
    """
    Build the disk-mass rectifier (3.9) by hand as a BilinearRectifier.

    (3.9) prints the rectifying term of its second line as ``c rho^T S rho``, which is
    identically zero for the skew S; deriving it from (2.6) with A(rho) = L(rho) =
    Lambda_1 rho, Lambda_1 = c S, gives A^T rho_dot = c rho^T S^T rho_dot =
    c rho_dot^T S rho, the form (3.10) uses.  ``k`` adds a tether spring K = k I.
    """
    eye = np.eye(2)
    return BilinearRectifier(J=point_mass * eye, D=(c + d) * eye, K=k * eye, B=eye,
                             Lambda=(c * ROT)[None], Q0=[[a]], Q2=(c * eye)[None, None],
                             m=disk_inertia)


def speed_4_10(model, omega, theta_hat):
    """
    (4.10): v = Re(th* S th) / (th* Q_1 th + 2 a_1), S = j omega (Lam1 - Lam1^T) / 2.

    Derived again from (3.3) with Lemma 6 (<x^T M y> = Re(x_hat^* M y_hat) / 2):
    <theta_dot^T Lam1 theta> = -th* S th / 2 and <a_1 + theta^T Q_1 theta> =
    a_1 + th* Q_1 th / 2, which gives (4.10) as printed.
    """
    S = 1j * omega * model.skew
    num = (theta_hat.conj() @ S @ theta_hat).real
    den = (theta_hat.conj() @ model.Qd @ theta_hat).real + 2 * model.a1
    return float(num / den)


def consistent_gait(model, theta_hat, omega=OMEGA):
    """Gait with theta_hat, its (4.10) speed nu and u_hat = Z(omega, nu) theta_hat (B = I)."""
    nu = speed_4_10(model, omega, theta_hat)
    u_hat = model.impedance(omega, nu) @ theta_hat
    return Gait(omega=omega, u_hat=u_hat, theta_hat=theta_hat, eta=np.zeros(2),
                B=np.eye(2), speed=nu)


CIRCLE = np.array([0.6, -0.6j])      # rho = 0.6 (cos wt, sin wt): counterclockwise
ELLIPSE = np.array([0.8, -0.4j])     # rho = (0.8 cos wt, 0.4 sin wt)


# -- RK4 order of convergence ---------------------------------------------------------
def _final_error(plant, dt, forcing, mode='torque'):
    t_end = 1.0
    x0 = np.array([0.3, -0.2, 0.0, 0.4])
    stepper = PlantStepper(plant, dt, mode, x0=x0)
    steps = int(round(t_end / dt))
    if mode == 'shape':
        # theta(t) prescribed as the exact torque-mode solution under u = sin 2t.
        def th(t):
            return plant.exact(x0, t, 'sin')[:1]

        def thd(t):
            return plant.exact(x0, t, 'sin')[1:2]
        stepper.step(theta=th, theta_dot=thd, n=steps)
    elif forcing == 'const':
        stepper.step(u=[1.0], n=steps)
    else:
        stepper.step(u=lambda t: np.array([math.sin(2 * t)]), n=steps)
    assert stepper.t == pytest.approx(t_end, abs=1e-12)
    return np.max(np.abs(stepper.x - plant.exact(x0, t_end, forcing)))


@pytest.mark.parametrize('forcing,mode', [('const', 'torque'), ('sin', 'torque'),
                                          ('sin', 'shape')])
def test_rk4_is_fourth_order(forcing, mode):
    # Halving dt divides the global error by 2^4: observed order within 0.3 of 4
    # (dt = 0.05, 0.025 are in the asymptotic range for eigenvalues |lambda| ~ 2).
    # A zero-order hold of u(t) or theta(t) over the step would give order 1.
    plant = LinearPlant()
    e1 = _final_error(plant, 0.05, forcing, mode)
    e2 = _final_error(plant, 0.025, forcing, mode)
    order = math.log2(e1 / e2)
    assert 3.7 < order < 4.3, (e1, e2, order)
    assert e2 < 1e-6


def test_shape_mode_values_are_held_at_constant_velocity():
    # Values theta, theta_dot are extrapolated as theta + (t - t0) theta_dot: exactly the
    # callable theta(t) = theta0 + t theta_dot0, so both give the same state (to 1e-14).
    plant = LinearPlant()
    a = PlantStepper(plant, 0.01, 'shape')
    b = PlantStepper(plant, 0.01, 'shape')
    a.step(theta=[0.3], theta_dot=[0.5], n=20)
    b.step(theta=lambda t: np.array([0.3 + 0.5 * t]), theta_dot=lambda t: np.array([0.5]),
           n=20)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-14)
    assert a.theta[0] == pytest.approx(0.3 + 0.5 * 0.2, abs=1e-14)


def test_control_feedback_is_evaluated_at_stages():
    # u = control(t, x) = -k_p (theta - eta): the closed loop is the linear plant with
    # a -> a - g k_p, so the exact solution is that plant's (up to RK4 error ~1e-9).
    kp = 3.0
    plant = LinearPlant()
    closed = LinearPlant(a=plant.k[0] - plant.k[3] * kp, g=0.0)   # g = 0: no forcing
    x0 = np.array([0.3, -0.2, 0.0, 0.4])
    stepper = PlantStepper(plant, 0.01, 'torque', x0=x0)
    stepper.step(control=lambda t, x: -kp * (x[:1] - plant.eta), n=100)
    np.testing.assert_allclose(stepper.x, closed.exact(x0, 1.0, 'const'), rtol=0, atol=1e-8)
    assert stepper.u[0] == pytest.approx(-kp * (stepper.theta[0] - plant.eta[0]), abs=1e-6)


# -- input validation and divergence -------------------------------------------------
def test_bad_inputs_name_the_argument():
    plant = BilinearPlant(disk_mass())
    with pytest.raises(InvalidArgumentError, match='`dt` must be positive'):
        PlantStepper(plant, 0.0)
    with pytest.raises(InvalidArgumentError, match='`mode`'):
        PlantStepper(plant, 1e-3, mode='position')
    with pytest.raises(InvalidArgumentError, match=r'`x0` must have shape \(6,\)'):
        PlantStepper(plant, 1e-3, x0=np.zeros(5))
    stepper = PlantStepper(plant, 1e-3)
    x_before = stepper.x
    with pytest.raises(InvalidArgumentError, match=r'`u` must have shape \(2,\), got \(3,\)'):
        stepper.step(u=[1.0, 2.0, 3.0])
    with pytest.raises(InvalidArgumentError, match='`u` must be finite'):
        stepper.step(u=[1.0, float('nan')])
    with pytest.raises(InvalidArgumentError, match=r'`u\(t\)` must have shape'):
        stepper.step(u=lambda t: np.zeros(3))
    with pytest.raises(InvalidArgumentError, match='shape mode only'):
        stepper.step(theta=[0.0, 0.0])
    with pytest.raises(InvalidArgumentError, match='`n` must be an integer'):
        stepper.step(u=[0.0, 0.0], n=2.5)
    # A rejected call loses nothing: state and time unchanged.
    np.testing.assert_array_equal(stepper.x, x_before)
    assert stepper.t == 0.0
    shape = PlantStepper(plant, 1e-3, 'shape')
    with pytest.raises(InvalidArgumentError, match='`theta` must have shape'):
        shape.step(theta=[0.0])
    with pytest.raises(InvalidArgumentError, match='needs a callable `theta_dot`'):
        shape.step(theta=lambda t: np.zeros(2))


def test_rk4_step_limit_of_a_pure_decay():
    # x' = -lam x: RK4 is stable for lam * dt <= 2.785293563405 (the real-axis end of
    # its stability region, root of 1 - z + z^2/2 - z^3/6 + z^4/24 = -1).
    lam = 50.0
    plant = LinearPlant(a=0.0, b=0.0, c=0.0, e=0.0, f=0.0, h=-lam)
    assert rk4_step_limit(plant) * lam == pytest.approx(2.785293563405, rel=1e-6)


def test_divergence_raises_and_keeps_last_finite_state():
    lam = 50.0
    plant = LinearPlant(a=0.0, b=0.0, c=0.0, e=0.0, f=0.0, h=-lam)
    limit = rk4_step_limit(plant)
    stable = PlantStepper(plant, 0.98 * limit, x0=[0.1, 0.0, 0.0, 1.0])
    stable.step(n=2000)
    assert abs(stable.v[0]) < 1.0                       # below the limit: decays
    unstable = PlantStepper(plant, 1.5 * limit, x0=[0.1, 0.0, 0.0, 1.0])
    with pytest.raises(SimulationDivergedError, match='non-finite'):
        unstable.step(n=100000)
    assert np.all(np.isfinite(unstable.x))
    assert unstable.t == pytest.approx(unstable.steps * unstable.dt)


# -- gait-driven simulation of the disk-mass rectifier ---------------------------------
def test_shape_mode_circle_matches_4_10_exactly():
    # On the circular orbit |rho|^2 and the thrust rho_dot^T S rho are constant, so v is
    # constant after the transient (time constant J/(a + c |rho|^2) = 0.36 s, so
    # e^(-6 / 0.36) ~ 6e-8 is left after 6 periods) and (4.10) is exact: agreement to
    # 1e-8 relative (RK4 error at omega dt = 2 pi / 256 is ~1e-10).
    model = disk_mass()
    gait = consistent_gait(model, CIRCLE)
    res = simulate(BilinearPlant(model), gait, periods=9, mode='shape', dt=1 / 256,
                   samples_per_period=32, transient_periods=6)
    assert res.average_speed() == pytest.approx(gait.speed, rel=1e-8)
    assert gait.speed == pytest.approx(OMEGA * 0.36 / (0.36 + 0.2), rel=1e-12)


@pytest.mark.parametrize('disk_inertia', [0.1, 0.2, 0.4])
def test_shape_mode_ellipse_within_2_percent_of_4_10(disk_inertia):
    # On an ellipse Q(t) = Qbar + q cos 2wt oscillates, so does v, and (4.10) - which
    # assumes v constant - is off by ~1-2 %.  Second-order averaging of
    # J v' + Q(t) v = F gives  v_avg = (F / Qbar) / (1 - eps),
    # eps = q^2 / (2 (Qbar^2 + 4 w^2 J^2)), Qbar = a + c (a1^2 + a2^2) / 2,
    # q = c (a1^2 - a2^2) / 2.  Simulation must be within 2 % of (4.10) and within
    # 0.05 % of the corrected value (the neglected terms are O(eps q / Qbar)).
    model = disk_mass(disk_inertia=disk_inertia)
    gait = consistent_gait(model, ELLIPSE)
    res = simulate(BilinearPlant(model), gait, periods=8, mode='shape', dt=1 / 256,
                   samples_per_period=32)
    a1, a2, c, a = 0.8, 0.4, 1.0, 0.2
    qbar, q = a + c * (a1 ** 2 + a2 ** 2) / 2, c * (a1 ** 2 - a2 ** 2) / 2
    eps = q ** 2 / (2 * (qbar ** 2 + 4 * OMEGA ** 2 * disk_inertia ** 2))
    assert gait.speed == pytest.approx(OMEGA * c * a1 * a2 / qbar, rel=1e-12)
    speed = res.average_speed()
    assert abs(speed / gait.speed - 1) < 0.02
    assert speed > gait.speed                        # the correction has a sign
    assert speed == pytest.approx(gait.speed / (1 - eps), rel=5e-4)


@pytest.mark.parametrize('point_mass,rel', [(0.1, 1e-3), (0.01, 1e-5)])
def test_torque_mode_converges_to_shape_mode(point_mass, rel):
    # Torque mode from rest with u_hat = Z(omega, nu) theta_hat: once the transient has
    # decayed the shape is the planned circle and the speed the shape-mode speed.  The
    # tether k = 1 makes the mean position of the mass decay (with K = 0 it precesses
    # forever at c nu / (c + d), a neutral mode of (3.9)); the remaining slow transient
    # grows with the point mass J = m I (centrifugal term m (c nu)^2 / (c + d)^3), so
    # the tolerance is 1e-3 for m = 0.1 and 1e-5 for m = 0.01 after 10 of 16 periods.
    model = disk_mass(point_mass=point_mass, k=1.0)
    gait = consistent_gait(model, CIRCLE)
    plant = BilinearPlant(model)
    shape = simulate(plant, gait, periods=16, mode='shape', dt=1 / 256, samples_per_period=32,
                     transient_periods=10)
    torque = simulate(plant, gait, periods=16, mode='torque', dt=1 / 256,
                      samples_per_period=32, transient_periods=10)
    assert torque.average_speed() == pytest.approx(shape.average_speed(), rel=rel)
    # The shape reached the planned orbit: radius 0.6 to 1 % on the last period.
    radius = np.linalg.norm(torque.theta[-32:], axis=1)
    np.testing.assert_allclose(radius, 0.6, rtol=1e-2)
    # Applied input recorded: u(t) of the gait.
    np.testing.assert_allclose(torque.u, gait.sample(torque.t)['u'], atol=1e-12)


@pytest.mark.parametrize('method,rel', [('RK45', 1e-6), ('DOP853', 1e-6), ('LSODA', 1e-5)])
def test_solve_ivp_and_rk4_agree(method, rel):
    # Same problem, independent integrators: rk4 at omega dt = 2 pi / 256 (error ~1e-9)
    # versus adaptive solvers at rtol 1e-9; LSODA's error control is looser, 1e-5.
    model = disk_mass(k=1.0)
    gait = consistent_gait(model, ELLIPSE)
    plant = BilinearPlant(model)
    for mode in ('shape', 'torque'):
        rk4 = simulate(plant, gait, periods=4, mode=mode, dt=1 / 256, samples_per_period=32)
        ivp = simulate(plant, gait, periods=4, mode=mode, method=method, rtol=1e-9,
                       atol=1e-11, samples_per_period=32)
        assert ivp.average_speed() == pytest.approx(rk4.average_speed(), rel=rel)
        np.testing.assert_allclose(ivp.v, rk4.v, rtol=0, atol=50 * rel * abs(gait.speed))
        assert ivp.nfev > 0 and ivp.dt is None


def test_result_averages_and_summary():
    model = disk_mass()
    gait = consistent_gait(model, CIRCLE)
    res = simulate(BilinearPlant(model), gait, periods=6, mode='shape', dt=1 / 128,
                   samples_per_period=16)
    assert res.periods == 6 and res.transient_periods == 3
    assert res.t[-1] == pytest.approx(6 * gait.period)
    per = res.period_averages()
    assert per.shape == (6, 1)
    # The average over periods 3..5 is the mean of their per-period averages.
    assert res.average_speed() == pytest.approx(per[3:, 0].mean(), rel=1e-12)
    assert res.average_speed(skip_periods=5) == pytest.approx(per[5, 0], rel=1e-12)
    # Convergence: the first period is still in the transient, then the period averages
    # converge geometrically at the rate e^(-T / tau) = e^(-1 / 0.357) = 0.061 per
    # period (tau = J / (a + c |rho|^2)); allow 0.1.
    assert abs(per[0, 0] / gait.speed - 1) > 0.1
    steps = np.abs(np.diff(per[:, 0]))
    assert np.all(steps[1:] < 0.1 * steps[:-1])
    assert abs(per[-1, 0] / gait.speed - 1) < 1e-5
    summary = res.summary()
    json.dumps(summary)
    # periods 3..5 still carry ~e^(-3 / 0.357) / 3 ~ 1e-4 relative of the transient
    assert summary['speed_average'] == pytest.approx(gait.speed, rel=2e-4)
    assert summary['speed_average'] == pytest.approx(res.average_speed(), rel=1e-15)
    assert summary['speed_predicted'] == pytest.approx(gait.speed)
    assert summary['mode'] == 'shape' and summary['method'] == 'rk4'
    assert len(summary['period_speeds']) == 6
    with pytest.raises(InvalidArgumentError, match='skip_periods'):
        res.average_velocity(skip_periods=6)


def test_simulate_rejects_bad_arguments():
    model = disk_mass()
    plant = BilinearPlant(model)
    gait = consistent_gait(model, CIRCLE)
    with pytest.raises(InvalidArgumentError, match='`periods`'):
        simulate(plant, gait, periods=0)
    with pytest.raises(InvalidArgumentError, match='`method`'):
        simulate(plant, gait, method='euler')
    with pytest.raises(InvalidArgumentError, match='`transient_periods`'):
        simulate(plant, gait, periods=3, transient_periods=3)
    other = Gait(omega=1.0, u_hat=[1.0], theta_hat=[1.0, 0.0, 0.0], eta=np.zeros(3),
                 B=np.ones((3, 1)))
    with pytest.raises(InvalidArgumentError, match='3 shape variables and 1 actuators'):
        simulate(plant, other)


def test_default_step_respects_stability_limit():
    # A stiff disk-mass (J = 1e-3: fast mode (c + d) / J = 1.5e3 1/s) needs
    # dt < 2.785 / 1.5e3 (to 1 %: the slow modes barely shift the fast eigenvalue);
    # the default step takes half of rk4_step_limit and runs.
    model = disk_mass(point_mass=1e-3, k=1.0)
    plant = BilinearPlant(model)
    limit = rk4_step_limit(plant)
    assert limit == pytest.approx(2.785293563405 * 1e-3 / 1.5, rel=1e-2)
    gait = consistent_gait(model, CIRCLE)
    res = simulate(plant, gait, periods=2, mode='torque', samples_per_period=16)
    assert res.dt <= 0.5 * limit
    assert np.all(np.isfinite(res.v))


# -- references and servo used by the plant node --------------------------------------------
def test_held_reference_extrapolates_then_holds():
    # Second-order Taylor extrapolation for t - t_c < hold, then the position is held:
    # exact arithmetic on these values (tolerance 1e-15).
    ref = HeldReference([1.0], [2.0], t_c=1.0, hold=0.5, phi_ddot=[-4.0])
    assert ref.position(0.5)[0] == 1.0                    # before t_c: the command itself
    assert ref.position(1.25)[0] == pytest.approx(1.0 + 2.0 * 0.25 - 2.0 * 0.0625, abs=1e-15)
    assert ref.velocity(1.25)[0] == pytest.approx(2.0 - 4.0 * 0.25, abs=1e-15)
    assert ref.position(3.0)[0] == pytest.approx(1.0 + 2.0 * 0.5 - 2.0 * 0.25, abs=1e-15)
    assert ref.velocity(3.0)[0] == 0.0
    stopped = ref.stopped(1.25)
    assert stopped.position(9.0)[0] == pytest.approx(ref.position(1.25)[0], abs=1e-15)
    assert stopped.velocity(1.25)[0] == 0.0 and stopped.u_ff is None


def test_blended_reference_is_continuous_and_consistent():
    # At the switch the blend equals the old reference in position and velocity, after
    # the blend time it is the new one, and its velocity is the derivative of its
    # position (central differences, h = 1e-6: error ~1e-9).
    old = HeldReference([0.0, 1.0], [1.0, 0.0], t_c=0.0, hold=10.0)
    new = HeldReference([0.5, 0.8], [-1.0, 2.0], t_c=0.1, hold=10.0, phi_ddot=[3.0, 0.0])
    ref = BlendedReference(new, old, t_s=0.2, blend=0.05)
    np.testing.assert_allclose(ref.position(0.2), old.position(0.2), atol=1e-15)
    np.testing.assert_allclose(ref.velocity(0.2), old.velocity(0.2), atol=1e-15)
    np.testing.assert_allclose(ref.position(0.26), new.position(0.26), atol=1e-15)
    for t in (0.21, 0.225, 0.249):
        num = (ref.position(t + 1e-6) - ref.position(t - 1e-6)) / 2e-6
        np.testing.assert_allclose(ref.velocity(t), num, atol=1e-7)


def test_held_reference_extrapolates_a_harmonic_exactly():
    # phi(t) = c + A cos(w t + p): through the command at t_c (position, velocity,
    # acceleration) the harmonic extrapolation is exact at every s (rounding, 1e-12), far
    # beyond where the quadratic fails (s = 30 ms at 66 rad/s: 0.3 rad off); omega = 0 is
    # the quadratic; expanded about an earlier time it is the same function.
    w, c, amp, p, t_c = 66.6, 0.2, 0.5, 0.3, 1.0

    def exact(t):
        return (c + amp * math.cos(w * t + p), -amp * w * math.sin(w * t + p),
                -amp * w * w * math.cos(w * t + p))
    phi, vel, acc = exact(t_c)
    ref = HeldReference([phi], [vel], t_c, 0.1, None, [acc], omega=w)
    quad = HeldReference([phi], [vel], t_c, 0.1, None, [acc])
    for s in (0.0, 0.01, 0.03, 0.099):
        assert ref.position(t_c + s)[0] == pytest.approx(exact(t_c + s)[0], abs=1e-12)
        assert ref.velocity(t_c + s)[0] == pytest.approx(exact(t_c + s)[1], abs=1e-10)
        assert quad.position(t_c + s)[0] == pytest.approx(
            phi + vel * s + 0.5 * acc * s * s, abs=1e-12)
    assert abs(quad.position(t_c + 0.03)[0] - exact(t_c + 0.03)[0]) > 0.1
    back = ref.expanded_about(t_c - 0.02)
    for t in (t_c - 0.02, t_c, t_c + 0.05):
        assert back.position(t)[0] == pytest.approx(exact(t)[0], abs=1e-12)
    assert back.t_c + back.hold == pytest.approx(ref.t_c + ref.hold)
    times = t_c + np.linspace(-0.01, 0.2, 9)
    pos, v = ref.sample(times)
    np.testing.assert_allclose(pos[:, 0], [ref.position(t)[0] for t in times], atol=1e-15)
    np.testing.assert_allclose(v[:, 0], [ref.velocity(t)[0] for t in times], atol=1e-12)


def test_cross_fade_is_continuous_convex_and_consistent():
    # From a held shape into a fast moving reference over 0.2 s: old in position and
    # velocity at the start, new at the end, in between every joint between the two, the
    # velocity the derivative of the position (central differences, h = 1e-6: ~1e-7) and
    # at most the two speeds plus 1.5 gap / T; sample() agrees with the pointwise values.
    old = HeldReference([0.4, -0.3])
    new = HeldReference([0.0, 0.0], [30.0, -20.0], t_c=0.0, hold=1.0, omega=60.0,
                        phi_ddot=[0.0, 0.0])
    ref = CrossFade(new, old, t_s=0.1, blend=0.2)
    np.testing.assert_allclose(ref.position(0.1), old.position(0.1), atol=1e-15)
    np.testing.assert_allclose(ref.velocity(0.1), old.velocity(0.1), atol=1e-15)
    np.testing.assert_allclose(ref.position(0.3), new.position(0.3), atol=1e-15)
    np.testing.assert_allclose(ref.velocity(0.3), new.velocity(0.3), atol=1e-12)
    times = np.linspace(0.1, 0.3, 41)
    for t in times[1:-1]:
        p, po, pn = ref.position(t), old.position(t), new.position(t)
        assert np.all(p >= np.minimum(po, pn) - 1e-15) and np.all(p <= np.maximum(po, pn) + 1e-15)
        num = (ref.position(t + 1e-6) - ref.position(t - 1e-6)) / 2e-6
        np.testing.assert_allclose(ref.velocity(t), num, atol=1e-6)
        gap = np.abs(pn - po)
        assert np.all(np.abs(ref.velocity(t)) <= np.abs(new.velocity(t)) + 1.5 * gap / 0.2
                      + 1e-9)
    pos, vel = ref.sample(times)
    np.testing.assert_allclose(pos, [ref.position(t) for t in times], atol=1e-14)
    np.testing.assert_allclose(vel, [ref.velocity(t) for t in times], atol=1e-12)


def test_spliced_reference_joins_commands_at_their_own_times():
    # Commands of a 85 rad/s harmonic 10 ms apart, spliced ahead of now = 0: the reference
    # passes through each command (position and velocity, rounding 1e-12), between them it
    # is the stream to (w d)^4 A / 384 = 7e-4 rad, its velocity the derivative of its
    # position (central differences, h = 1e-6: ~1e-7, and |jump of the acceleration| h / 4
    # ~3e-5 across a command), and the
    # feedforward of each command applies from its own time.  History before now is dropped.
    w, amp = 85.0, 0.5

    def command(t, hold=0.02):
        return HeldReference([amp * math.cos(w * t)], [-amp * w * math.sin(w * t)], t, hold,
                             [t], [-amp * w * w * math.cos(w * t)], w)
    ref = command(0.0)
    for k in range(1, 6):
        ref = SplicedReference(command(0.01 * k), ref, 0.01 * (k - 1), 0.0)
    for k in range(6):
        t = 0.01 * k
        assert ref.position(t)[0] == pytest.approx(amp * math.cos(w * t), abs=1e-12)
        assert ref.velocity(t)[0] == pytest.approx(-amp * w * math.sin(w * t), abs=1e-10)
    times = np.linspace(0.0, 0.05, 51)
    pos, vel = ref.sample(times)
    assert np.abs(pos[:, 0] - amp * np.cos(w * times)).max() < 7e-4
    for t in times[1:-1]:
        num = (ref.position(t + 1e-6) - ref.position(t - 1e-6)) / 2e-6
        np.testing.assert_allclose(ref.velocity(t), num, atol=1e-4)
    np.testing.assert_allclose(pos, [ref.position(t) for t in times], atol=1e-15)
    np.testing.assert_allclose(vel, [ref.velocity(t) for t in times], atol=1e-12)
    ff = sample_feedforward(ref, np.array([0.005, 0.015, 0.0499, 0.06]))
    np.testing.assert_allclose(ff[:, 0], [0.0, 0.01, 0.04, 0.05], atol=1e-15)
    # A splice made at now = 0.045 cuts the chain below its first link that starts at or
    # before now (the one from 0.04): the times from now on are followed as before.
    later = SplicedReference(command(0.06), ref, 0.05, 0.045)
    depth, node = 0, later
    while isinstance(node, SplicedReference) and node.old is not None:
        depth, node = depth + 1, node.old
    assert depth == 1 and isinstance(node, SplicedReference) and node.t_a == pytest.approx(0.04)
    np.testing.assert_allclose(later.sample(times[45:])[0], pos[45:], atol=1e-15)


def test_servo_gains_place_the_closed_loop_poles():
    # J = j I, D = d I, phi = B^T theta with 3 shape variables and 2 joints: in the
    # actuated subspace the loop is s^2 + (d/j + 2 wn) s + wn^2 + wn d/j (zeta = 1), roots
    # -wn and -(wn + d/j); the unactuated direction keeps j s^2 + d s (roots 0, -d/j).
    j, d, wn = 0.01, 1.0, 200.0
    B = np.array([[1.0, 0.0], [-1.0, 1.0], [0.0, -1.0]])
    kp, kd = servo_gains(j * np.eye(3), B, d * np.eye(3), wn, 1.0)
    closed = np.block([[np.zeros((3, 3)), np.eye(3)],
                       [-(B @ kp @ B.T) / j, -(d * np.eye(3) + B @ kd @ B.T) / j]])
    eig = np.sort(np.linalg.eigvals(closed).real)
    expected = np.sort([-wn, -wn, -(wn + d / j), -(wn + d / j), 0.0, -d / j])
    np.testing.assert_allclose(eig, expected, rtol=1e-6, atol=1e-6)
    with pytest.raises(InvalidArgumentError, match='`bandwidth`'):
        servo_gains(np.eye(3), B, np.eye(3), 0.0)


def test_joint_servo_tracks_a_moving_reference():
    # Closed loop of the disk-mass plant (B = I) with the servo following a circle: the
    # poles are -200 and -(200 + 150) 1/s, so after 1 s the tracking error of the
    # 1 Hz, 0.3 rad circle is the lag of the loop, < 1e-2 rad; with the plant's own
    # force as feedforward it is only the RK4 error (< 1e-6).
    model = disk_mass(point_mass=0.01, k=1.0)
    plant = BilinearPlant(model)
    kp, kd = servo_gains(model.J, model.B, model.D, 200.0)

    class Circle:
        u_ff = None

        def position(self, t):
            return 0.3 * np.array([math.cos(OMEGA * t), math.sin(OMEGA * t)])

        def velocity(self, t):
            return 0.3 * OMEGA * np.array([-math.sin(OMEGA * t), math.cos(OMEGA * t)])

    servo = JointServo(model.B, kp, kd, 2, Circle())
    stepper = PlantStepper(plant, 1e-3, x0=plant.initial_state(theta=[0.3, 0.0]))
    stepper.step(control=servo, n=1000)
    assert np.max(np.abs(stepper.theta - Circle().position(stepper.t))) < 1e-2
    assert np.all(np.isfinite(stepper.u))
