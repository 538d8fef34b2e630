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
One plan of the ``gait_planner`` node, ROS-free: the job its worker thread runs.

:func:`run_plan` plans what the node's parameters ask for with the entry points of
``rectifier-gait plan``, so that node and command line give the same gait:

* a model that can turn (:func:`turn_refusal` is None: a link chain at a straight
  posture) is planned in the body frame by the turning planner
  (:func:`rectifier_ros.commands.turning.turn_plan`, a curved posture found by a root
  find, :mod:`rectifier_ros.models.link_chain.turning`) at *every* yaw rate, zero
  included, so that a yaw rate passing through zero moves the gait continuously (at
  zero the posture is straight and the curvature exactly 0);
* any other model keeps the scenario's own bilinear optimum (``Scenario.plan()``) and
  plans straight only;
* ``refine = 'nonlinear'`` plans the scenario's bilinear optimum and refines it on the
  nonlinear link chain (:func:`rectifier_ros.commands.refine.refine_scenario`, the entry
  of ``--refine nonlinear``), straight gaits only; the refinement's fields are added by
  :func:`rectifier_ros.commands.refine.apply`.

The result is a :class:`PlanProduct`: status, message, the gait to publish (None unless
``ok``), the JSON-able summary and the targets the gait was planned for (model axes).
"""

from dataclasses import dataclass, replace
import time

import numpy as np

from ..commands import refine as refinement
from ..commands.refine import refine_scenario
from ..commands.turning import turn_plan
from ..core.amplitude import gait_amplitudes
from ..core.errors import InvalidArgumentError, RectifierValueError

#: Values of the node's ``refine`` parameter.
REFINE_MODES = ('none', 'nonlinear')
#: Refinement figures copied from the refinement into the summary (CLI field names).
REFINE_FIELDS = ('speed_nonlinear', 'cost_bilinear_optimum', 'cost_speed_corrected',
                 'refine_iterations', 'refine_time')


@dataclass(frozen=True, eq=False)
class PlanProduct:
    """
    What one plan produced.

    ``status`` is the solver's (``ok``, ``infeasible``, ...) or ``refine_failed``;
    ``gait`` is the gait to publish (None unless ``ok``; a link chain's shape is its link
    angles, also for a gait planned in the body frame), ``summary`` the JSON-able fields
    of the plan.  ``speed_target`` and ``yaw_rate_target`` are what the
    gait was planned for, in the model's axes and sign.
    """

    status: str
    message: str
    summary: dict
    gait: object = None
    speed_target: float = float('nan')
    yaw_rate_target: float = 0.0


def turn_refusal(scenario):
    """Return why the scenario's model cannot plan a turning gait, or None if it can."""
    if scenario.family != 'link_chain':
        return (f'model {scenario.family!r} cannot turn: its bilinear model has no yaw axis '
                '(turning gaits are planned for link chains)')
    eta = np.asarray(scenario.bundle.info['eta'], dtype=float)
    if np.ptp(eta) > 1e-12:
        return (f'posture {scenario.bundle.info.get("posture")!r} cannot turn: turning gaits '
                'are planned about the straight posture (docs/steering.md)')
    return None


def run_plan(scenario, yaw_rate=0.0, refine='none'):
    """
    Plan the gait of ``scenario`` (module docstring); return a :class:`PlanProduct`.

    Raises :class:`~rectifier_ros.core.errors.RectifierValueError` for parameters
    that make no plan (a yaw rate on a model that cannot turn, a turning refinement,
    an unreachable yaw rate) and lets numerical exceptions through.
    """
    yaw_rate = float(yaw_rate)
    if refine not in REFINE_MODES:
        raise InvalidArgumentError(f'refine must be one of {", ".join(REFINE_MODES)}')
    refusal = turn_refusal(scenario)
    if refine == 'nonlinear':
        if yaw_rate != 0:
            raise InvalidArgumentError('refine nonlinear refines straight gaits only; set '
                                       'yaw_rate to 0 or refine to none')
        return _refined(scenario)
    if refusal is None:
        return _turning(scenario, yaw_rate)
    if yaw_rate != 0:
        raise InvalidArgumentError(f'yaw_rate {yaw_rate:g} rad/s refused: {refusal}')
    result = scenario.plan()
    summary = {**result.summary(), 'refine': 'none'}
    return PlanProduct(result.status, result.message, summary, gait=_ok_gait(result),
                       speed_target=float(scenario.planning['speed']))


def _ok_gait(result):
    return result.gait if result.status == 'ok' else None


def _turning(scenario, yaw_rate):
    start = time.perf_counter()
    try:
        tp = turn_plan(scenario, yaw_rate)
    except InvalidArgumentError as exc:
        # No gait at some curvature: the scenario's own optimum names the cause when it
        # fails too (infeasible, unbounded, ...); otherwise the turn is the problem.
        result = scenario.plan()
        if result.status == 'ok':
            raise
        summary = {**result.summary(), 'refine': 'none'}
        return PlanProduct(result.status, f'{result.message} (turning planner: {exc})',
                           summary, speed_target=float(scenario.planning['speed']))
    result = tp.result
    summary = {**result.summary(), **tp.summary(), 'frame': 'body', 'refine': 'none',
               'speed_target': tp.speed_target, 'speed_predicted': tp.speed_predicted,
               'solve_time': time.perf_counter() - start}     # every solve of the root finds
    gait = None if result.status != 'ok' else _link_angle_gait(scenario, tp)
    return PlanProduct(result.status, result.message, summary, gait=gait,
                       speed_target=tp.speed_target, yaw_rate_target=tp.yaw_rate_target)


def _link_angle_gait(scenario, tp):
    """
    Return the turning gait with the chain's link angles as its shape.

    theta = eta + T phi at a fixed heading (``BodyFrame``, models/link_chain/body_frame.py),
    the actuators' matrix ``chain.B @ B``: since chain.B^T T = I the actuator motion, the
    torques and hence the ``gait`` message are the body-frame gait's, and shapes, markers
    and the shape amplitude measures mean link angles as for every other link-chain gait.
    """
    from ..models.link_chain.body_frame import BodyFrame
    chain = scenario.bundle.extras['chain']
    frame = BodyFrame(chain, tp.eta)
    gait = tp.result.gait
    return replace(gait, theta_hat=frame.T @ gait.theta_hat, eta=np.asarray(tp.eta),
                   B=chain.B @ gait.B)


def _refined(scenario):
    result = scenario.plan()
    try:
        refined = refine_scenario(scenario, result)
    except RectifierValueError as exc:
        summary = {**result.summary(), 'refine': 'nonlinear'}
        return PlanProduct('refine_failed', f'refinement not possible: {exc}', summary,
                           speed_target=float(scenario.planning['speed']))
    summary = refinement.apply({**result.summary()}, refined)
    summary.pop('refinement', None)
    if refined.status == 'skipped':         # no bilinear optimum: the solver's status stays
        return PlanProduct(result.status, result.message, summary,
                           speed_target=float(scenario.planning['speed']))
    summary['refine_status'] = refined.status
    ok = summary['status'] == 'ok'
    return PlanProduct(summary['status'], summary['message'], summary,
                       gait=refined.gait if ok else None,
                       speed_target=float(refined.speed_target))


def check_turn(scenario, yaw_rate, refine, min_turn_radius):
    """
    Raise :class:`~rectifier_ros.core.errors.InvalidArgumentError` unless the yaw rate plans.

    A nonzero yaw rate needs a model that turns (:func:`turn_refusal`), no refinement
    (straight gaits only) and a turn radius ``|speed| / |yaw_rate|`` of at least
    ``min_turn_radius`` body lengths (0 = no bound; the turning planner then says
    whether it reaches the yaw rate).
    """
    yaw_rate = float(yaw_rate)
    if yaw_rate == 0:
        return
    refusal = turn_refusal(scenario)
    if refusal is not None:
        raise InvalidArgumentError(f'yaw_rate {yaw_rate:g} rad/s refused: {refusal}')
    if refine != 'none':
        raise InvalidArgumentError(f'yaw_rate {yaw_rate:g} rad/s refused: refine {refine} '
                                   'refines straight gaits only')
    speed = float(scenario.planning['speed'])
    length = float(scenario.bundle.extras['chain'].length)
    radius, floor = abs(speed / yaw_rate), float(min_turn_radius) * length
    if radius < floor:
        raise InvalidArgumentError(
            f'yaw_rate {yaw_rate:g} rad/s at speed {speed:g} m/s is a turn of radius '
            f'{radius:.4g} m, below min_turn_radius = {min_turn_radius:g} body lengths '
            f'({floor:.4g} m); turn slower or swim faster')


def amplitude_check(gait, values):
    """
    Check a gait against the node's small-oscillation bound.

    ``values`` holds ``max_shape_amplitude``, ``max_shape_amplitude_measure`` and
    ``allow_large_amplitude``.  Returns ``(fields, refusal)``: the answer's
    ``amplitude_check`` and ``max_actuator_amplitude``, and why the gait is refused
    (None if it is not).
    """
    measures = gait_amplitudes(gait)
    measure, bound = values['max_shape_amplitude_measure'], values['max_shape_amplitude']
    value = measures[measure]
    fields = {'amplitude_check': {'measure': measure, 'value': value, 'bound': bound,
                                  'allow_large_amplitude': values['allow_large_amplitude']},
              'max_actuator_amplitude': measures['actuator_max']}
    if value <= bound or values['allow_large_amplitude']:
        return fields, None
    return fields, (f'refused: {measure} amplitude {value:.6g} exceeds max_shape_amplitude = '
                    f'{bound:g}. The bilinear model (2.6) linearizes the dynamics about the '
                    'nominal posture and holds for small oscillations only, so the predicted '
                    'speed and cost of this gait cannot be trusted. Lower |speed|, bound the '
                    'optimization with max_amplitude (beta blend, 3.2), or set '
                    'allow_large_amplitude: true to accept it.')
