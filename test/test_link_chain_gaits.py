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
Optimal gaits of the link chain: the leech results of section 3.2.2 reproduced.

Straight posture (Fig. 3.4-3.6), bow posture (Fig. 3.7-3.9, Table 3.3 whose
numbers are withheld: checked here by the properties the text states), the
bilinear and nonlinear simulations of those gaits, and long chains against a
second formulation of the optimal gait problem.
"""

import numpy as np
import pytest
from rectifier_ros.core.objectives import blend, make_objective
from rectifier_ros.core.plant import BilinearPlant
from rectifier_ros.core.simulate import simulate
from rectifier_ros.core.solver import solve_optimal_gait
from rectifier_ros.models.registry import build_model
from rectifier_ros.scenarios import load_scenario
from scipy import optimize

AMPLITUDE = np.sqrt(10.0)     # ||theta_hat||^2 = 10 (section 3.2.2)


@pytest.fixture(scope='module')
def leech():
    return load_scenario('leech')


@pytest.fixture(scope='module')
def bow():
    return load_scenario('leech_bow')


def shape_sim(plant, gait, speed, periods=8):
    """Average velocity of the prescribed-shape motion, starting at the target speed."""
    return simulate(plant, gait, periods=periods, mode='shape',
                    x0=plant.initial_state(v=[speed, 0.0]))


# -- straight posture ----------------------------------------------------------
@pytest.mark.parametrize('objective, omega_ref', [('power', 22.0), ('torque', 78.1),
                                                  ('shape_rate', 16.0)])
def test_leech_straight_optimal_frequencies(leech, objective, omega_ref):
    # The reference prints 3 significant digits: +-0.05 rad/s.  shape_rate uses the
    # joint-angle weight W = B^T (the text's "W := B" is a misprint: phi = B^T vartheta).
    res = leech.plan(objective=objective)
    assert res.status == 'ok', res.message
    g = res.gait
    assert abs(g.omega - omega_ref) <= 0.05
    assert g.speed == pytest.approx(-0.157, rel=1e-9)
    # A travelling wave: the phase of the joint angles decreases from head to tail.
    assert np.all(np.diff(g.phases) < 0)
    if objective == 'shape_rate':
        # The leech shows ~250 deg head-to-tail; the model gives 237 deg.
        assert 200.0 < np.degrees(g.phase_lag) < 300.0


@pytest.mark.parametrize('objective', ['power', 'torque', 'shape_rate'])
def test_leech_search_takes_few_batched_calls(leech, objective, monkeypatch):
    """
    The leech's global search is bound by numpy's per-call overhead (17 x 17 pencils).

    So the search batches: one grid call, the continuation sweep of the points
    whose shift failed in one call per round, each densification level in one
    call cutting an interval into as many pieces as its bound needs, the vertex
    and both secant starts in one call: power takes 7 calls, torque and shape
    rate 6.  The bound guards the design, not a wall-clock time; the optimum
    checked is the same to 1e-9.
    """
    from rectifier_ros.core.problem import Problem
    calls = []
    evaluate = Problem.evaluate

    def counted(self, omega, *args, **kwargs):
        calls.append(np.atleast_1d(omega).size)
        return evaluate(self, omega, *args, **kwargs)

    monkeypatch.setattr(Problem, 'evaluate', counted)
    res = leech.plan(objective=objective)
    assert res.status == 'ok', res.message
    omega_ref = {'power': 22.018221473, 'torque': 78.090442983, 'shape_rate': 16.005512802}
    assert res.gait.omega == pytest.approx(omega_ref[objective], rel=1e-9)
    assert len(calls) <= 8, calls
    assert sum(calls) <= 100, calls


def test_leech_straight_simulations(leech):
    # The bilinear simulation (shape imposed, second equation of (2.6)) reaches the target
    # within 2% for power and torque.  For the shape-rate gait the averaging behind (3.3)
    # is coarser (3.9% here): the first-harmonic oscillation of v, correlated with the
    # linear drag term Q1 vartheta, adds a mean force (3.3) ignores; with a 10x heavier body
    # (smaller oscillation of v) the simulation meets the target within 1%.
    m = leech.model
    for objective, tol in (('power', 0.02), ('torque', 0.02)):
        g = leech.plan(objective=objective).gait
        v = shape_sim(BilinearPlant(m), g, -0.157).average_speed()
        assert abs(v / -0.157 - 1) < tol, objective
    g = leech.plan(objective='shape_rate').gait
    heavy = BilinearPlant(m.replace(m=10 * m.m))
    assert abs(shape_sim(heavy, g, -0.157).average_speed() / -0.157 - 1) < 0.01
    # The fully nonlinear chain with the same imposed motion swims, more slowly.
    v_nl = shape_sim(leech.bundle.nonlinear, g, -0.157).average_speed()
    assert -0.157 < v_nl < -0.05


# -- bow posture ---------------------------------------------------------------
def bisect_beta(model, objective, speed, bound):
    """
    Largest beta of the blend (3.2) whose optimum has ||theta_hat|| <= bound.

    An independent driver of the fixed-beta solver (bisection on logit(beta));
    used for the power gait, whose beta = 1 problem is unbounded.
    """
    obj = make_objective(objective)

    def gap(t):
        res = solve_optimal_gait(model, blend(obj, 1.0 / (1.0 + np.exp(-t))), speed)
        if res.status != 'ok':
            return np.inf, res
        return np.linalg.norm(res.gait.theta_hat) - bound, res

    lo, hi = 0.0, 40.0
    best = gap(lo)
    assert best[0] < 0 < gap(hi)[0]
    while hi - lo > 1e-9 and best[0] < -1e-9 * bound:
        mid = 0.5 * (lo + hi)
        g = gap(mid)
        if g[0] <= 0:
            lo, best = mid, g
        else:
            hi = mid
    return best[1].gait


@pytest.fixture(scope='module')
def bow_gaits(bow):
    gaits = {'power': bisect_beta(bow.model, 'power', -0.1, AMPLITUDE)}
    for objective in ('shape_rate', 'torque_rate'):
        res = bow.plan(objective=objective)
        assert res.status == 'ok', res.message
        gaits[objective] = res.gait
    return gaits


def test_bow_power_through_the_solver_amplitude_bound(bow, bow_gaits):
    res = bow.plan(objective='power')
    assert res.status == 'ok', res.message
    assert res.gait.omega == pytest.approx(bow_gaits['power'].omega, rel=1e-5)


def test_bow_gaits_table_3_3(bow, bow_gaits):
    n_joints = bow.model.n_actuators
    mid = n_joints // 2                      # joint 9 of 17: between links 9 and 10
    for objective, g in bow_gaits.items():
        assert g.shape_amplitude ** 2 == pytest.approx(10.0, rel=1e-6), objective
        assert g.speed == pytest.approx(-0.1, rel=1e-9), objective
        phi = g.phi_hat
        scale = np.abs(phi).max()
        if objective in ('power', 'shape_rate'):
            # Symmetric about the direction of motion: mirror joints i and n-i move alike
            # (the mirror maps theta_i to pi - theta_{n+1-i}, phi_i to phi_{n-i}).
            assert np.max(np.abs(phi - phi[::-1])) < 1e-6 * scale, objective
            # Phase maximum in the middle, decreasing toward both ends (waves down each arm).
            ph = np.unwrap(np.angle(phi * np.exp(-1j * np.angle(phi[mid]))))
            assert np.all(np.diff(ph[:mid + 1]) > 0) and np.all(np.diff(ph[mid:]) < 0)
        else:
            # Torque rate: antisymmetric, the centre joint keeps its nominal bend.
            assert np.max(np.abs(phi + phi[::-1])) < 1e-6 * scale
            assert abs(phi[mid]) < 1e-6 * scale
    spread = {k: np.ptp(np.unwrap(np.angle(g.phi_hat[:mid + 1]))) for k, g in bow_gaits.items()}
    assert spread['shape_rate'] < spread['power'] and spread['shape_rate'] < spread['torque_rate']
    # The shape-derivative gait is the slowest stroke (it travels furthest per period).
    assert bow_gaits['shape_rate'].omega < bow_gaits['torque_rate'].omega
    assert bow_gaits['shape_rate'].omega < bow_gaits['power'].omega


def test_bow_torque_rate_beats_the_symmetric_gait(bow, bow_gaits):
    # "the asymmetric gait did indeed have a strictly smaller minimum objective value" than
    # the optimum under the symmetry constraint (inputs restricted to mirror-symmetric
    # torques, orthonormal basis so the torque weight is unchanged).
    m = bow.model
    ell = m.n_actuators
    half = ell // 2
    T = np.zeros((ell, half + 1))
    for i in range(half):
        T[i, i] = T[ell - 1 - i, i] = np.sqrt(0.5)
    T[half, half] = 1.0
    sym = solve_optimal_gait(m.replace(B=m.B @ T, actuator_names=None), 'torque_rate', -0.1,
                             max_amplitude=AMPLITUDE)
    assert sym.status == 'ok', sym.message
    assert bow_gaits['torque_rate'].cost < sym.gait.cost * (1 - 1e-4)


def test_bow_simulations(bow, bow_gaits):
    # Table 3.3's "bilinear v" and "nonlinear v": the bilinear simulation stays within 2% of
    # -0.1 m/s for power and torque rate (shape rate: see test_leech_straight_simulations;
    # 12.6% at this light body, within 1% with 10x its mass); the nonlinear one is slower
    # for every gait; the y velocity vanishes identically for the symmetric gaits and
    # oscillates about zero for the torque-rate gait.
    m = bow.model
    for objective, g in bow_gaits.items():
        sb = shape_sim(BilinearPlant(m), g, -0.1)
        sn = shape_sim(bow.bundle.nonlinear, g, -0.1)
        vb, vn = sb.average_speed(), sn.average_speed()
        if objective == 'shape_rate':
            heavy = shape_sim(BilinearPlant(m.replace(m=10 * m.m)), g, -0.1).average_speed()
            assert abs(heavy / -0.1 - 1) < 0.01
        else:
            assert abs(vb / -0.1 - 1) < 0.02, objective
        assert vb < vn < -0.05, objective        # the nonlinear chain is slower, but swims
        for s in (sb, sn):
            vy = s.v[:, 1]
            if objective == 'torque_rate':
                assert np.abs(vy).max() > 1e-3 * 0.1
                assert abs(s.average_velocity()[1]) < 1e-3 * 0.1
            else:
                assert np.abs(vy).max() < 1e-9 * 0.1


# -- long chains ---------------------------------------------------------------
class JointAngleFormulation:
    """
    The straight-chain shape-rate problem in joint-angle coordinates (no Lemma 1).

    Unknowns: joint-angle phasors phi_hat (n-1); the link angles are
    vartheta = T phi + e h (T: cumulative sums, B^T T = I) with the heading h fixed
    by the net-torque row of (2.6), e^T Z vartheta = 0 (u enters through B, e^T B = 0).
    Then X = (omega^2 / 2) I and the optimum cost is omega^2 / (2 mu_max(Y)) with
    Y = M^* (S - nu Q_1) M / (2 a_1 nu): one Hermitian eigenproblem per frequency, no
    inverse of Z.  d cost / d omega comes from the eigenvector (Hellmann-Feynman).
    """

    def __init__(self, model, speed):
        n = model.n
        self.m, self.nu, self.e = model, speed, np.ones(n)
        self.T = np.tril(-np.ones((n, n - 1)), -1)
        self.S = model.skew
        self.scale = 2 * model.a1 * speed

    def _parts(self, w):
        m, e, T = self.m, self.e, self.T
        Z = m.impedance(w, self.nu)
        a = e @ Z
        M = T - np.outer(e, a @ T) / (a @ e)
        H = 1j * w * self.S - self.nu * m.Qd
        Y = M.conj().T @ H @ M / self.scale
        mu, vec = np.linalg.eigh(0.5 * (Y + Y.conj().T))
        return a, M, H, mu[-1], vec[:, -1]

    def cost(self, w):
        return 0.5 * w * w / self._parts(w)[3]

    def slope(self, w):
        m, e, T = self.m, self.e, self.T
        a, M, H, mu, z = self._parts(w)
        ap = e @ (1j * m.D - 2 * w * m.J)
        Mp = -(np.outer(e, ap @ T) * (a @ e) - np.outer(e, a @ T) * (ap @ e)) / (a @ e) ** 2
        Yp = (Mp.conj().T @ H @ M + M.conj().T @ H @ Mp
              + M.conj().T @ (1j * self.S) @ M) / self.scale
        mup = np.real(z.conj() @ Yp @ z)
        return w / mu - 0.5 * w * w * mup / mu ** 2

    def optimum(self, lo, hi):
        w = optimize.brentq(self.slope, lo, hi, xtol=1e-14 * lo, rtol=1e-15)
        return w, self.cost(w)


@pytest.mark.parametrize('n', [36, 72, 144])
def test_long_chains_against_a_second_formulation(n):
    # Same total mass and length.  The solver's optimum (its default shape basis) and the
    # joint-angle formulation agree to 1e-6 in frequency and cost (they differ by ~1e-13).
    # Lemma 1 as printed (basis='input') is not used: X, Y = P^* (.) P square the condition
    # number of P = Z^-1 B (cond P = 1e5, 1.6e6, 2.6e7 for n = 36, 72, 144), so the pencil
    # loses all digits for long chains (its optimum is off by 3.5%, 9% and 80% in omega).
    model = build_model('link_chain', {'n_links': n}).bilinear
    res = solve_optimal_gait(model, 'shape_rate', -0.157)
    assert res.status == 'ok', res.message
    w0, c0 = res.gait.omega, res.gait.cost
    ref = JointAngleFormulation(model, -0.157)
    w1, c1 = ref.optimum(0.8 * w0, 1.2 * w0)
    assert w0 == pytest.approx(w1, rel=1e-6)
    assert c0 == pytest.approx(c1, rel=1e-6)
    # ... and it is a minimum of the second formulation's cost curve.
    assert ref.cost(0.99 * w1) > c1 and ref.cost(1.01 * w1) > c1
    assert np.all(np.diff(res.gait.phases) < 0)
