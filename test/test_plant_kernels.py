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
Compiled plant kernels (C and numba) against the numpy right-hand sides they replace.

The kernels evaluate the same equations in a different order (and the link
chain's in O(n): sweeps along the chain and a Woodbury / block-tridiagonal
solve instead of a dense LAPACK Cholesky), so they agree to rounding: the
relative error of a solve with J(theta) is about cond(J) eps, and cond(J) is
~3e2 for the 18-link leech and < 1e3 for the random chains below, hence the
1e-12 tolerance (measured: a few 1e-15 to 1e-14).  Every test runs for each
backend this machine has (C needs a compiler, numba the package); the
numpy fallback test always runs.
"""

import hashlib
import os
import subprocess
import sys

import numpy as np
import pytest
from rectifier_ros.core.errors import InvalidArgumentError
from rectifier_ros.core.model import BilinearRectifier
from rectifier_ros.core.plant import BilinearPlant, Plant
from rectifier_ros.core.reference import BlendedReference, HeldReference
from rectifier_ros.core.servo import JointServo, servo_gains
from rectifier_ros.core.simulate import simulate
from rectifier_ros.core.solver import solve_optimal_gait
from rectifier_ros.core.stepper import PlantStepper, SimulationDivergedError
from rectifier_ros.kernels import as_f64
from rectifier_ros.models.link_chain import LinkChain, LinkChainPlant
from rectifier_ros.scenarios import load_scenario

TOL = 1e-12
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def rel(a, b):
    """Largest difference relative to the largest entry of ``b``."""
    return float(np.max(np.abs(np.asarray(a) - b)) / max(np.max(np.abs(b)), 1e-300))


def random_chain(n, seed):
    """Return a chain with different masses, lengths, inertias, drag, stiffness, damping."""
    rng = np.random.default_rng(seed)
    return LinkChain(masses=rng.uniform(0.5, 2.0, n), half_lengths=rng.uniform(0.05, 0.2, n),
                     inertias=rng.uniform(0.002, 0.02, n), cn=rng.uniform(0.5, 1.5, n),
                     ct=rng.uniform(0.0, 0.3, n), stiffness=rng.uniform(0.0, 2.0, n - 1),
                     damping=rng.uniform(0.0, 0.5, n - 1), name=f'random chain {seed}')


def random_bilinear(n, ell, p, seed):
    """Return a bilinear rectifier with every term of (2.6) present (A0, Q1, Q2, eta, K)."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    b = rng.normal(size=(n, n))
    c = rng.normal(size=(n, n))
    lam = rng.normal(size=(p, n, n))
    q2 = rng.normal(size=(p, p, n, n)) * 0.1
    q2 = 0.5 * (q2 + np.swapaxes(q2, 2, 3))
    q1 = rng.normal(size=(p, p, n)) * 0.1
    return BilinearRectifier(
        J=a @ a.T / n + np.eye(n), D=b @ b.T / n + np.eye(n), K=0.5 * (c + c.T),
        B=rng.normal(size=(n, ell)), Lambda=lam, Q0=np.eye(p) * 1.5, m=1.3,
        A0=rng.normal(size=(n, p)), Q1=0.5 * (q1 + np.swapaxes(q1, 0, 1)), Q2=q2,
        eta=rng.normal(size=n) * 0.3)


def random_state(plant, rng, scale=1.0):
    return plant.initial_state(theta=plant.eta + scale * rng.uniform(-1, 1, plant.n),
                               theta_dot=scale * rng.normal(size=plant.n),
                               w=rng.normal(size=plant.p), v=rng.normal(size=plant.p))


def _available(backend):
    plant = LinkChainPlant(LinkChain.uniform(3, 1.0, 1.0, 0.8, 0.1))
    return plant.torque_kernel(backend) is not None


BACKENDS = [pytest.param(b, marks=pytest.mark.skipif(not _available(b), reason=f'no {b}'))
            for b in ('c', 'numba')]


def plants():
    yield LinkChainPlant(random_chain(9, 1), actuated_joints=[2, 5, 8])
    yield LinkChainPlant(random_chain(30, 2), eta=np.linspace(-0.5, 0.5, 30))
    yield load_scenario('leech').bundle.nonlinear
    yield BilinearPlant(random_bilinear(7, 3, 2, 3))
    yield BilinearPlant(random_bilinear(12, 12, 1, 4))
    yield BilinearPlant(load_scenario('leech').bundle.bilinear)


@pytest.mark.parametrize('backend', BACKENDS)
@pytest.mark.parametrize('plant', list(plants()), ids=lambda p: f'{p.dynamics}-{p.n}')
def test_compiled_rhs_matches_numpy(plant, backend):
    kern = plant.torque_kernel(backend)
    assert kern.backend == backend and kern.compile_seconds >= 0.0
    rng = np.random.default_rng(plant.n)
    for _ in range(5):
        x = random_state(plant, rng)
        u = rng.normal(size=plant.n_actuators)
        want = Plant.rhs_torque(plant, 0.0, x, u)
        got = kern.rhs(x, u)
        assert rel(got, want) < TOL
        np.testing.assert_array_equal(got[:plant.n], x[plant.n:2 * plant.n])
        np.testing.assert_array_equal(got[2 * plant.n:2 * plant.n + plant.p], x[-plant.p:])
    # Read-only, strided and integer inputs are converted, not rejected or recompiled.
    x.setflags(write=False)
    np.testing.assert_array_equal(kern.rhs(x, np.zeros(plant.n_actuators, dtype=int)),
                                  kern.rhs(x.copy(), np.zeros(plant.n_actuators)))


@pytest.mark.parametrize('backend', BACKENDS[1:])
def test_chain_sweeps_are_the_dense_appendix_matrices(backend):
    # F q and F^T g by sweeps (joint constraints + centre of mass) equal the dense F of
    # appendix 6.2 for a non-uniform chain, and H = F^T M F (the identity the kernel uses).
    from rectifier_ros.kernels import link_chain_numba as lk
    chain = random_chain(11, 5)
    rng = np.random.default_rng(5)
    q = rng.normal(size=11) + 1j * rng.normal(size=11)
    args = (as_f64(chain.masses), as_f64(chain.half_lengths), chain.m, q.real.copy(),
            q.imag.copy())
    re, im = np.empty(11), np.empty(11)
    lk.f_apply(*args, re, im)
    assert rel(re + 1j * im, chain.F @ q) < TOL
    lk.ft_apply(*args, re, im)
    assert rel(re + 1j * im, chain.F.T @ q) < TOL
    assert rel(chain.F.T @ np.diag(chain.masses) @ chain.F, chain.H) < TOL


def stepper_pair(plant, x0, backend, dt=1e-3):
    fast = PlantStepper(plant, dt, x0=x0, compiled=backend)
    slow = PlantStepper(plant, dt, x0=x0, compiled=False)
    assert fast.compiled and fast.backend == backend and not slow.compiled
    return fast, slow


@pytest.mark.parametrize('backend', BACKENDS)
@pytest.mark.parametrize('plant', list(plants())[::2], ids=lambda p: f'{p.dynamics}-{p.n}')
def test_compiled_steps_match_python_rk4(plant, backend):
    rng = np.random.default_rng(11)
    x0 = random_state(plant, rng, 0.3)
    ell = plant.n_actuators
    # The leech (n = 18) plans torques of ~2e-5 N m; the random plants are of order one.
    scale = 1e-6 if plant.n == 18 else 0.1
    u0 = scale * rng.normal(size=ell)
    fast, slow = stepper_pair(plant, x0, backend)
    for st in (fast, slow):
        st.step(u=u0, n=7)                                   # held
        st.step(u=lambda t: u0 * np.cos(3 * t), n=5)         # u(t) at the stages
        st.step()                                            # zero input, one step
    assert fast.steps == slow.steps == 13
    assert fast.t == slow.t
    assert rel(fast.x, slow.x) < TOL
    np.testing.assert_allclose(fast.u, slow.u, rtol=TOL, atol=0.0)


@pytest.mark.parametrize('backend', BACKENDS)
@pytest.mark.parametrize('blended', [False, True])
def test_servo_runs_compiled_as_affine_feedback(blended, backend):
    # The plant node's shape mode: a JointServo around a moving (or blended) reference.
    # Compiled, the servo is u = U(t) - G x at every stage; in Python, control(t, x).
    bundle = load_scenario('leech').bundle
    plant, model = bundle.nonlinear, bundle.bilinear
    kp, kd = servo_gains(model.J, plant.B, model.D, 200.0, 1.0)
    ell = plant.n_actuators
    rng = np.random.default_rng(2)
    ref = HeldReference(0.1 * rng.normal(size=ell), rng.normal(size=ell), 0.002, 0.01,
                        u_ff=1e-6 * rng.normal(size=ell), phi_ddot=rng.normal(size=ell))
    if blended:
        ref = BlendedReference(ref, HeldReference(np.zeros(ell)), 0.003, 0.004)
    servos = [JointServo(plant.B, kp, kd, plant.n, ref) for _ in range(2)]
    fast, slow = stepper_pair(plant, plant.initial_state(), backend)
    for st, servo in zip((fast, slow), servos):
        for _ in range(3):
            st.step(control=servo, n=6)
    assert rel(fast.x, slow.x) < TOL
    np.testing.assert_allclose(fast.u, slow.u, rtol=TOL, atol=TOL * np.abs(slow.u).max())
    # The vectorized reference is the scalar one, sample by sample.
    times = np.linspace(-0.001, 0.02, 23)
    pos, vel = ref.sample(times)
    np.testing.assert_allclose(pos, [ref.position(t) for t in times], rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(vel, [ref.velocity(t) for t in times], rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize('backend', BACKENDS)
def test_compiled_divergence_keeps_last_finite_state(backend):
    # dt far beyond the stability limit: both paths fail at the same step, keep the same
    # last finite state and count the same steps.
    plant = LinkChainPlant(random_chain(6, 7))
    x0 = random_state(plant, np.random.default_rng(7), 0.3)
    fast, slow = stepper_pair(plant, x0, backend, dt=5.0)
    errors = []
    for st in (fast, slow):
        with pytest.raises(SimulationDivergedError) as info:
            st.step(u=np.ones(plant.n_actuators), n=50)
        errors.append(str(info.value))
        assert np.all(np.isfinite(st.x))
    assert 0 < fast.steps == slow.steps < 50
    assert errors[0] == errors[1]
    # Each unstable step multiplies rounding differences by |R(h lambda)| (RK4 polynomial,
    # ~1e2-1e3 here), so the last finite states agree to ~1e-9, not to 1e-12.
    assert rel(fast.x, slow.x) < 1e-6


@pytest.mark.skipif(not any(_available(b) for b in ('c', 'numba')), reason='no kernel')
def test_simulate_gives_the_same_average_speed_compiled():
    # simulate() steps the torque-driven plant through the kernel; PlantStepper with
    # compiled=False is the reference, same dt and inputs (leech, 6 links).
    sc = load_scenario('leech', {'n_links': 6})
    gait = solve_optimal_gait(sc.model, 'power', -0.05, frequency=20.0).gait
    res = simulate(sc.bundle.nonlinear, gait, periods=2, dt=2e-3)
    st = PlantStepper(sc.bundle.nonlinear, res.dt, compiled=False)
    steps = int(round(2 * gait.period / res.dt))
    st.step(u=lambda t: gait.sample(t)['u'], n=steps)
    assert rel(res.w[-1], st.w) < 1e-10
    assert res.nfev == 4 * steps


@pytest.mark.parametrize('backend', BACKENDS)
def test_bad_servo_output_is_rejected_naming_it(backend):
    plant = LinkChainPlant(random_chain(4, 8))

    class Bad(JointServo):
        def affine(self, times, size):
            U, G = super().affine(times, size)
            return U[:, :1], G

    kp = np.eye(plant.n_actuators)
    st = PlantStepper(plant, 1e-3, compiled=backend)
    with pytest.raises(InvalidArgumentError, match='control.affine'):
        st.step(control=Bad(plant.B, kp, kp, plant.n, HeldReference(np.zeros(3))), n=2)
    assert st.steps == 0


def _run(code, **env):
    full = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT, os.environ.get('PYTHONPATH', '')]))
    full.update(env)
    proc = subprocess.run([sys.executable, '-c', code], env=full, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


FALLBACK = (
    'import numpy as np\n'
    'from rectifier_ros.core.plant import BilinearPlant\n'
    'from rectifier_ros.core.stepper import PlantStepper\n'
    'from rectifier_ros.scenarios import load_scenario\n'
    'b = load_scenario("leech", {"n_links": 5}).bundle\n'
    'for p in (b.nonlinear, BilinearPlant(b.bilinear)):\n'
    '    assert p.torque_kernel() is None\n'
    '    st = PlantStepper(p, 1e-3)\n'
    '    assert not st.compiled and st.backend == "numpy"\n'
    '    st.step(u=np.full(4, 1e-7), n=3)\n'
    '    assert st.steps == 3\n'
    '    print("problems:", p.kernel_problems)\n')


NUMBA_CACHE = (
    'from rectifier_ros.core.plant import BilinearPlant\n'
    'from rectifier_ros.kernels import bilinear_numba, link_chain_numba\n'
    'from rectifier_ros.scenarios import load_scenario\n'
    'b = load_scenario("leech", {"n_links": 4}).bundle\n'
    'for p in (b.nonlinear, BilinearPlant(b.bilinear)):\n'
    '    assert p.torque_kernel("numba").backend == "numba"\n'
    'for m in (bilinear_numba, link_chain_numba):\n'
    '    for f in (m.rk4_run, m.rhs):\n'
    '        s = f.stats\n'
    '        print(m.__name__, f.__name__, sum(s.cache_hits.values()),'
    ' sum(s.cache_misses.values()))\n')


@pytest.mark.parametrize('backend', BACKENDS[1:])
def test_one_numba_rk4_driver_serves_both_plants_from_the_disk_cache(backend, tmp_path):
    # One loop (kernels/rk4.py) compiled around each plant's right-hand side ...
    from rectifier_ros.kernels import bilinear_numba, link_chain_numba, rk4
    code = bilinear_numba.rk4_run.py_func.__code__
    assert code is link_chain_numba.rk4_run.py_func.__code__
    assert code.co_filename == rk4.__file__
    # numba keys its cache on the closure: the right-hand side (by name) and the hash of
    # its source file, so an edited right-hand side is not loaded stale.
    for module in (bilinear_numba, link_chain_numba):
        with open(module.__file__, 'rb') as f:
            revision = hashlib.sha256(f.read()).hexdigest()
        cells = [c.cell_contents for c in module.rk4_run.py_func.__closure__]
        assert module._rhs in cells and revision in cells
    # ... and cached: a second process (fresh cache directory) compiles nothing.
    first = _run(NUMBA_CACHE, NUMBA_CACHE_DIR=str(tmp_path)).split()
    second = _run(NUMBA_CACHE, NUMBA_CACHE_DIR=str(tmp_path)).split()
    assert len(first) == len(second) == 16
    assert first[3::4] == ['1'] * 4 and second[2::4] == ['1'] * 4, (first, second)
    assert second[3::4] == ['0'] * 4, second


def test_numpy_fallback_when_no_backend_is_wanted_or_available(tmp_path):
    # RECTIFIER_KERNEL=numpy: no kernel, PlantStepper integrates in Python.
    assert 'problems: []' in _run(FALLBACK, RECTIFIER_KERNEL='numpy')
    # A C compiler that fails (fresh cache, so it must build) and numba ruled out: the
    # plants fall back to numpy and say why.
    out = _run(FALLBACK, RECTIFIER_KERNEL='auto', RECTIFIER_NUMBA='0', CC='false',
               RECTIFIER_KERNEL_CACHE=str(tmp_path))
    assert 'c: C compiler false failed' in out
    # numba ruled out: its kernel modules refuse to import.
    out = _run('try:\n    import rectifier_ros.kernels.link_chain_numba\n'
               'except ImportError as exc:\n    print("refused:", exc)\n', RECTIFIER_NUMBA='0')
    assert 'refused: numba is not available' in out


def test_unknown_backend_is_rejected_naming_the_variable(monkeypatch):
    monkeypatch.setenv('RECTIFIER_KERNEL', 'fortran')
    with pytest.raises(InvalidArgumentError, match="RECTIFIER_KERNEL must be one of .*'fortran'"):
        LinkChainPlant(random_chain(3, 9)).torque_kernel()
