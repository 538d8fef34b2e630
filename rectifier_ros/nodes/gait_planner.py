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
The ``gait_planner`` node: globally optimal gaits (Theorem 1, eq. 3.8) for ROS 2.

A thin adapter: parameters -> :class:`~rectifier_ros.scenarios.Scenario` (model
built by :mod:`rectifier_ros.models.registry`) -> ``Scenario.plan()``
(:func:`~rectifier_ros.core.solver.solve_optimal_gait`) -> ``gait`` message
(:func:`~rectifier_ros.nodes.messages.gait_to_trajectory`).  No numerics here.

Parameters and their precedence (highest first):

1. explicit values: ``--params-file`` (``/**: ros__parameters:`` with nested
   family blocks, e.g. ``config/leech.yaml``), ``-p name:=value``,
   ``parameter_overrides``;
2. the shipped scenario named by ``scenario`` (a name such as ``leech`` or a
   path to a YAML file): its values become the declared defaults;
3. the schema defaults (:data:`~rectifier_ros.scenarios.PLANNING_PARAMETERS`,
   the family's ``PARAMETERS``, :data:`~.planner_params.NODE_PARAMETERS`).

``scenario`` (default ``''`` = none) and ``model`` (the family) are read-only.
``<family>.nominal_speed = 0`` follows ``speed``, as in the scenario loader.
A set of parameters is validated as a whole (cross checks, and the model is
built); an invalid set is rejected with the reason and the old values stay.
Several dependent values (``frequency_min`` and ``frequency_max``) must be
changed in one ``set_parameters_atomically`` call.

Interfaces (relative names, docs/ros.md): service ``~/plan_gait`` (std_srvs/Trigger,
JSON message); latched topics (reliable + transient local, depth 1) ``gait``
(JointTrajectory), ``gait_markers`` (MarkerArray: a link chain's body at a few phases,
``base_link``) and ``gait_target`` (TwistStamped: the REP 103 twist of ``base_link`` the
gait was planned for, stamped like its ``gait``); ``cmd_vel`` (TwistStamped or Twist);
``/diagnostics`` (:mod:`.planner_diagnostics`).

``cmd_vel`` is REP 103 (``linear.x > 0`` forward, ``angular.z > 0`` counter-clockwise),
converted here to the model's axes by :mod:`.twist_command`
(:mod:`rectifier_ros.models.base_link`): ``speed`` keeps the model's sign (leech:
``speed = -linear.x``), ``yaw_rate = angular.z``.  A command is written to ``speed`` and
``yaw_rate`` when its (rate-limited) re-plan runs; speeds below ``cmd_vel_deadband`` are
ignored, non-finite values and commands that cannot be planned (across the swimming
axis, a turn tighter than ``min_turn_radius``, out of range) rejected; all counted.
Which planner runs (the body-frame turning planner for a straight link chain, at every
yaw rate; the scenario's optimum otherwise; ``refine``) is :mod:`.plan_job`'s.

Plan outcomes (``status`` in the JSON): ``ok``, ``invalid`` (the parameters do
not make a problem), ``infeasible``, ``unbounded``, ``boundary`` (optimum at an
end of the searched range), ``amplitude`` (refused by the small-oscillation
bound), ``failed`` (numerical failure), ``error`` (internal, logged).  Only
``ok`` publishes; otherwise the last good gait stays latched
(``refine_failed``: the refinement failed, the bilinear gait is not published).

Plans never block the executor: each runs in the worker thread
(:class:`~rectifier_ros.core.plan_worker.PlanWorker`), which hands the
outcome back through a guard condition; the executor publishes it and answers
the service calls waiting for it (:mod:`.deferred_service`).  A newer plan
request supersedes an older one: a request not yet started is dropped, a
running one finishes and its result is discarded; either way its service
calls are answered with the outcome of the newest plan, and
``plans_superseded`` counts it.  An ``ok`` service answer is sent after the
gait is published; the diagnostics and the result's log line follow.  Rate
limiting, the 1 Hz diagnostics timer excepted, uses wall time (steady clock),
also under ``use_sim_time``.
"""

from dataclasses import dataclass, replace as dc_replace
import json
import math
import sys
import time
import traceback

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from .deferred_service import DeferredService
from .markers import envelope_markers
from .messages import below_speed_floor, check_names, cmd_vel_twist, gait_to_trajectory
from .messages import MAX_JOINTS, MAX_POINTS, twist_stamped
from .model_params import build_bundle, bundle_key, declare_default, declare_model_parameters
from .model_params import freeze, resolve
from .plan_answer import answer_text
from .plan_job import amplitude_check, check_turn, run_plan
from .plan_requests import PlanRequests
from .planner_diagnostics import diagnostic_status, latched_fields
from .planner_params import NODE_PARAMETERS, READ_ONLY, REPLAN_NAMES
from .ros_util import add_validator, diagnostic_array, LATCHED_QOS, parameter_values
from .ros_util import run_node, STREAM_SUB_QOS
from .twist_command import gait_twist, model_command, NONFINITE, OK, REJECTED
from ..core.errors import InvalidArgumentError, RectifierValueError
from ..core.plan_worker import PlanOutcome, PlanWorker
from ..core.threads import limit_blas_threads
from ..core.validation import check_frequency_range
from ..models.base_link import base_link_axes
from ..models.body_points import gait_shapes
from ..scenarios import check_planning, PLANNING_PARAMETERS, Scenario

#: ``header.frame_id`` of ``gait_target`` (REP 105 ``base_link``).
BASE_FRAME = 'base_link'
DIAGNOSTICS_PERIOD = 1.0
#: Phases of one period shown on ``gait_markers`` (the body envelope of a gait).
ENVELOPE_PHASES = 4
BUNDLE_CACHE = 4


@dataclass(frozen=True, eq=False)
class _Config:
    scenario: Scenario
    values: dict
    axes: object


class GaitPlanner(Node):
    """
    The gait planner node (see the module docstring).

    Keyword arguments go to ``rclpy.node.Node`` (``context``, ``namespace``,
    ``cli_args``, ``parameter_overrides``).  A parameter set that does not
    make a model raises a :class:`~rectifier_ros.core.errors.RectifierValueError`.
    """

    def __init__(self, **kwargs):
        self._worker = PlanWorker(self._notify_done)
        self._requests = PlanRequests()
        self._counts = dict.fromkeys(
            ('plan_attempts', 'plans_served', 'plan_failures', 'plans_superseded',
             'rejected_parameter_sets', 'cmd_vel_received', 'cmd_vel_ignored_deadband',
             'cmd_vel_ignored_nonfinite', 'cmd_vel_unchanged', 'cmd_vel_rejected',
             'replans_coalesced'), 0)
        super().__init__('gait_planner', **kwargs)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._bundles = {}
        self._candidate = None
        self._suppress_replan = False
        self._pending_reasons = set()
        self._pending_command = None
        self._trailing_timer = None
        self._last_auto = -math.inf
        self._last = None
        self._gait = None
        self._target = None
        self._latched = {}
        self._scenario_path = None
        self._family = None
        try:
            values = self._declare_parameters()
            self._config = self._configure(values)
        except Exception:
            self.destroy_node()
            raise
        self._gait_pub = self.create_publisher(JointTrajectory, 'gait', LATCHED_QOS)
        self._envelope_pub = self.create_publisher(MarkerArray, 'gait_markers', LATCHED_QOS)
        self._target_pub = self.create_publisher(TwistStamped, 'gait_target', LATCHED_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._done_guard = self.create_guard_condition(self._on_plan_done)
        self._service = DeferredService(self, Trigger, '~/plan_gait', self._on_plan_gait)
        self._cmd_vel_sub = None
        self._subscribe_cmd_vel(values['cmd_vel_stamped'])
        self._replan_guard = self.create_guard_condition(self._on_replan_guard)
        self._deferred = []
        self._diagnostics_due = False
        self._deferred_guard = self.create_guard_condition(self._on_deferred_guard)
        self.create_timer(DIAGNOSTICS_PERIOD, self._on_diagnostics_timer)
        add_validator(self, self._validate)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        if values['plan_on_start']:
            self._one_shot(0.0, lambda: self._plan('start', automatic=True))

    # -- public state -----------------------------------------------------------------
    @property
    def counts(self):
        """Return a copy of the counters reported on /diagnostics."""
        return dict(self._counts, plans_superseded=self._requests.superseded)

    @property
    def last_outcome(self):
        """Return the :class:`PlanOutcome` of the last plan attempt, or None."""
        return self._last

    @property
    def gait(self):
        """Return the last published :class:`~rectifier_ros.core.gait.Gait`, or None."""
        return self._gait

    @property
    def target(self):
        """Return ``(speed, yaw_rate)`` (model axes) the latched gait was planned for, or None."""
        return self._target

    @property
    def axes(self):
        """Return the :class:`~rectifier_ros.models.base_link.BaseLinkAxes` of the model."""
        return self._config.axes

    @property
    def planning(self):
        """Whether a plan is running or waiting in the worker thread."""
        return bool(self._requests)

    @property
    def model(self):
        """Return the bilinear rectifier that the next plan uses."""
        return self._config.scenario.model

    # -- parameters -------------------------------------------------------------------
    def _declare_parameters(self):
        specs = {s.name: s for s in PLANNING_PARAMETERS}
        scenario_spec = dc_replace(specs['scenario'], description=(
            'shipped scenario name (config/<name>.yaml) or path of a scenario YAML: its '
            'values are the defaults of the other parameters (explicit values win); '
            '"" = schema defaults'))
        model_spec = dc_replace(specs['model'], description=(
            'model family; its parameters are declared as <model>.<name>'))
        source = declare_model_parameters(self, scenario_spec, model_spec)
        self._scenario_path, self._family = source.path, source.family
        for spec in PLANNING_PARAMETERS:
            if spec.name not in READ_ONLY:
                upper = MAX_POINTS if spec.name == 'samples_per_cycle' else None
                declare_default(self, spec, source.defaults, source.path, upper=upper)
        for spec in NODE_PARAMETERS:
            declare_default(self, spec, source.defaults, source.path)
        return parameter_values(self)

    def _bundle(self, family, params):
        key = bundle_key(family, params)
        if key not in self._bundles:
            bundle = build_bundle(family, params)
            while len(self._bundles) >= BUNDLE_CACHE:
                self._bundles.pop(next(iter(self._bundles)))
            self._bundles[key] = bundle
        return self._bundles[key]

    def _configure(self, values):
        """Check a whole parameter set and build its model; raise with the reason."""
        family = self._family
        planning = check_planning({s.name: values[s.name] for s in PLANNING_PARAMETERS})
        lo, hi = planning['frequency_min'], planning['frequency_max']
        if lo > 0 and hi > 0:
            check_frequency_range((lo, hi))
        if planning['samples_per_cycle'] > MAX_POINTS:
            raise InvalidArgumentError(f'samples_per_cycle must be at most {MAX_POINTS}')
        for spec in NODE_PARAMETERS:
            spec.check(values[spec.name])
        deadband = values['cmd_vel_deadband']
        if below_speed_floor(planning['speed'], deadband):
            raise InvalidArgumentError(
                f'speed {planning["speed"]:g} m/s is refused: |speed| must be at least '
                f'cmd_vel_deadband = {deadband:g} m/s (the floor of cmd_vel too; a slower '
                'gait barely moves the body)')
        params = resolve(family, values, planning['speed'])
        bundle = self._bundle(family, params)
        names = tuple(values['joint_names'])
        count = bundle.bilinear.n_actuators
        if count > MAX_JOINTS:
            raise InvalidArgumentError(f'{family}: {count} actuators; the gait message '
                                       f'carries at most {MAX_JOINTS}')
        if names:
            check_names(names)
            if len(names) != count:
                raise InvalidArgumentError(
                    f'joint_names has {len(names)} entries; the {family} model has {count} '
                    f'actuators ({", ".join(bundle.bilinear.actuator_names)})')
            bundle = dc_replace(bundle, bilinear=bundle.bilinear.replace(actuator_names=names))
        scenario = Scenario(name=planning['scenario'] or family, path=self._scenario_path,
                            family=family, planning=planning, model_parameters=params,
                            _bundle=bundle)
        check_turn(scenario, values['yaw_rate'], values['refine'], values['min_turn_radius'])
        return _Config(scenario=scenario, values=dict(values), axes=base_link_axes(bundle))

    def _validate(self, candidate, changed):
        try:
            config = self._configure(candidate)
        except ValueError:
            self._candidate = None
            raise
        key = tuple(sorted((k, freeze(v)) for k, v in candidate.items()))
        self._candidate = (key, config)

    def _on_parameters_set(self, params):
        try:
            values = parameter_values(self)
            old = self._config.values
            key = tuple(sorted((k, freeze(v)) for k, v in values.items()))
            if self._candidate is not None and self._candidate[0] == key:
                self._config = self._candidate[1]
            else:
                self._config = self._configure(values)
            self._candidate = None
            if values['cmd_vel_stamped'] != self._cmd_vel_stamped:
                self._subscribe_cmd_vel(values['cmd_vel_stamped'])
            # Only values that changed re-plan: setting a parameter to its value does not.
            names = {p.name for p in params
                     if freeze(values.get(p.name)) != freeze(old.get(p.name))}
            relevant = any(n in REPLAN_NAMES or n.startswith(f'{self._family}.')
                           for n in names)
            if relevant and values['replan_on_change'] and not self._suppress_replan:
                self._replan_guard.trigger()
        except Exception:  # noqa: B902 - a callback must never raise
            self.get_logger().error('adopting parameters failed:\n' + traceback.format_exc())

    def set_parameters(self, parameter_list):
        """Set parameters (rclpy semantics), counting rejected sets for /diagnostics."""
        results = super().set_parameters(parameter_list)
        self._counts['rejected_parameter_sets'] += sum(not r.successful for r in results)
        return results

    def set_parameters_atomically(self, parameter_list):
        """Set parameters atomically (rclpy semantics), counting a rejection."""
        result = super().set_parameters_atomically(parameter_list)
        self._counts['rejected_parameter_sets'] += int(not result.successful)
        return result

    def destroy_node(self):
        """Destroy the node (rclpy semantics); the worker thread ends after its plan."""
        self._worker.stop()
        return super().destroy_node()

    # -- planning ---------------------------------------------------------------------
    def _guarded(self, fn, what):
        try:
            fn()
        except Exception:  # noqa: B902 - no exception may escape into the executor
            self.get_logger().error(f'{what} failed:\n' + traceback.format_exc())

    def _one_shot(self, delay, fn):
        holder = []

        def fire():
            timer = holder[0]
            timer.cancel()
            self.destroy_timer(timer)
            self._guarded(fn, 'timer callback')

        holder.append(self.create_timer(max(float(delay), 1e-4), fire, clock=self._steady))
        return holder[0]

    def _failure(self, status, reason, trigger, summary=None):
        payload = dict(summary or {})
        payload.update(status=status, message=reason, trigger=trigger, published=False,
                       latched_gait=self._gait is not None)
        return PlanOutcome(False, status, payload)

    def _plan(self, trigger, automatic=False, reply=None):
        """
        Hand a plan with the current parameters to the worker thread; never raise.

        The outcome comes back in :meth:`_on_plan_done`; ``reply`` (a service
        :class:`~.deferred_service.Reply`) is answered with it.  Requests that
        have not finished are superseded by this one.
        """
        if automatic:
            self._last_auto = time.monotonic()
        self._counts['plan_attempts'] += 1
        config = self._config
        values = config.values
        key = self._requests.add(trigger, config, reply, running=self._worker.running)
        log = self.get_logger()
        (log.debug if trigger == 'service' else log.info)(
            f'planning ({trigger}): {config.scenario.family}, objective {values["objective"]}, '
            f'speed {values["speed"]:g}, yaw rate {values["yaw_rate"]:g}, refine '
            f'{values["refine"]}')
        self._worker.submit(key, lambda: run_plan(config.scenario, values['yaw_rate'],
                                                  values['refine']))

    def _notify_done(self):
        """Wake the executor for a finished plan (called in the worker thread)."""
        try:
            self._done_guard.trigger()
        except Exception:  # noqa: B902 - the node was destroyed while the plan ran
            pass

    def _on_plan_done(self):
        """Guard condition of the worker: take finished plans, publish the newest."""
        for end in self._worker.finished():
            request = self._requests.finished(end.key)
            if request is None:                       # superseded by a newer request
                continue
            try:
                outcome = self._outcome(request, end)
            except Exception as exc:  # noqa: B902 - report, log and keep serving
                self.get_logger().error('planning failed:\n' + traceback.format_exc())
                outcome = self._failure('error', f'internal error: {exc!r}', request.trigger)
            self._record(outcome)
            text = answer_text(outcome.payload)
            for reply in request.replies:
                reply.send(lambda response: self._fill(response, outcome.ok, text))

    @staticmethod
    def _fill(response, success, text):
        response.success = success
        response.message = text

    def _outcome(self, request, end):
        """Return the :class:`PlanOutcome` of a finished plan; publish its gait if ok."""
        trigger, config = request.trigger, request.config
        values = config.values
        if isinstance(end.error, RectifierValueError):
            return self._failure('invalid', str(end.error), trigger)
        if isinstance(end.error, np.linalg.LinAlgError):
            return self._failure('failed', f'numerical failure: {end.error}', trigger)
        if end.error is not None:
            raise end.error
        product = end.value
        summary = dict(product.summary)
        summary.update(model=config.scenario.family, scenario=values['scenario'])
        if product.status != 'ok':
            return self._failure(product.status, product.message, trigger, summary)
        gait = product.gait
        fields, refusal = amplitude_check(gait, values)
        summary.update(fields)
        if refusal:
            return self._failure('amplitude', refusal, trigger, summary)
        if not self.context.ok():
            return self._failure('error', 'shutting down', trigger, summary)
        # Published before the reply: an 'ok' answer means it is latched.
        now = self.get_clock().now()
        stamp = now.to_msg()
        self._gait_pub.publish(gait_to_trajectory(gait, values['samples_per_cycle'],
                                                  stamp=stamp))
        twist = gait_twist(config.axes, product.speed_target, product.yaw_rate_target)
        self._target_pub.publish(twist_stamped(stamp, BASE_FRAME, *twist))
        self._publish_envelope(config.scenario, gait, now.nanoseconds)
        self._gait = gait
        self._target = (product.speed_target, product.yaw_rate_target)
        summary.update(status='ok', trigger=trigger, published=True, latched_gait=True,
                       samples_per_cycle=values['samples_per_cycle'])
        self._latched = latched_fields(summary, twist)
        text = (f'gait published ({trigger}): omega {gait.omega:.6g} rad/s, speed target '
                f'{product.speed_target:.6g} m/s, yaw rate target {product.yaw_rate_target:.6g} '
                f'rad/s, cost {gait.cost:.6g}, solve {summary.get("solve_time", 0):.3g} s')
        log = self.get_logger()
        info = log.debug if trigger == 'service' else log.info
        self._after_callback(lambda: info(text))
        return PlanOutcome(True, 'ok', summary)

    def _publish_envelope(self, scenario, gait, stamp_ns):
        """Latch the body at ENVELOPE_PHASES phases on ``gait_markers`` (link chains only)."""
        chain = scenario.bundle.extras.get('chain')
        if chain is None:
            return
        shapes = gait_shapes(chain, gait, count=ENVELOPE_PHASES)
        self._envelope_pub.publish(envelope_markers(shapes, stamp_ns, frame_id=BASE_FRAME))

    def _record(self, outcome):
        self._last = outcome
        if outcome.ok:
            self._counts['plans_served'] += 1
        else:
            self._counts['plan_failures'] += 1
            self.get_logger().warning(
                f'plan {outcome.status} ({outcome.payload.get("trigger")}): '
                f'{outcome.payload.get("message")}')
        if not self._diagnostics_due:
            self._diagnostics_due = True
            self._after_callback(self._flush_diagnostics)

    def _after_callback(self, fn):
        """
        Run ``fn`` in the executor after the current callback (never raises).

        What a service client need not wait for (diagnostics, the result's log
        line) runs after the reply is sent: the guard condition's callback
        comes in a later executor iteration than the service callback.
        """
        self._deferred.append(fn)
        self._deferred_guard.trigger()

    def _on_deferred_guard(self):
        work, self._deferred = self._deferred, []
        for fn in work:
            self._guarded(fn, 'deferred work')

    def _flush_diagnostics(self):
        self._diagnostics_due = False
        self._publish_diagnostics()

    def _on_plan_gait(self, request, reply):
        try:
            self._plan('service', reply=reply)
        except Exception as exc:  # noqa: B902 - a service callback must answer
            self.get_logger().error('plan_gait failed:\n' + traceback.format_exc())
            text = json.dumps({'status': 'error', 'message': repr(exc)})
            reply.send(lambda response: self._fill(response, False, text))

    # -- automatic re-planning (parameters, cmd_vel): rate-limited, latest wins ---------
    def _request_plan(self, reason):
        self._pending_reasons.add(reason)
        if self._trailing_timer is not None:
            self._counts['replans_coalesced'] += 1
            return
        interval = self._config.values['cmd_vel_min_interval']
        wait = self._last_auto + interval - time.monotonic()
        if wait <= 0:
            self._run_pending()
        else:
            self._trailing_timer = self._one_shot(wait, self._run_pending)

    def _run_pending(self):
        self._trailing_timer = None
        reasons, self._pending_reasons = self._pending_reasons, set()
        command, self._pending_command = self._pending_command, None
        if command is not None and not self._apply_command(*command):
            reasons.discard('cmd_vel')
        values = self._config.values
        if reasons == {'cmd_vel'} and \
                self._planned_target() == (values['speed'], values['yaw_rate']):
            self._counts['cmd_vel_unchanged'] += 1
            return
        if reasons:
            self._plan('+'.join(sorted(reasons)), automatic=True)

    def _planned_target(self):
        """(speed, yaw rate) of the newest plan in progress, else of the latched gait."""
        if self._requests:
            values = self._requests.newest_config().values
            return values['speed'], values['yaw_rate']
        if self._last is not None and self._last.ok:
            return self._target
        return None

    def _apply_command(self, speed, yaw_rate):
        """Write a commanded speed and yaw rate to the parameters; False if rejected."""
        values = self._config.values
        changed = [Parameter(name, Parameter.Type.DOUBLE, value)
                   for name, value in (('speed', speed), ('yaw_rate', yaw_rate))
                   if value != values[name]]
        if not changed:
            return True
        self._suppress_replan = True
        try:
            result = self.set_parameters_atomically(changed)
        finally:
            self._suppress_replan = False
        if result.successful:
            return True
        self._counts['cmd_vel_rejected'] += 1
        self._record(self._failure('invalid', f'cmd_vel (speed {speed:g} m/s, yaw rate '
                                   f'{yaw_rate:g} rad/s, model axes) rejected: '
                                   f'{result.reason}', 'cmd_vel'))
        return False

    def _on_replan_guard(self):
        self._guarded(lambda: self._request_plan('parameters'), 're-plan')

    def _subscribe_cmd_vel(self, stamped):
        """(Re)create the cmd_vel subscription: best effort, so any publisher connects."""
        if self._cmd_vel_sub is not None:
            self.destroy_subscription(self._cmd_vel_sub)
        self._cmd_vel_stamped = bool(stamped)
        self._cmd_vel_sub = self.create_subscription(
            TwistStamped if stamped else Twist, 'cmd_vel', self._on_cmd_vel, STREAM_SUB_QOS)

    def _on_cmd_vel(self, msg):
        try:
            self._counts['cmd_vel_received'] += 1
            twist = cmd_vel_twist(msg.twist if self._cmd_vel_stamped else msg)
            command = model_command(self._config.axes, *twist,
                                    self._config.values['cmd_vel_deadband'])
            if command.kind == NONFINITE:
                self._counts['cmd_vel_ignored_nonfinite'] += 1
                self.get_logger().warning(f'ignoring {command.reason}', throttle_duration_sec=5.0)
            elif command.kind == REJECTED:
                self._counts['cmd_vel_rejected'] += 1
                self._record(self._failure('invalid', command.reason, 'cmd_vel'))
            elif command.kind == OK:
                self._pending_command = (command.speed, command.yaw_rate)
                self._request_plan('cmd_vel')
            else:
                self._counts['cmd_vel_ignored_deadband'] += 1
        except Exception:  # noqa: B902 - a subscription callback must never raise
            self.get_logger().error('cmd_vel failed:\n' + traceback.format_exc())

    # -- diagnostics ------------------------------------------------------------------
    def _publish_diagnostics(self):
        if not self.context.ok():
            return
        state = 'running' if self._worker.running is not None else (
            'waiting' if self._requests else 'idle')
        self._counts['plans_superseded'] = self._requests.superseded
        level, message, values = diagnostic_status(
            self._counts, self._last, self._gait, self._target, self._latched,
            self._config.values, self._family, state)
        self._diag_pub.publish(diagnostic_array(self, 'gait planner', level, message, values))

    def _on_diagnostics_timer(self):
        self._guarded(self._publish_diagnostics, 'diagnostics')


def main(args=None):
    """
    Run the gait_planner node (console script ``gait_planner``).

    rclpy's SingleThreadedExecutor: the EventsExecutor of rclpy 7.1.6 (the
    oscillator's choice) raises "Guard conditions not supported", and the
    planner's re-planning and post-reply work run on guard conditions.
    """
    limit_blas_threads(1)
    return run_node(GaitPlanner, args)


if __name__ == '__main__':
    sys.exit(main())
