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
Nonlinear refinement of the bilinear optimum (rectifier_ros.refine).

The periodic motion is checked against the plant's own right-hand side and
against a spectrally finer grid; derivatives against central differences;
the refined optimum by its speed, its cost against the speed-corrected
baseline, its KKT residual and a perturbation along the constraint.
"""

import json

import numpy as np
import pytest
from rectifier_ros.cli import main
from rectifier_ros.core.objectives import make_objective
from rectifier_ros.core.simulate import simulate
from rectifier_ros.refine import refine_gait
from rectifier_ros.refine.baselines import Evaluator, root_find
from rectifier_ros.refine.chain import PrescribedJointChain
from rectifier_ros.refine.collocation import PeriodicCollocation
from rectifier_ros.refine.fourier import polynomial_terms
from rectifier_ros.refine.optimize import Problem, Scaling
from rectifier_ros.refine.servo_check import servo_speed
from rectifier_ros.refine.symmetry import posture_symmetry
from rectifier_ros.scenarios import load_scenario


def _setup(name, objective='power', points=17, **overrides):
    sc = load_scenario(name, {'objective': objective, **overrides})
    gait = sc.plan().raise_for_status()
    system = PrescribedJointChain(sc.bundle.nonlinear)
    col = PeriodicCollocation(system, polynomial_terms(make_objective(objective), sc.model),
                              points)
    return sc, gait, system, col


@pytest.fixture(scope='module')
def leech():
    return _setup('leech')


def test_forces_match_plant_right_hand_side():
    """On (2.3) as LinkChainPlant integrates it: tau = B_a u and f = -m v_dot (random states)."""
    for name in ('leech', 'leech_bow'):
        sc = load_scenario(name)
        plant = sc.bundle.nonlinear
        system = PrescribedJointChain(plant)
        rng = np.random.default_rng(3)
        for _ in range(3):
            th = plant.eta + 0.4 * rng.standard_normal(plant.n)
            thd = 3.0 * rng.standard_normal(plant.n)
            v = 0.1 * rng.standard_normal(2)
            u = 1e-4 * rng.standard_normal(plant.n_actuators)
            thdd, vd = plant.accelerations(th, thd, v, u)
            tau, f = system.generalized_forces(th, thd, thdd, v)
            np.testing.assert_allclose(tau, plant.B @ u, rtol=0, atol=1e-9 * np.abs(u).max())
            np.testing.assert_allclose(f, -plant.chain.m * vd, rtol=1e-10,
                                       atol=1e-12 * np.abs(f).max())


def test_periodic_motion_solves_the_plant_equations(leech):
    """At every collocation phase the plant's accelerations reproduce the motion (world frame)."""
    sc, gait, system, col = leech
    ev = Evaluator(col)
    m = ev.gait_motion(gait)
    Q, V, omega_bar = col.split_y(m.y)
    assert abs(omega_bar) < 1e-12
    omega = m.p[0]
    phi, dphi, ddphi = system.joint_signals(m.p[1:1 + system.ell], m.p[1 + system.ell:], col.tau)
    theta = system.eta + phi @ system.P.T + Q @ system.Z.T
    theta_dot = omega * (dphi @ system.P.T + (col.D @ Q) @ system.Z.T)
    theta_ddot = omega ** 2 * (ddphi @ system.P.T + (col.D2 @ Q) @ system.Z.T)
    alpha = Q[:, 0]
    rot = np.stack((np.cos(alpha), np.sin(alpha)), axis=-1)
    vw = np.stack((rot[:, 0] * V[:, 0] - rot[:, 1] * V[:, 1],
                   rot[:, 1] * V[:, 0] + rot[:, 0] * V[:, 1]), axis=-1)
    # d/dt R(alpha) V = R(alpha) (V_dot + alpha_dot J2 V), every factor from the collocation.
    vb_dot = omega * (col.D @ V)
    alpha_dot = omega * (col.D @ alpha)
    acc = np.stack((vb_dot[:, 0] - alpha_dot * V[:, 1], vb_dot[:, 1] + alpha_dot * V[:, 0]),
                   axis=-1)
    vw_dot = np.stack((rot[:, 0] * acc[:, 0] - rot[:, 1] * acc[:, 1],
                       rot[:, 1] * acc[:, 0] + rot[:, 0] * acc[:, 1]), axis=-1)
    plant = sc.bundle.nonlinear
    for i in range(col.count):
        thdd, vd = plant.accelerations(theta[i], theta_dot[i], vw[i], m.u[i])
        np.testing.assert_allclose(thdd, theta_ddot[i], rtol=0,
                                   atol=1e-8 * np.abs(theta_ddot).max())
        np.testing.assert_allclose(vd, vw_dot[i], rtol=0, atol=1e-8 * np.abs(vw_dot).max())


def test_bilinear_optimum_on_the_nonlinear_leech(leech):
    """
    The bilinear power optimum reaches -0.1203 m/s in the demo (servo-driven plant node).

    The joint-prescribed periodic motion is the stiff-servo limit of that run:
    within 0.5 %, and within 0.1 % of the plant behind a 1000 rad/s servo; 17 and 33
    collocation points agree to 1e-9 (spectral).
    """
    sc, gait, system, col = leech
    m = Evaluator(col).gait_motion(gait)
    assert m.speed == pytest.approx(-0.1203, rel=5e-3)
    assert servo_speed(sc.bundle.nonlinear, sc.model, gait, 1000.0) == pytest.approx(
        m.speed, rel=1e-3)
    fine = PeriodicCollocation(system, col.cost_model.terms and polynomial_terms(
        make_objective('power'), sc.model), 33)
    m2 = Evaluator(fine).gait_motion(gait)
    assert m2.speed == pytest.approx(m.speed, rel=1e-9)
    assert m2.cost == pytest.approx(m.cost, rel=1e-9)


def test_gradients_match_central_differences(leech):
    """Complex-step + implicit-function gradients of cost and speed vs central differences."""
    _, gait, _, col = leech
    ev = Evaluator(col)
    m = ev.gait_motion(gait)
    g, dg, _ = col.gradients(m.p, m.y)
    for j in (0, 2, 20):
        h = 1e-6 * max(1.0, abs(m.p[j]))
        vals = []
        for sign in (1, -1):
            p = m.p.copy()
            p[j] += sign * h
            vals.append(ev.motion(p).g[:2])
        fd = (vals[0] - vals[1]) / (2 * h)
        np.testing.assert_allclose(dg[:2, j], fd, rtol=1e-5, atol=1e-7 * np.abs(dg[:2]).max())


def test_posture_symmetry():
    """Straight: half-period symmetric; bow: mirror symmetric; a tilted bow: neither."""
    assert posture_symmetry(PrescribedJointChain(load_scenario('leech').bundle.nonlinear)) \
        == 'half_period'
    bow = load_scenario('leech_bow').bundle.nonlinear
    assert posture_symmetry(PrescribedJointChain(bow)) == 'mirror'
    tilted = load_scenario('leech_bow', {'posture_strict': False, 'posture': 'explicit',
                                         'eta': list(bow.eta + 0.02 * np.arange(bow.n))})
    assert posture_symmetry(PrescribedJointChain(tilted.bundle.nonlinear)) is None


def _check_refined(sc, gait, out, col):
    assert out.status == 'ok', out.message
    target = gait.speed_target
    assert abs(out.speed_nonlinear - target) <= 5e-3 * abs(target)
    assert out.cost <= out.cost_speed_corrected
    assert out.cost_speed_corrected == min(out.cost_time_scaled, out.cost_replanned)
    assert out.kkt_residual < 1e-4
    np.testing.assert_allclose(gait.B.T @ out.gait.theta_hat, out.gait.phi_hat)
    # Perturbation along the constraint: random directions, the speed restored by time scaling.
    ev = Evaluator(col)
    sc_ = Scaling(omega0=gait.omega, a0=float(np.max(np.abs(gait.phi_hat))),
                  cost0=out.cost, speed0=target)
    problem = Problem(ev, sc_)
    p_star = col.pack_p(out.gait.omega, out.gait.phi_hat)
    ev.motion(p_star, col.initial_y(out.gait.theta_hat, target))
    x_star = sc_.to_x(p_star)
    grad = problem.equalities_jac(x_star)[0]
    rng = np.random.default_rng(7)
    for _ in range(3):
        d = rng.standard_normal(x_star.size)
        d[0] = 0.0
        d -= grad * (d @ grad) / (grad @ grad)
        x = x_star + 0.05 * d / np.linalg.norm(d)

        def speed(log_scale):
            xx = x.copy()
            xx[0] = log_scale
            return problem.motion(xx).speed
        log_scale, _, _ = root_find(speed, x[0], x[0] + 0.01, target)
        x[0] = log_scale
        assert problem.motion(x).cost > out.cost


def test_refine_short_chain_and_failure():
    """A 6-link chain (power): refined gait, both baselines; one SQP iteration: a failure."""
    sc, gait, _, col = _setup('leech', n_links=6)

    def replan(v):
        return sc.plan(speed=v).raise_for_status()
    out = refine_gait(sc.bundle.nonlinear, sc.model, gait, replan=replan)
    _check_refined(sc, gait, out, col)
    failed = refine_gait(sc.bundle.nonlinear, sc.model, gait, sqp_max_iter=1)
    assert failed.status == 'failed' and failed.gait is None
    assert 'did not converge' in failed.message and 'SLSQP' in failed.message
    assert failed.bilinear is gait and np.isfinite(failed.cost_speed_corrected)


def test_refine_leech_power(leech):
    """The 18-link leech: nonlinear speed on target, cheaper than the speed-corrected gait."""
    sc, gait, _, col = leech
    out = refine_gait(sc.bundle.nonlinear, sc.model, gait)
    _check_refined(sc, gait, out, col)
    assert out.cost < 0.99 * out.cost_speed_corrected
    assert out.frequency_scale == pytest.approx(1.31, abs=0.01)     # issue: x1.3 -> -0.1575
    # An independent time integration (RK4, shape mode, the refined first harmonics imposed)
    # reaches the collocation's speed: the orientation's higher harmonics hardly matter.
    run = simulate(sc.bundle.nonlinear, out.gait, periods=6, mode='shape')
    assert run.average_speed() == pytest.approx(out.speed_nonlinear, rel=1e-4)
    # The full plant behind plant_sim's joint servo (torque mode, orientation free): at
    # 1000 rad/s it tends to the prescribed-joint motion; at the node's 200 rad/s the
    # servo's lag leaves it within the 0.5 % of the target, and with the gait's torque as
    # feedforward (plant_sim's servo_feedforward) within 0.1 %.
    plant = sc.bundle.nonlinear
    assert servo_speed(plant, sc.model, out.gait, 1000.0) == pytest.approx(
        out.speed_nonlinear, rel=1e-3)
    assert servo_speed(plant, sc.model, out.gait, 200.0) == pytest.approx(
        gait.speed_target, rel=5e-3)
    assert servo_speed(plant, sc.model, out.gait, 200.0, feedforward=True) == pytest.approx(
        gait.speed_target, rel=1e-3)


def test_cli_plan_refine(capsys):
    """``plan --refine nonlinear --json``: the refined gait's fields and the issue's keys."""
    code = main(['plan', 'leech', '--set', 'n_links=6', '--refine', 'nonlinear', '--json'])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out['status'] == 'ok' and out['refine'] == 'nonlinear'
    for key in ('speed_nonlinear', 'cost_bilinear_optimum', 'cost_speed_corrected', 'cost',
                'refine_iterations', 'refine_time'):
        assert out[key] is not None
    assert out['speed_nonlinear'] == pytest.approx(out['speed_target'], rel=1e-3)
    assert out['cost'] <= out['cost_speed_corrected']
    code = main(['simulate', 'leech', '--set', 'n_links=6', '--refine', 'nonlinear',
                 '--dynamics', 'nonlinear', '--input', 'shape', '--periods', '6', '--json'])
    sim = json.loads(capsys.readouterr().out)
    assert code == 0 and sim['refine'] == 'nonlinear'
    assert sim['frequency'] == pytest.approx(out['frequency'], rel=1e-9)
    assert sim['speed_average'] == pytest.approx(sim['speed_target'], rel=1e-3)
    code = main(['plan', 'smr', '--refine', 'nonlinear', '--json'])
    assert code == 2 and 'link chain' in json.loads(capsys.readouterr().out)['message']


def test_refine_bow_shape_rate():
    """The bow posture (mirror symmetric): lateral speed and yaw rate held at zero."""
    sc, gait, _, col = _setup('leech_bow', objective='shape_rate')
    kw = sc.solve_kwargs()
    out = refine_gait(sc.bundle.nonlinear, sc.model, gait, max_amplitude=kw['max_amplitude'],
                      amplitude_measure=kw['amplitude_measure'])
    assert out.status == 'ok', out.message
    assert out.symmetry == 'mirror'
    assert abs(out.speed_nonlinear - gait.speed_target) <= 5e-3 * abs(gait.speed_target)
    assert abs(out.lateral_speed) < 1e-8 * abs(gait.speed_target)
    assert abs(out.yaw_rate) < 1e-8 * out.gait.omega
    assert out.cost <= out.cost_speed_corrected
    assert np.linalg.norm(out.gait.theta_hat) <= kw['max_amplitude'] * (1 + 1e-6)
    assert out.kkt_residual < 1e-4


def test_continuation_in_steps_reaches_the_same_optimum(monkeypatch):
    """Speed continuation in quarter steps ends where the single step does (same branch)."""
    import rectifier_ros.refine.refine as refine_module
    sc, gait, _, _ = _setup('leech', n_links=6)
    one = refine_gait(sc.bundle.nonlinear, sc.model, gait)
    monkeypatch.setattr(refine_module, 'CONTINUATION', 0.25)
    steps = refine_gait(sc.bundle.nonlinear, sc.model, gait)
    assert one.status == steps.status == 'ok'
    assert len([s for s in steps.steps if s['ok']]) >= 3
    assert steps.cost == pytest.approx(one.cost, rel=1e-8)
    assert steps.gait.omega == pytest.approx(one.gait.omega, rel=1e-5)


def test_grid_check_refines_the_grid_then_fails(monkeypatch):
    """An unmeetable grid tolerance: 17 -> 33 -> 65 points, then a failure naming the grid."""
    import rectifier_ros.refine.refine as refine_module
    sc, gait, _, _ = _setup('leech', n_links=4)
    monkeypatch.setattr(refine_module, 'DISCRETIZATION_RTOL', 0.0)
    out = refine_gait(sc.bundle.nonlinear, sc.model, gait)
    assert out.status == 'failed' and out.gait is None
    assert out.collocation_points == 65 and 'collocation points are too few' in out.message
