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
Nonlinear refinement benchmark: prints one JSON object.

For each scenario and objective, in one process: the bilinear plan, the two
speed-corrected baselines timed on their own (time scaling; re-planning at an
inflated target, each from a fresh periodic-motion cache), then the whole
refinement (:func:`rectifier_ros.refine.refine_gait`, baselines included),
with wall and CPU times (the machine is shared: CPU time is the steadier
figure), SQP iterations, speeds, costs, their ratio and the KKT residual.
``servo_speed``: the bilinear optimum's and the refined gait's speed on the
nonlinear plant behind plant_sim's PD joint servo (bandwidth 200 and
1000 rad/s; ``+ff``: with the gait's torque as feedforward, as plant_sim adds
the commands' effort), an independent check of the joint-prescribed motion.

    python bench/bench_refine.py --scenarios leech --objectives power,shape_rate
"""

import argparse
import json
import os
import sys
import time

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
os.environ.setdefault('OMP_NUM_THREADS', '1')
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import machine  # noqa: E402
from rectifier_ros.core.objectives import make_objective  # noqa: E402
from rectifier_ros.core.threads import limit_blas_threads  # noqa: E402
from rectifier_ros.refine import refine_gait  # noqa: E402
from rectifier_ros.refine.baselines import Evaluator, replanned, time_scaled  # noqa: E402
from rectifier_ros.refine.chain import PrescribedJointChain  # noqa: E402
from rectifier_ros.refine.collocation import PeriodicCollocation  # noqa: E402
from rectifier_ros.refine.fourier import polynomial_terms  # noqa: E402
from rectifier_ros.refine.servo_check import servo_speed  # noqa: E402
from rectifier_ros.scenarios import load_scenario  # noqa: E402


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t0):
    return {'wall': round(time.perf_counter() - t0[0], 4),
            'cpu': round(time.process_time() - t0[1], 4)}


def run_case(name, objective):
    """Plan, time the baselines alone, then the refinement; return a JSON-able dict."""
    sc = load_scenario(name, {'objective': objective})
    t0 = _clock()
    result = sc.plan()
    plan_time = _since(t0)
    gait = result.raise_for_status()
    kw = sc.solve_kwargs()
    plant, model = sc.bundle.nonlinear, sc.model

    def replan(speed):
        return sc.plan(speed=speed).raise_for_status()

    def evaluator():
        col = PeriodicCollocation(PrescribedJointChain(plant),
                                  polynomial_terms(make_objective(objective), model), 17)
        return Evaluator(col)
    target = gait.speed_target
    t0 = _clock()
    ev = evaluator()
    scale, motion, _ = time_scaled(ev, gait, target)
    t_scaled = _since(t0)
    t0 = _clock()
    ev = evaluator()
    first = ev.gait_motion(gait)
    planned, _, motion2, _ = replanned(ev, replan, target, first.speed)
    t_replan = _since(t0)
    out = refine_gait(plant, model, gait, replan=replan, max_amplitude=kw.get('max_amplitude'),
                      amplitude_measure=kw.get('amplitude_measure', 'shape_norm'))
    s = out.summary()
    steps = s.pop('steps')
    servo = {}
    for label, g in (('bilinear_optimum', gait), ('refined', out.gait)):
        if g is not None:
            servo[label] = {f'{bw:g}{"+ff" if ff else ""}': servo_speed(plant, model, g, bw, ff)
                            for bw in (200.0, 1000.0) for ff in (False, True)}
    return {'scenario': name, 'objective': objective, 'plan_time': plan_time,
            'time_scaling': {'time': t_scaled, 'scale': scale, 'cost': motion.cost,
                             'speed': motion.speed},
            'replanning': {'time': t_replan, 'planned_speed': planned, 'cost': motion2.cost,
                           'speed': motion2.speed},
            'refine': {'wall': round(out.refine_time, 4), 'cpu': round(out.refine_cpu_time, 4),
                       'frequency': None if out.gait is None else out.gait.omega,
                       'frequency_bilinear': gait.omega, **s, 'sqp_steps': len(steps)},
            'servo_speed': servo}


def main(argv=None):
    """Run the cases and print one JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--scenarios', default='leech,leech_bow')
    parser.add_argument('--objectives', default='power,shape_rate,torque,torque_rate')
    args = parser.parse_args(argv)
    limit_blas_threads(1)
    info = machine()
    cases = [run_case(sc, obj) for sc in args.scenarios.split(',')
             for obj in args.objectives.split(',')]
    info['load_average_end'] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps({'machine': info, 'cases': cases}, indent=1, default=float))
    return 0


if __name__ == '__main__':
    sys.exit(main())
