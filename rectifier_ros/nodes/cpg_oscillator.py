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
The ``cpg_oscillator`` node: plays the latched ``gait`` through a CPG.

Subscribes ``gait`` (trajectory_msgs/JointTrajectory, reliable + transient
local), recovers the gait exactly (:func:`~rectifier_ros.core.harmonic.fit_trajectory`)
and drives a :class:`~rectifier_ros.core.cpg.CPG` toward it.  On a timer of
the node clock at ``rate_hz`` it publishes, stamped with the time its values
hold, any of

* ``joint_commands`` (sensor_msgs/JointState: name, position, velocity, effort),
* ``commands`` (std_msgs/Float64MultiArray: positions in joint order),
* ``joint_trajectory`` (trajectory_msgs/JointTrajectory: a rolling window of
  ``window_duration`` seconds with positions and velocities, header.stamp =
  window start, sent every ``window_duration / 2``).

While a published window still runs, a change of the motion (gait, scales,
limits, start, stop, watchdog) waits for the next tick: there it is queued in
the CPG for the window's second point, one point spacing later (one tick, or
``window_duration / 500`` when longer; :meth:`CPG.set_gait` ``at``), and a
window is sent at once, which follows the promised motion up to that time and
the transition after it.  Without ``joint_trajectory`` every change applies at once.

Services ``~/start`` and ``~/stop`` (std_srvs/Trigger) fade in and out; the
watchdog (no valid gait for ``gait_timeout`` s, or a node clock that stalls or
is zero for ``clock_timeout`` s of wall time) fades to the nominal posture
and says so on ``/diagnostics``.  While the clock stalls, the fade is played
on the wall clock with stamps extrapolated from the last node-clock stamp.
Malformed gaits are rejected (throttled warning, counter); the current gait
continues.  Optional sensory feedback from ``joint_states`` (entrainment).
The twist regulator (``regulator.*``, :mod:`~rectifier_ros.nodes.regulator_link`)
reads ``odom`` and ``gait_target`` and trims the CPG's frequency and offsets
(``docs/regulation.md``).

The model: with ``model`` (or a ``scenario`` whose file names one) the node builds the
model the planner builds from the same parameters (``scenario``, ``model``, ``<model>.*``,
``speed``; :mod:`~rectifier_ros.nodes.model_params`) and drives its actuators: a gait
naming other joints, or another number of them, is refused, logged (throttled) and
counted (``gaits_model_mismatch``).  ``model: ''`` (the default without a scenario): the
joints of ``joint_names`` or of the first gait.
"""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from .messages import check_names, joint_state_positions, MAX_GAIT_BYTES, trajectory_arrays
from .model_params import build_bundle, declare_default, declare_model_parameters
from .model_params import resolve, SPEED
from .oscillator_outputs import OscillatorOutputs, window_spacing
from .oscillator_params import (DECLARE_OPTIONS, NODE_PARAMETERS, OPTIONAL_MODEL,
                                parse_outputs, REGULATOR_PARAMETERS, SCENARIO)
from .regulator_link import config_from, RegulatorLink
from .ros_util import (add_validator, declare_spec, diagnostic_array, executor_from_argv,
                       LATCHED_QOS, run_node, shutdown_safe, STREAM_SUB_QOS,
                       TickStats)
from ..core.cpg import CPG
from ..core.cpg_law import settling_rate
from ..core.cpg_limits import JointLimits
from ..core.cpg_regulation import curvature_direction
from ..core.cpg_target import GaitTarget
from ..core.errors import InvalidArgumentError
from ..core.harmonic import fit_trajectory

#: Measured joint states older than this (s, node clock) no longer feed back.
FEEDBACK_STALE = 0.5
#: Largest magnitude accepted in any field of a gait (rad, m, N, N m, per s^k).
MAX_ABS_VALUE = 1e6
#: Fewest commands per period of the (scaled) gait frequency.
MIN_TICKS_PER_PERIOD = 4
NS = 1_000_000_000


class CpgOscillator(Node):
    """The CPG oscillator node (see the module docstring)."""

    def __init__(self, node_name='cpg_oscillator', **kwargs):
        """Declare parameters and create the subscriptions, services and timers."""
        super().__init__(node_name, **kwargs)
        self._declare_parameters()
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._cpg = None
        self._names = None
        self._index = {}
        self._user_running = bool(self._p['autostart'])
        self._hold = ''
        self._counters = dict.fromkeys(
            ('gaits_received', 'gaits_accepted', 'gaits_rejected', 'gaits_model_mismatch',
             'feedback_rejected',
             'ticks', 'clock_jumps'), 0)
        self._last_rejection = ''
        self._last_ns = None
        self._last_tick_wall = None
        self._born = None
        self._last_gait_ns = None
        self._stall_anchor = None
        self._changes = []
        self._gait_omega = None
        self._measured = None
        self._stats = TickStats()
        self._outputs = OscillatorOutputs(self)
        self._outputs.configure(parse_outputs(self._p['output']))
        self._gait_sub = self.create_subscription(JointTrajectory, 'gait', self._on_gait,
                                                  LATCHED_QOS, raw=True)
        self._feedback_sub = None
        self._configure_feedback()
        self._regulator = RegulatorLink(self, self._direction)
        self.create_service(Trigger, '~/start', self._on_start)
        self.create_service(Trigger, '~/stop', self._on_stop)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._tick_timer = self.create_timer(1.0 / self._p['rate_hz'], self._on_tick)
        self._stall_timer = self.create_timer(1.0 / self._p['rate_hz'], self._on_stall_tick,
                                              clock=self._steady, autostart=False)
        self.create_timer(0.05, self._on_watchdog, clock=self._steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=self._steady)
        add_validator(self, self._validate)
        self.add_post_set_parameters_callback(self._apply)

    # -- parameters ------------------------------------------------------------
    def _declare_parameters(self):
        self._p = {spec.name: declare_spec(self, spec, **DECLARE_OPTIONS.get(spec.name, {}))
                   for spec in NODE_PARAMETERS + REGULATOR_PARAMETERS}
        self._direction = None
        self._model, self._model_names = self._declare_model()
        self._check(self._p)

    def _declare_model(self):
        """Declare the model parameters; return ``(family, actuator names)`` or ``('', ())``."""
        source = declare_model_parameters(self, SCENARIO, OPTIONAL_MODEL,
                                          read_only_family=True)
        if not source.family:
            return '', ()
        speed = declare_default(self, SPEED, source.defaults, source.path, read_only=True)
        values = {n: p.value for n, p in self.get_parameters_by_prefix(source.family).items()}
        values = {f'{source.family}.{n}': v for n, v in values.items()}
        bundle = build_bundle(source.family, resolve(source.family, values, speed))
        chain = bundle.extras.get('chain') if bundle.extras else None
        if chain is not None:  # the curvature bias steers a link chain
            self._direction = curvature_direction(chain.half_lengths,
                                                  bundle.info.get('actuated_joints'))
        return source.family, tuple(bundle.bilinear.actuator_names)

    def _check(self, values):
        """Validate a whole parameter set; raise InvalidArgumentError with the reason."""
        parse_outputs(values['output'])
        config_from(values)
        joints = list(values['joint_names'] or [])  # an unset empty array reads as None
        if joints:
            check_names(joints, 'joint_names')
        model_names = getattr(self, '_model_names', ())
        if joints and model_names and len(joints) != len(model_names):
            raise InvalidArgumentError(
                f'joint_names has {len(joints)} entries; the {self._model} model has '
                f'{len(model_names)} actuators ({", ".join(model_names)})')
        n = len(joints) or len(model_names) or (
            len(self._names) if getattr(self, '_names', None) else None)
        for name in ('position_limits', 'velocity_limits', 'acceleration_limits'):
            vals = list(values[name] or [])
            if any(not (x > 0) for x in vals):
                raise InvalidArgumentError(f'{name} must be positive (inf = none)')
            if n is not None and len(vals) not in (0, 1, n):
                raise InvalidArgumentError(
                    f'{name} has {len(vals)} entries; expected 0, 1 or {n} (one per joint)')
        rate = settling_rate(values['transition_time'])
        if values['feedback_gain'] > rate:
            raise InvalidArgumentError(
                f'feedback_gain {values["feedback_gain"]} exceeds {rate:.3g} rad/s, the '
                f'transition rate of transition_time {values["transition_time"]} s')

    @staticmethod
    def _check_frequency(omega, frequency_scale, rate_hz):
        """Reject a gait frequency with fewer than 4 commands per period."""
        top = 2 * math.pi * rate_hz / MIN_TICKS_PER_PERIOD
        if omega * frequency_scale > top:
            raise InvalidArgumentError(
                f'gait frequency {omega:.4g} rad/s x frequency_scale {frequency_scale:g} '
                f'exceeds {top:.4g} rad/s: fewer than {MIN_TICKS_PER_PERIOD} commands per '
                f'period at rate_hz {rate_hz:g}')

    def _validate(self, candidate, changed):
        if 'joint_names' in changed and list(changed['joint_names'] or []) != list(
                self._p['joint_names'] or []):
            raise InvalidArgumentError('joint_names is fixed at start-up (set it as a '
                                       'parameter override or in the params file)')
        self._check({k: candidate[k] for k in self._p})
        if self._cpg is not None:  # the last gait accepted (it may wait for the next tick)
            self._check_frequency(self._gait_omega, candidate['frequency_scale'],
                                  candidate['rate_hz'])

    def _apply(self, params):
        changed = {p.name: p.value for p in params if p.name in self._p}
        try:
            self._p.update(changed)
            if 'output' in changed:
                self._outputs.configure(parse_outputs(self._p['output']))
            if 'rate_hz' in changed:
                self._tick_timer.timer_period_ns = int(NS / self._p['rate_hz'])
                self._stall_timer.timer_period_ns = int(NS / self._p['rate_hz'])
            if 'feedback_gain' in changed:
                self._configure_feedback()
            if any(name.startswith('regulator.') for name in changed):
                self._regulator.configure(self._p)
            if self._cpg is not None:
                self._configure_cpg(self._cpg, changed)
        except Exception as exc:  # noqa: B902 - never raise into the executor
            self.get_logger().error(f'applying parameters failed: {exc!r}')

    def _limits(self, n):
        return JointLimits.from_sequences(n, self._p['position_limits'] or [],
                                          self._p['velocity_limits'] or [],
                                          self._p['acceleration_limits'] or [])

    def _configure_cpg(self, cpg, changed=None):
        """Apply the parameters to ``cpg`` (all, or those in ``changed``)."""
        # Order matters: each call checks the feedback gain against the transition rate in
        # force, so a gain within the present rate goes first, else the new (faster) rate.
        if self._p['feedback_gain'] <= cpg.rate:
            cpg.set_feedback_gain(self._p['feedback_gain'])
            cpg.set_transition_time(self._p['transition_time'])
        else:
            cpg.set_transition_time(self._p['transition_time'])
            cpg.set_feedback_gain(self._p['feedback_gain'])
        limits = (self._limits(cpg.n_joints), self._p['limit_margin'])
        scales = (self._p['amplitude_scale'], self._p['frequency_scale'])
        if changed is None:  # a new CPG: nothing has been promised yet
            cpg.set_limits(*limits)
            cpg.set_scales(*scales)
            return
        if changed.keys() & {'position_limits', 'velocity_limits', 'acceleration_limits',
                             'limit_margin'}:
            self._change('set_limits', *limits)
        if changed.keys() & {'amplitude_scale', 'frequency_scale'}:
            self._change('set_scales', *scales)

    def _change(self, method, *args):
        """
        Make a change of the motion (a CPG method): at once, or at the next tick.

        While the last ``joint_trajectory`` window still runs the controller
        follows it until the next window arrives, so the change waits for
        the next tick (:meth:`_apply_changes`).
        """
        if self._outputs.window_running(self._last_ns):
            self._changes.append((method, args))
        else:
            getattr(self._cpg, method)(*args)

    def _apply_changes(self):
        """
        Queue the waiting changes in the CPG at the second point of a window sent now.

        The window starts now and follows the motion promised by the last
        one over its first segment (one point spacing: one tick, or
        ``window_duration / 500`` when longer), then the transition: the
        controller switches to it without a step if it takes it within
        that time of its stamp.
        """
        at = self._cpg.time + window_spacing(self._p['rate_hz'], self._p['window_duration'])
        changes, self._changes = self._changes, []
        for method, args in changes:
            getattr(self._cpg, method)(*args, at=at)
        self._outputs.next_window_ns = None

    # -- gait ----------------------------------------------------------------------
    @shutdown_safe
    def _on_gait(self, raw):
        self._counters['gaits_received'] += 1
        try:
            self._accept_gait(raw)
        except (InvalidArgumentError, ValueError, TypeError) as exc:
            self._reject(str(exc))
        except Exception as exc:  # noqa: B902 - never raise into the executor
            self._reject(f'could not read the gait message ({exc!r})')

    def _reject(self, reason):
        self._counters['gaits_rejected'] += 1
        self._last_rejection = reason
        self.get_logger().warning(f'rejected gait: {reason}; the current gait continues',
                                  throttle_duration_sec=5.0)

    def _accept_gait(self, raw):
        if len(raw) > MAX_GAIT_BYTES:
            raise InvalidArgumentError(
                f'gait message is {len(raw)} bytes (at most {MAX_GAIT_BYTES})')
        msg = deserialize_message(raw, JointTrajectory)
        arrays = trajectory_arrays(msg)
        wanted = (tuple(self._p['joint_names'] or ()) or self._model_names or self._names
                  or arrays.names)
        if set(arrays.names) != set(wanted):
            missing = sorted(set(wanted) - set(arrays.names))
            extra = sorted(set(arrays.names) - set(wanted))
            model = ''
            if self._model:
                self._counters['gaits_model_mismatch'] += 1
                model = (f' of the {self._model} model: do all nodes get the same model '
                         'parameters (model, <model>.*)?')
            raise InvalidArgumentError(
                f'gait names {len(arrays.names)} joints, not the {len(wanted)} driven joints'
                f'{model}; missing {missing[:5] or "none"}, unknown {extra[:5] or "none"}')
        order = [arrays.names.index(nm) for nm in wanted]
        for field in ('positions', 'velocities', 'accelerations', 'efforts'):
            data = getattr(arrays, field)
            if data is not None and np.any(np.abs(data) > MAX_ABS_VALUE):
                raise InvalidArgumentError(
                    f'{field} exceed {MAX_ABS_VALUE:g} in magnitude: not a joint trajectory')

        def pick(x):
            return None if x is None else x[:, order]

        fit = fit_trajectory(arrays.t, pick(arrays.positions), pick(arrays.velocities),
                             pick(arrays.accelerations), pick(arrays.efforts),
                             rtol=self._p['harmonic_tolerance'])
        self._check_frequency(fit.omega, self._p['frequency_scale'], self._p['rate_hz'])
        speed = self._p['planned_speed'] or float('nan')
        target = GaitTarget.from_fit(fit, names=wanted, speed=speed)
        limits = self._limits(len(wanted))  # raises if a limit list has the wrong length
        if self._cpg is None:
            cpg = CPG(len(wanted), transition_time=self._p['transition_time'],
                      limits=limits, limit_margin=self._p['limit_margin'])
            self._configure_cpg(cpg)
            cpg.set_gait(target, initial_position=self._initial_position(wanted))
            self._cpg, self._names = cpg, wanted
            self._born = self._steady.now().nanoseconds
            self._index = {nm: k for k, nm in enumerate(wanted)}
        else:
            self._change('set_gait', target)
        self._outputs.set_joints(wanted, arrays.efforts is not None)
        self._gait_omega = fit.omega
        self._counters['gaits_accepted'] += 1
        self._last_gait_ns = self.get_clock().now().nanoseconds
        stamp = msg.header.stamp
        self._regulator.on_gait(stamp.sec * NS + stamp.nanosec, self._last_gait_ns * 1e-9)
        if self._hold.startswith('no valid gait'):
            self._hold = ''
        self._update_running()
        self.get_logger().info(
            f'gait accepted: {len(wanted)} joints, omega {fit.omega:.4g} rad/s, '
            f'limit scale {self._cpg.limit_scale:.3g}', throttle_duration_sec=1.0)

    def _initial_position(self, names):
        """Measured positions to fade in from, when feedback measured every joint."""
        if self._measured is None:
            return None
        pos, mask = self._measured[0], self._measured[1]
        return pos if mask.all() and len(pos) == len(names) else None

    # -- start / stop / watchdog ------------------------------------------------------
    def _update_running(self):
        if self._cpg is None:
            return
        if self._user_running and not self._hold:
            self._change('start')
        else:
            self._change('stop')

    @shutdown_safe
    def _on_start(self, request, response):
        self._user_running = True
        if self._cpg is None:
            response.success = False
            response.message = 'no gait received yet: will start when one arrives'
            return response
        self._update_running()
        response.success = True
        response.message = (f'held by the watchdog ({self._hold}): will start when it clears'
                            if self._hold else
                            f'starting: fading in over {self._p["transition_time"]} s')
        return response

    @shutdown_safe
    def _on_stop(self, request, response):
        self._user_running = False
        self._update_running()
        response.success = True
        response.message = (f'stopping: fading to the nominal posture over '
                            f'{self._p["transition_time"]} s' if self._cpg is not None
                            else 'stopped (no gait yet)')
        return response

    def _set_hold(self, reason):
        if reason != self._hold:
            if reason:
                self.get_logger().warning(f'watchdog: {reason}; fading to the nominal posture')
            else:
                self.get_logger().info(f'watchdog cleared ({self._hold})')
            self._hold = reason
            self._update_running()

    @shutdown_safe
    def _on_watchdog(self):
        """Hold the oscillator when the node clock is zero or stops advancing."""
        try:
            if self._cpg is None:
                return
            now = self._steady.now().nanoseconds
            last = self._last_tick_wall if self._last_tick_wall is not None else self._born
            timeout = self._p['clock_timeout']
            wall = (now - last) * 1e-9
            clock_ns = self.get_clock().now().nanoseconds
            # A node clock that kept pace with the wall clock is not stalled (the
            # executor was merely busy): its next tick is due.
            moved = (clock_ns - (self._last_ns or 0)) * 1e-9
            if wall > timeout and (clock_ns == 0 or moved < 0.5 * wall):
                zero = clock_ns == 0
                self._set_hold(f'node clock {"is zero" if zero else "stalled"} for more '
                               f'than {timeout} s')
                if self._last_ns is not None:
                    self._start_stall(now)
        except Exception as exc:  # noqa: B902 - never raise into the executor
            self._log_failure('watchdog failed', exc)

    def _start_stall(self, now):
        if self._stall_anchor is None:
            self._stall_anchor = (now, self._last_ns)
            self._stall_timer.reset()

    @shutdown_safe
    def _on_stall_tick(self):
        """Play the fade on the wall clock while the node clock stands still."""
        if not self.context.ok():
            return
        try:
            if self._stall_anchor is None or self._cpg is None:
                self._stall_timer.cancel()
                return
            wall0, base = self._stall_anchor
            stamp = base + (self._steady.now().nanoseconds - wall0)
            if stamp > self._last_ns:
                self._emit(stamp, (stamp - self._last_ns) * 1e-9)
        except Exception as exc:  # noqa: B902 - never raise into the executor
            self._log_failure('stall tick failed', exc)

    def _end_stall(self):
        self._stall_anchor = None
        self._stall_timer.cancel()
        if self._hold.startswith('node clock'):
            self._set_hold('')

    # -- the tick --------------------------------------------------------------------------
    @shutdown_safe
    def _on_tick(self):
        if not self.context.ok():
            return
        try:
            now_ns = self.get_clock().now().nanoseconds
            if now_ns == 0:
                return  # time uninitialized (use_sim_time before /clock): the watchdog says so
            self._last_tick_wall = self._steady.now().nanoseconds
            if self._stall_anchor is not None:
                self._end_stall()
            if self._cpg is None:
                return
            if self._last_ns is not None and now_ns <= self._last_ns:
                if now_ns < self._last_ns:  # clock jumped back (sim time reset)
                    self._counters['clock_jumps'] += 1
                    self._last_ns = now_ns
                    self._outputs.next_window_ns = None
                return
            dt = 0.0 if self._last_ns is None else (now_ns - self._last_ns) * 1e-9
            timeout = self._p['gait_timeout']
            if (timeout > 0 and self._last_gait_ns is not None
                    and (now_ns - self._last_gait_ns) * 1e-9 > timeout):
                self._set_hold(f'no valid gait for more than {timeout} s')
            self._emit(now_ns, dt)
        except Exception as exc:  # noqa: B902 - never raise into the executor
            self._log_failure('tick failed', exc)

    def _emit(self, stamp_ns, dt):
        if self._measured is not None and (stamp_ns - self._measured[2]) * 1e-9 > FEEDBACK_STALE:
            self._cpg.clear_feedback()
        sample = self._cpg.step(dt)
        self._regulator.tick(stamp_ns * 1e-9)
        if self._changes:
            self._apply_changes()
        self._last_ns = stamp_ns
        self._counters['ticks'] += 1
        self._stats.tick(time.monotonic())
        self._outputs.publish(stamp_ns, sample, self._cpg, self._p['rate_hz'],
                              self._p['window_duration'], self._p['window_stop_deceleration'])

    # -- feedback --------------------------------------------------------------------------
    def _configure_feedback(self):
        want = self._p['feedback_gain'] > 0
        if want and self._feedback_sub is None:
            self._feedback_sub = self.create_subscription(
                JointState, 'joint_states', self._on_joint_states, STREAM_SUB_QOS)
        elif not want and self._feedback_sub is not None:
            self.destroy_subscription(self._feedback_sub)
            self._feedback_sub = None
            self._measured = None

    @shutdown_safe
    def _on_joint_states(self, msg):
        try:
            if self._names is None:
                return
            pos, mask = joint_state_positions(msg, self._index)
            if not mask.any():
                raise InvalidArgumentError('joint_states names none of the driven joints')
            self._measured = (pos, mask, self.get_clock().now().nanoseconds)
            if self._cpg is not None:
                self._cpg.set_feedback(pos, mask)
        except (InvalidArgumentError, ValueError) as exc:
            self._counters['feedback_rejected'] += 1
            self.get_logger().warning(f'ignored joint_states: {exc}', throttle_duration_sec=5.0)

    # -- diagnostics -----------------------------------------------------------------------
    def diagnostics(self):
        """Return the diagnostic ``(level, message, values)`` of the oscillator."""
        cpg = self._cpg
        values = dict(self._counters, windows=self._outputs.windows)
        values.update(last_rejection=self._last_rejection, watchdog=self._hold or 'ok',
                      user_running=self._user_running, outputs=','.join(self._outputs.kinds),
                      model=self._model or 'none', model_joints=len(self._model_names))
        if cpg is None:
            clock_ns = self.get_clock().now().nanoseconds
            msg = ('waiting for /clock (node clock is zero)' if clock_ns == 0
                   else 'waiting for a gait on ' + self.resolve_topic_name('gait'))
            if self._counters['gaits_model_mismatch']:
                msg = f'gaits of another model refused: {self._last_rejection}'
            return DiagnosticStatus.WARN, msg, values
        values.update(
            state=cpg.state, joints=len(self._names), frequency=cpg.omega,
            target_frequency=cpg.target_omega, amplitude_scale_applied=cpg.limit_scale,
            limit_binding=cpg.limit_binding or 'none', speed_ratio=cpg.speed_ratio,
            planned_speed=self._p['planned_speed'] or 'unknown',
            achievable_speed=(cpg.achievable_speed if self._p['planned_speed'] else 'unknown'),
            limiter_active=cpg.limiter_active, feedback=cpg.feedback)
        values.update(self._regulator.values())
        values.update(self._stats.summary())
        level = DiagnosticStatus.OK
        msg = cpg.state
        if self._hold:
            level, msg = DiagnosticStatus.WARN, f'{cpg.state} (watchdog: {self._hold})'
        elif cpg.limit_scale < 1.0 or cpg.limiter_active:
            level = DiagnosticStatus.WARN
            msg = (f'{cpg.state}; amplitude scaled to {cpg.limit_scale:.3g} by the limits, '
                   f'speed about {cpg.speed_ratio:.3g} of planned')
        return level, msg, values

    @shutdown_safe
    def _publish_diagnostics(self):
        try:
            level, msg, values = self.diagnostics()
            self._diag_pub.publish(diagnostic_array(self, 'cpg_oscillator', level, msg, values))
        except Exception as exc:  # noqa: B902 - never raise into the executor
            self._log_failure('diagnostics failed', exc)

    def _log_failure(self, what, exc):
        """Log a callback failure; silent once the context is shut down."""
        if self.context.ok():
            try:
                self.get_logger().error(f'{what}: {exc!r}', throttle_duration_sec=5.0)
            except Exception:  # noqa: B902 - logging itself may fail during shutdown
                pass

    # -- introspection for tests and the demo -----------------------------------------------
    @property
    def parameters(self):
        """Return the node's parameter values in force (name -> value)."""
        return dict(self._p)

    def change_motion(self, method, *args):
        """Make a change of the motion (a CPG method) through the window-safe path."""
        self._change(method, *args)

    @property
    def regulator(self):
        """Return the twist regulator's link (:class:`~.regulator_link.RegulatorLink`)."""
        return self._regulator

    @property
    def cpg(self):
        """CPG state machine (:class:`CPG`; None before the first gait)."""
        return self._cpg

    @property
    def counters(self):
        """Counters: gaits received / accepted / rejected, ticks, windows, ..."""
        return dict(self._counters, windows=self._outputs.windows)

    @property
    def last_rejection(self):
        """Reason of the last rejected gait ('' if none)."""
        return self._last_rejection

    @property
    def watchdog(self):
        """Reason the watchdog holds the oscillator ('' when it does not)."""
        return self._hold


def main(args=None):
    """
    Run the node (``ros2 run rectifier_ros cpg_oscillator [--executor=events|single]``).

    The default is the EventsExecutor: in the stream benchmark
    (``bench/RESULTS.md``) it needs about half the CPU of the
    SingleThreadedExecutor at 500 Hz and 1 kHz, at a similar rate.
    """
    return run_node(CpgOscillator, args=args, executor_factory=executor_from_argv(args),
                    sigint_shutdown=True)


if __name__ == '__main__':
    raise SystemExit(main())
