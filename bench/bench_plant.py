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
Plant benchmark (the suite's ``plant`` section): right-hand side and RK4 step, numpy vs compiled.

In process, for the leech-like link chain of n links (``config/leech.yaml`` with
``n_links`` overridden, total mass and length kept), bilinear (2.6) and
nonlinear (2.3): the time of one right-hand side, of one 1 kHz RK4 step as the
plant node takes it (held input, one step per call and ten per call), and of
ten steps behind the joint servo (shape mode); the numpy path
(``compiled=False``: the code before the kernels) against each compiled
backend (C, numba), in the same run.  Inputs are the fixed-frequency
(22 rad/s) optimal torques of the chain at a quarter amplitude (see
:func:`plants`), from rest, 250 steps per repetition.  Also
the build / cache-load time and RSS cost of each backend (fresh processes) and
the real-time factor of the ``plant_sim`` node process (``real_time_factor:
0``, torque input) read from its /diagnostics, per backend for n = 18.
"""

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from common import per_call
import numpy as np
from rectifier_ros.core.plant import BilinearPlant
from rectifier_ros.core.reference import HeldReference
from rectifier_ros.core.servo import JointServo, servo_gains
from rectifier_ros.core.stepper import PlantStepper, SimulationDivergedError
from rectifier_ros.scenarios import find_scenario, load_scenario

DT = 1e-3
STEPS = 250
OMEGA = 22.0


def plants(n):
    """
    Return ``({'nonlinear': plant, 'bilinear': plant}, gait)`` of the n-link leech.

    The gait is the optimal one at 22 rad/s scaled to a quarter of its amplitude
    (joint amplitudes ~0.1 rad): the bilinear model (2.6) holds for small
    oscillations only, and torque-driven at full amplitude some of these chains
    diverge physically within 0.25 s (the cost per step does not depend on it).
    """
    sc = load_scenario('leech', {'n_links': n})
    gait = sc.plan(frequency=OMEGA).gait.scaled(amplitude_scale=0.25)
    return {'nonlinear': sc.bundle.nonlinear, 'bilinear': BilinearPlant(sc.bundle.bilinear)}, gait


def _servo(plant, model):
    kp, kd = servo_gains(model.J, plant.B, model.D, 200.0, 1.0)
    ell = plant.n_actuators
    ref = HeldReference(np.zeros(ell), 0.01 * np.ones(ell), 0.0, 10.0)
    return JointServo(plant.B, kp, kd, plant.n, ref)


def bench_plant(plant, model, gait, repeat, backends=('c', 'numba')):
    """Figures of one plant: microseconds per RHS / RK4 step, numpy and each compiled backend."""
    t = np.arange(STEPS + 1) * DT
    U = np.ascontiguousarray(gait.sample(t)['u'])
    x0 = plant.initial_state()
    ref = PlantStepper(plant, DT, compiled=False)
    for k in range(STEPS // 2):
        ref.step(u=U[k])
    x_mid, u_mid = ref.x, U[STEPS // 2]
    want = plant.rhs_torque(0.0, x_mid, u_mid)
    out = {'n': plant.n, 'dynamics': plant.dynamics, 'steps_per_run': STEPS}
    calls = max(20, 4000 // plant.n)
    out['rhs_numpy_us'] = 1e6 * per_call(lambda: plant.rhs_torque(0.0, x_mid, u_mid), calls,
                                         repeat)
    servo = _servo(plant, model)
    finals = {}
    for label in ('numpy',) + tuple(backends):
        if label != 'numpy':
            kern = plant.torque_kernel(label)
            if kern is None:
                out[f'{label}_unavailable'] = plant.kernel_problems
                continue
            out[f'rhs_{label}_us'] = 1e6 * per_call(lambda: kern.rhs(x_mid, u_mid), calls,
                                                    repeat)
            out[f'rhs_{label}_vs_numpy_rel'] = float(
                np.max(np.abs(kern.rhs(x_mid, u_mid) - want)) / np.max(np.abs(want)))
        st = PlantStepper(plant, DT, compiled=False if label == 'numpy' else label)

        def single():
            st.reset(x0)
            for k in range(STEPS):
                st.step(u=U[k])

        def batch():
            st.reset(x0)
            for k in range(0, STEPS, 10):
                st.step(u=U[k], n=10)

        def servoed():
            st.reset(x0)
            for _ in range(0, STEPS, 10):
                st.step(control=servo, n=10)

        runs = {'step': single, 'step_batch10': batch, 'step_servo_batch10': servoed}
        for key, fn in runs.items():
            times = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                fn()
                times.append((time.perf_counter() - t0) / STEPS)
            out[f'{key}_{label}_us'] = 1e6 * statistics.median(times)
        out[f'rtf_{label}'] = DT / (1e-6 * out[f'step_{label}_us'])
        single()
        finals[label] = st.x
        if label != 'numpy':
            for key in runs:
                out[f'speedup_{key}_{label}'] = (out[f'{key}_numpy_us']
                                                 / out[f'{key}_{label}_us'])
            d = finals[label] - finals['numpy']
            out[f'trajectory_{label}_vs_numpy_rel'] = float(
                np.max(np.abs(d)) / max(np.max(np.abs(finals['numpy'])), 1e-300))
    # Intrinsic sensitivity: numpy again from x0 perturbed by 1e-14 (relative).  Long
    # chains amplify rounding quickly (n = 144: 1e-14 -> ~1e-4 in 0.25 s), so the
    # compiled-vs-numpy trajectory difference must be read against this, not 1e-12.
    st = PlantStepper(plant, DT, compiled=False)
    x1 = x0 + 1e-14 * np.maximum(np.abs(x0), 1.0) * np.random.default_rng(0).choice(
        (-1.0, 1.0), x0.size)
    st.reset(x1)
    for k in range(STEPS):
        st.step(u=U[k])
    out['trajectory_numpy_perturbed_1e-14_rel'] = float(
        np.max(np.abs(st.x - finals['numpy'])) / max(np.max(np.abs(finals['numpy'])), 1e-300))
    return out


_COMPILE_SCRIPT = r"""
import json, sys, time
backend = sys.argv[1]
t0 = time.perf_counter()
from rectifier_ros.core.plant import BilinearPlant
from rectifier_ros.scenarios import load_scenario
b = load_scenario('leech').bundle
def hwm():
    for line in open('/proc/self/status'):
        if line.startswith('VmHWM:'):
            return int(line.split()[1]) / 1024.0
out = {'backend': backend, 'rss_before_mb': hwm()}
for key, plant in (('nonlinear', b.nonlinear), ('bilinear', BilinearPlant(b.bilinear))):
    t0 = time.perf_counter()
    k = plant.torque_kernel(backend)
    out[key + '_s'] = time.perf_counter() - t0 if k is not None else None
    if k is None:
        out[key + '_problems'] = plant.kernel_problems
out['rss_after_mb'] = hwm()
print(json.dumps(out))
"""


def compile_times(cold=True, backends=('c', 'numba')):
    """Per backend: build/compile (empty cache) and cache-load times and RSS, fresh processes."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    result = {}
    for backend in backends:
        env = dict(os.environ)
        env['PYTHONPATH'] = os.pathsep.join([root, env.get('PYTHONPATH', '')]).rstrip(
            os.pathsep)
        with tempfile.TemporaryDirectory() as cache:
            if cold:
                env['NUMBA_CACHE_DIR'] = cache
                env['RECTIFIER_KERNEL_CACHE'] = cache
            for kind in (('cold', 'cached') if cold else ('cached',)):
                proc = subprocess.run([sys.executable, '-c', _COMPILE_SCRIPT, backend],
                                      env=env, capture_output=True, text=True, timeout=300)
                if proc.returncode != 0:
                    out = {'error': proc.stderr.strip().splitlines()[-1:]}
                else:
                    out = json.loads(proc.stdout.strip().splitlines()[-1])
                result[f'{backend}_{kind}'] = out
    return result


def scenario_file(n, directory):
    """Path of the leech scenario with ``n_links: n`` (total mass and length kept)."""
    src = find_scenario('leech')
    with open(src) as f:
        text = f.read()
    if n == 18:
        return str(src)
    path = os.path.join(directory, f'leech_{n}.yaml')
    with open(path, 'w') as f:
        f.write(text.replace('n_links: 18', f'n_links: {n}'))
    return path


def node_rtf(group, probe, n, dynamics, seconds, directory, backend='auto'):
    """Real-time factor of a plant_sim process running as fast as it can (rtf = 0)."""
    ns = f'/bench_rtf_{n}_{dynamics}_{backend}'
    env = {'RECTIFIER_KERNEL': backend}
    params = {'scenario': scenario_file(n, directory), 'dynamics': dynamics,
              'input_mode': 'torque', 'real_time_factor': 0.0, 'step_size': DT,
              'publish_rate': 100.0}
    proc = group.start('plant_sim', params, ns, env=env)
    try:
        res = _node_rtf(proc, probe, ns.strip('/'), seconds)
    finally:
        proc.stop()
    res.update({'n': n, 'dynamics': dynamics, 'backend': backend, 'peak_rss_mb': proc.peak_rss})
    return res


def _node_rtf(proc, probe, name, seconds):
    """Median achieved and capacity real-time factors over the diagnostics of a run."""
    values = probe.diagnostic(name, timeout=60.0)      # up and stepping
    if values is None:
        return {'error': 'no diagnostics within 60 s', 'output': proc.text(800)}
    achieved, capacity = [], []
    cpu0, t0 = proc.cpu_seconds(), time.monotonic()
    stamp = time.monotonic()
    deadline = stamp + seconds + 5.0
    while len(achieved) < max(2, int(seconds)) and time.monotonic() < deadline:
        values = probe.diagnostic(name, newer_than=stamp, timeout=3.0)
        if values is None:
            break
        stamp = time.monotonic()
        achieved.append(float(values['real_time_factor_achieved']))
        capacity.append(float(values['real_time_factor_capacity']))
    cpu = (proc.cpu_seconds() - cpu0) / (time.monotonic() - t0)
    if not achieved:
        return {'error': 'no diagnostics while stepping', 'output': proc.text(800)}
    return {'rtf_achieved': statistics.median(achieved),
            'rtf_capacity': statistics.median(capacity), 'samples': len(achieved),
            'cpu_share': cpu}


def run(quick, group, probe):
    """Run the plant section of the suite; return a JSON-able dict."""
    repeat = 3 if quick else 7
    sizes = [18] if quick else [18, 36, 72, 144]
    out = {'dt': DT, 'repeat': repeat, 'in_process': [], 'node': []}
    for n in sizes:
        pl, gait = plants(n)
        for dyn in ('nonlinear', 'bilinear'):
            try:
                res = bench_plant(pl[dyn], pl['bilinear'].model, gait, repeat,
                                  ('c',) if quick else ('c', 'numba'))
            except SimulationDivergedError as exc:
                res = {'n': n, 'dynamics': dyn, 'error': str(exc)}
            out['in_process'].append(res)
    out['kernel_load'] = compile_times(cold=not quick, backends=('c',) if quick else
                                       ('c', 'numba'))
    if quick:
        return out          # the stream section reports the node's capacity
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            for dyn in ('nonlinear', 'bilinear'):
                for backend in (('auto', 'numba', 'numpy') if n == 18 else ('auto',)):
                    out['node'].append(node_rtf(group, probe, n, dyn, 6, tmp, backend))
    return out
