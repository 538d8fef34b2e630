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

"""``plan`` and ``simulate`` with ``--yaw-rate``: turning gaits of the body-frame link chain."""

from pathlib import Path

import numpy as np

from . import EXIT_OK, EXIT_PROBLEM
from ..core.errors import RectifierValueError


def turn_plan(scenario, yaw_rate):
    """Plan the turning gait of a link chain scenario (models.link_chain.turning.plan_turn)."""
    if scenario.family != 'link_chain':
        raise RectifierValueError(f'--yaw-rate needs a link_chain scenario; {scenario.name!r} '
                                  f'is {scenario.family!r}')
    from ..models.link_chain.turning import plan_turn
    bundle = scenario.bundle
    model = bundle.bilinear
    return plan_turn(bundle.extras['chain'], np.array(bundle.info['eta']),
                     scenario.planning['speed'], yaw_rate, scenario.solve_kwargs(),
                     actuated_joints=bundle.info['actuated_joints'],
                     actuator_names=model.actuator_names)


def _payload(scenario, tp):
    payload = {'scenario': scenario.name, **tp.result.summary(), **tp.summary(),
               'frame': 'body'}
    payload['speed_predicted'] = tp.speed_predicted
    payload['speed_target'] = tp.speed_target
    return payload


def _text(scenario, tp, payload, describe):
    return (f'{scenario.name}: {tp.result.status} -- {tp.result.message}\n'
            f'{describe(payload)}\n'
            f'yaw rate    {tp.yaw_rate_predicted:.6g} rad/s predicted, '
            f'{tp.yaw_rate_target:.6g} target (curvature {tp.curvature:.6g} 1/m)')


def plan(args, scenario, output, describe):
    """
    Plan a turning gait: the plan payload plus yaw rate target, prediction, curvature.

    ``describe(payload) -> str`` renders the gait (:func:`.gait.gait_text`).
    """
    tp = turn_plan(scenario, args.yaw_rate)
    payload = _payload(scenario, tp)
    output.emit(payload, _text(scenario, tp, payload, describe))
    return EXIT_OK if tp.result.status == 'ok' else EXIT_PROBLEM


def simulate(args, scenario, output, describe):
    """Plan a turning gait and simulate it in the body frame (bilinear or nonlinear)."""
    from ..core import simulate as sim
    from ..core.plant import BilinearPlant
    from ..models.link_chain.body_frame import BodyFrame, BodyFramePlant
    tp = turn_plan(scenario, args.yaw_rate)
    bundle = scenario.bundle
    chain = bundle.extras['chain']
    if args.dynamics == 'nonlinear':
        plant = BodyFramePlant(chain, tp.eta, bundle.info['actuated_joints'],
                               tp.model.actuator_names)
    else:
        plant = BilinearPlant(tp.model)
    run = sim.simulate(plant, tp.result.gait, periods=args.periods, mode=args.input,
                       dt=args.dt, method=args.method or 'rk4')
    average = run.average_velocity()
    payload = _payload(scenario, tp)
    payload.update({'dynamics': args.dynamics, 'input': args.input, 'periods': args.periods,
                    'speed_average': float(average[0]),
                    'velocity_average': [float(x) for x in average],
                    'yaw_rate_average': float(average[2] / tp.yaw_radius)})
    if args.plot:
        from ..plots.turning import path_figure
        name = f'{scenario.name}_path_{args.dynamics}.png'
        payload['figures'] = [path_figure(BodyFrame(chain, tp.eta), run,
                                          Path(args.plot) / name,
                                          title=f'{scenario.name}: yaw rate {args.yaw_rate:g} '
                                          f'rad/s ({args.dynamics})')]
    text = (_text(scenario, tp, payload, describe)
            + f'\nsimulated ({args.dynamics}, {args.input} input, {args.periods} periods): '
            f'speed {average[0]:.6g} m/s, yaw rate {payload["yaw_rate_average"]:.6g} rad/s')
    output.emit(payload, text)
    return EXIT_OK if tp.result.status == 'ok' else EXIT_PROBLEM
