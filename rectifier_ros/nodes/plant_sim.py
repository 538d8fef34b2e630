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
plant_sim: a rectifier plant integrated in real time (or faster) under joint commands.

Subscribes ``joint_commands`` (sensor_msgs/JointState), integrates the
scenario's plant with the fixed-step RK4 :class:`PlantStepper`, publishes
``joint_states`` (actuator displacements phi = B^T theta, their rates, the
applied input), ``odom`` (nav_msgs/Odometry: the pose of ``base_frame`` in
``odom_frame`` and its twist in base_frame axes, REP 103 / 105,
:mod:`~rectifier_ros.models.odometry`) and, with ``publish_tf``, the same pose as
the transform odom_frame -> base_frame on ``/tf``
(:mod:`~rectifier_ros.nodes.odom_tf`), all at ``publish_rate`` (in simulated time)
with one stamp, optionally ``/clock`` from the integrator, ``/diagnostics`` at
1 Hz, and serves ``~/reset`` (std_srvs/Trigger).
For display (:mod:`~rectifier_ros.nodes.plant_display`) it publishes
``body_markers`` (MarkerArray) and ``path`` / ``head_path`` (nav_msgs/Path) at
``marker_rate`` / ``path_rate`` in simulated time, stamped like ``joint_states``.

Input modes:

* ``torque``: ``effort`` is the actuator input u, held between commands.
* ``shape``: ``position`` (+ ``velocity``; differentiated from successive
  commands when absent) is the commanded phi, valid at the command's stamp
  (integrator time when the node owns /clock, else the node clock mapped
  through the real-time pacing; the arrival at real_time_factor 0).  The
  :class:`~rectifier_ros.core.command_stream.CommandStream` turns the
  commands into the reference: extrapolated, blended, and engaged over
  ``engage_time`` when a stream starts (after start-up, ``~/reset`` or a
  timeout) or resumes.  When the actuators cover the shape (``l == n``, B
  invertible) the shape is prescribed exactly, theta = B^-T phi, and only
  (w, v) is integrated.  Otherwise phi does not
  determine theta (a link chain's global orientation is unactuated), so the
  plant runs in torque mode behind a joint PD servo, like a
  position-controlled robot: u = Kp (phi_r - B^T theta) + Kd (phi_dot_r -
  B^T theta_dot) + effort (feedforward, if sent and ``servo_feedforward``),
  with gains from :func:`rectifier_ros.core.servo.servo_gains`
  (``servo_bandwidth``, ``servo_damping``).

A command stream that stops is held for ``command_timeout`` (integrator
time), then the input is zeroed (torque) or the shape held (shape).

With ``publish_clock`` and ``real_time_factor`` 0 the plant steps in lockstep
with the commands (``lockstep``, :mod:`rectifier_ros.core.lockstep`): never
more than ``lockstep_lead`` command intervals past the newest command's stamp,
waiting at most ``lockstep_timeout`` s of wall time for one.
"""

import json
import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from .messages import time_msg
from .model_params import build_bundle, bundle_key, declare_default, declare_model_parameters
from .model_params import MODEL, resolve, SPEED
from .odom_tf import OdomTf
from .plant_diagnostics import plant_status
from .plant_display import display_values, PARAMETERS as DISPLAY_PARAMETERS, PlantDisplay
from .plant_params import DYNAMICS, INPUT_MODES, NODE_PARAMETERS
from .ros_util import add_validator, CLOCK_QOS, declare_spec, diagnostic_array
from .ros_util import executor_from_argv, parameter_values, run_node, stamp, STREAM_QOS
from .ros_util import STREAM_SUB_QOS
from ..core.command_stream import CommandStream, MAX_STAMP_SKEW, Pacing
from ..core.errors import InvalidArgumentError
from ..core.lockstep import Lockstep
from ..core.plant import BilinearPlant
from ..core.reference import HeldReference
from ..core.servo import JointServo, servo_gains
from ..core.stability import rk4_step_limit
from ..core.stepper import PlantStepper, SimulationDivergedError
from ..core.streamed_plant import StreamedPlant
from ..models.odometry import BaseLinkOdometry

#: Reasons a command is dropped (counters on /diagnostics).
DROP_REASONS = ('no_names', 'wrong_joint_count', 'unknown_joint', 'duplicate_joint',
                'bad_length', 'missing_field', 'non_finite')
#: Wall-time budget of one stepping tick (s): the executor stays responsive.
TICK_BUDGET = 0.02
#: Real time: a tick that finds the integrator newly behind by more than this many publish
#: intervals steps nothing and catches up at the next tick (:meth:`PlantSim._tick`).
CATCH_UP_AFTER = 2
#: Lockstep: the stepping timer's period (wall s); without a stream in force the plant
#: steps one publish interval per tick.
LOCKSTEP_FREE_PERIOD = 1e-3
#: Lockstep: while waiting for a command /clock is published again at this period (wall
#: s), so that a lost clock message cannot hold the loop up until the wait bound.
LOCKSTEP_REPEAT = 0.05


class _Config:
    """A validated parameter set and the objects built from it."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


class PlantSim(Node):
    """
    The plant simulator node (see the module docstring).

    The model is built from the parameters the planner builds its own from
    (:mod:`~rectifier_ros.nodes.model_params`: ``scenario``, ``model``, ``<model>.*``,
    ``speed``); ``bundle_loader(scenario) -> ModelBundle`` replaces that (tests: then
    only ``scenario`` is declared).  Other keyword arguments go to ``rclpy.node.Node``.
    """

    def __init__(self, bundle_loader=None, **kwargs):
        super().__init__('plant_sim', **kwargs)
        self._loader = bundle_loader
        self._bundles = {}
        self._last_drop = ''
        for spec in NODE_PARAMETERS[1:]:
            declare_spec(self, spec)
        for spec in DISPLAY_PARAMETERS:
            declare_spec(self, spec)
        self._display = PlantDisplay(self)
        self._family = self._declare_model(NODE_PARAMETERS[0])
        self._cfg = None
        self._pending = None
        self._stepper = None
        self._timer = None
        self._clock_pub = None
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        #: ``() -> (perf_counter s, node clock ns)``: the clocks read to place a command.
        self._clock_now = self._read_clocks
        self._counts = dict.fromkeys(('received', 'accepted', 'timeouts', 'overruns',
                                      'divergences', 'recoveries', 'refused', 'resets'), 0)
        self._dropped = dict.fromkeys(DROP_REASONS, 0)
        self._fault = ''
        self._pacing = Pacing()
        self._yielded = False     # a tick behind returned without stepping
        self._lock = Lockstep()
        self._clock_repeated = 0.0
        self._commands = None
        self._driver = None
        self._recovered = 0       # recoveries reported on /diagnostics so far
        self._odometry = None
        self._odom_tf = OdomTf(self)
        self._commit(self._configure(parameter_values(self)))
        self._js_pub = self.create_publisher(JointState, 'joint_states', STREAM_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', STREAM_QOS)
        self.create_subscription(JointState, 'joint_commands', self._on_command,
                                 STREAM_SUB_QOS)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self._window = (time.perf_counter(), self._stepper.t, 0.0)
        self._compute = 0.0
        self.create_timer(1.0, self._on_diagnostics, clock=self._wall)
        add_validator(self, self._validate)
        self.add_post_set_parameters_callback(self._on_parameters_set)

    # -- parameters ---------------------------------------------------------------
    def _declare_model(self, scenario_spec):
        """Declare the model parameters (read-only but ``<model>.*``); return the family."""
        if self._loader is not None:
            declare_spec(self, scenario_spec, read_only=True)
            return None
        source = declare_model_parameters(self, scenario_spec, MODEL)
        declare_default(self, SPEED, source.defaults, source.path, read_only=True)
        return source.family

    def _bundle(self, values):
        """Return the model of ``values``; the committed one while they still make it."""
        scenario = str(values['scenario']).strip()
        if self._loader is not None:
            key, params = ('loader', scenario), None
        else:
            params = resolve(self._family, values, values['speed'])
            key = bundle_key(self._family, params)
        if key not in self._bundles:
            committed = None if self._cfg is None else self._cfg.bundle
            kept = {k: b for k, b in self._bundles.items() if b is committed}
            kept[key] = (self._loader(scenario) if params is None
                         else build_bundle(self._family, params))
            self._bundles = kept
        return self._bundles[key]

    def _configure(self, values):
        """Validate a whole parameter set and build its plant; raise with the reason."""
        scenario = str(values['scenario']).strip()
        if not scenario:
            raise InvalidArgumentError('scenario must not be empty')
        dynamics, mode = values['dynamics'], values['input_mode']
        if dynamics not in DYNAMICS:
            raise InvalidArgumentError(f'dynamics must be one of {", ".join(DYNAMICS)}, '
                                       f'got {dynamics!r}')
        if mode not in INPUT_MODES:
            raise InvalidArgumentError(f'input_mode must be one of {", ".join(INPUT_MODES)}, '
                                       f'got {mode!r}')
        bundle = self._bundle(values)
        model = bundle.bilinear
        if dynamics == 'nonlinear':
            if bundle.nonlinear is None:
                raise InvalidArgumentError(
                    f'dynamics: scenario {scenario!r} has no nonlinear plant (its model is '
                    'bilinear only); use dynamics bilinear')
            plant = bundle.nonlinear
        elif self._cfg is not None and self._cfg.bundle is bundle and \
                self._cfg.dynamics == 'bilinear':
            plant = self._cfg.plant
        else:
            plant = BilinearPlant(model)
        dt, rate = float(values['step_size']), float(values['publish_rate'])
        if dt > 1.0 / rate * (1 + 1e-9):
            raise InvalidArgumentError(
                f'step_size {dt} s exceeds the publish interval 1/publish_rate = '
                f'{1.0 / rate:.6g} s')
        names = list(values['joint_names']) or list(
            getattr(plant, 'actuator_names', None) or model.actuator_names)
        ell = int(plant.n_actuators)
        if len(names) != ell:
            raise InvalidArgumentError(f'joint_names has {len(names)} entries; the plant has '
                                       f'{ell} actuators')
        if len(set(names)) != ell or not all(names):
            raise InvalidArgumentError('joint_names must be unique and non-empty')
        exact = mode == 'shape' and ell == int(plant.n)
        servo = None
        if mode == 'shape' and not exact:
            kp, kd = servo_gains(model.J, plant.B, model.D, values['servo_bandwidth'],
                                 values['servo_damping'])
            rest = HeldReference(plant.B.T @ plant.eta)
            servo = JointServo(plant.B, kp, kd, plant.n, rest)
        limit = rk4_step_limit(plant, 'shape' if exact else 'torque', control=servo)
        if dt > limit:
            raise InvalidArgumentError(
                f'step_size {dt} s exceeds the RK4 stability limit ~{limit:.3g} s of '
                f'{plant.name} ({dynamics}, {mode} mode); use step_size <= {0.5 * limit:.3g}')
        return _Config(
            scenario=scenario, bundle=bundle, plant=plant, dynamics=dynamics, mode=mode,
            exact=exact, servo=servo, dt=dt, rate=rate,
            steps_per_publish=max(1, int(round(1.0 / (rate * dt)))),
            timeout=float(values['command_timeout']),
            publish_clock=bool(values['publish_clock']),
            rtf=float(values['real_time_factor']), names=names,
            lockstep=(bool(values['lockstep']) and bool(values['publish_clock'])
                      and float(values['real_time_factor']) == 0),
            lockstep_lead=float(values['lockstep_lead']),
            lockstep_timeout=float(values['lockstep_timeout']),
            index={nm: i for i, nm in enumerate(names)},
            feedforward=bool(values['servo_feedforward']),
            engage_time=float(values['engage_time']),
            odom_frame=str(values['odom_frame']), base_frame=str(values['base_frame']),
            publish_tf=bool(values['publish_tf']),
            step_limit=limit, display=display_values(values),
            max_frequency=0.5 * float(values['servo_bandwidth']) if servo else math.inf,
            b_inv_t=np.linalg.inv(plant.B.T) if exact else None)

    def _validate(self, candidate, changed):
        self._pending = self._configure(candidate)

    def _on_parameters_set(self, params):
        cfg, self._pending = self._pending, None
        if cfg is not None:
            self._commit(cfg)

    def _commit(self, cfg):
        old = self._cfg
        self._cfg = cfg
        self._pacing.rtf = cfg.rtf
        rest = cfg.plant.B.T @ cfg.plant.eta
        if self._commands is None:
            self._commands = CommandStream(rest, **self._stream_settings(cfg))
        else:
            self._commands.configure(**self._stream_settings(cfg))
        if old is None or old.plant is not cfg.plant:
            self._stepper = PlantStepper(cfg.plant, cfg.dt, 'shape' if cfg.exact else 'torque')
            self._odometry = BaseLinkOdometry(cfg.bundle, cfg.plant)
            self._clear_commands(rest)
            self._fault = ''
        elif (old.dt, old.mode, old.exact) != (cfg.dt, cfg.mode, cfg.exact) or \
                old.servo is not cfg.servo:
            x, t = self._stepper.x, self._stepper.t
            self._stepper = PlantStepper(cfg.plant, cfg.dt, 'shape' if cfg.exact else 'torque',
                                         x0=x)
            self._stepper.reset(x, t0=t)
            self._fault = ''
            if old.mode != cfg.mode:
                self._clear_commands()
            elif cfg.servo is not None:
                cfg.servo.reference = self._commands.reference
        self._driver = StreamedPlant(
            self._stepper, self._commands, cfg.servo, cfg.b_inv_t,
            chunk_steps=cfg.steps_per_publish, on_timeout=self._on_timeout,
            on_recovery=self._on_recovery)
        if cfg.publish_clock and self._clock_pub is None:
            self._clock_pub = self.create_publisher(ClockMsg, '/clock', CLOCK_QOS)
        elif not cfg.publish_clock and self._clock_pub is not None:
            self.destroy_publisher(self._clock_pub)
            self._clock_pub = None
        interval = cfg.steps_per_publish * cfg.dt
        if cfg.lockstep:
            # Lockstep steps in the command callbacks; the timer checks the wait bound and
            # steps while no stream is in force, one publish interval per tick: a timer
            # always due (1e-4 s) starved the EventsExecutor's subscriptions and timers.
            period = LOCKSTEP_FREE_PERIOD
        else:
            period = 1e-4 if cfg.rtf == 0 else min(max(interval / cfg.rtf, 1e-3), 0.02)
        if self._timer is None or abs(self._timer.timer_period_ns - period * 1e9) > 1:
            if self._timer is not None:
                self.destroy_timer(self._timer)
            self._timer = self.create_timer(period, self._on_tick, clock=self._wall)
        self._lock.configure(cfg.lockstep_lead, cfg.lockstep_timeout, cfg.dt, cfg.timeout)
        if not cfg.lockstep or old is None or old.plant is not cfg.plant:
            self._lock.clear()
        self._anchor()
        self._odom_tf.configure(cfg.publish_tf)
        self._display.configure(cfg.bundle, cfg.plant, cfg.display,
                                (cfg.odom_frame, cfg.base_frame), self._odometry)

    def _stream_settings(self, cfg):
        """Return the CommandStream settings of ``cfg``."""
        if cfg.publish_clock:
            time_base = 'integrator'
        else:
            time_base = 'paced' if cfg.rtf > 0 else 'arrival'
        return {'dt': cfg.dt, 'tick': cfg.steps_per_publish * cfg.dt, 'timeout': cfg.timeout,
                'engage_time': cfg.engage_time, 'mode': cfg.mode, 'time_base': time_base,
                'pacing': self._pacing, 'clock': lambda: self._clock_now(),
                'feedforward': cfg.feedforward and not cfg.exact,
                'max_frequency': cfg.max_frequency}

    def _anchor(self, wall=None):
        self._pacing.anchor(time.perf_counter() if wall is None else wall, self._stepper.t)

    def _read_clocks(self):
        return time.perf_counter(), self.get_clock().now().nanoseconds

    # -- commands -----------------------------------------------------------------
    def _clear_commands(self, rest=None):
        self._commands.clear(rest)
        if self._cfg.servo is not None:
            self._cfg.servo.reference = self._commands.reference

    def _drop(self, reason, detail):
        self._dropped[reason] += 1
        self._last_drop = f'{reason}: {detail}'
        self.get_logger().warning(f'dropped joint command ({reason}): {detail}',
                                  throttle_duration_sec=1.0)

    def _on_command(self, msg):
        try:
            self._counts['received'] += 1
            accepted = self._counts['accepted']
            self._accept_command(msg)
            if self._cfg.lockstep and self._counts['accepted'] > accepted:
                self._lockstep_command(msg.header.stamp)
        except Exception as exc:  # noqa: B902 - never let a callback raise
            self._fault = f'command callback: {exc!r}'
            self.get_logger().error(self._fault, throttle_duration_sec=1.0)

    def _accept_command(self, msg):
        cfg = self._cfg
        ell = len(cfg.names)
        count = len(msg.name)
        if count == 0:
            return self._drop('no_names', 'a command must name its joints')
        if count != ell:
            return self._drop('wrong_joint_count', f'{count} joints named; the model '
                              f'({self._model_name()}) has {ell}: do all nodes get the same '
                              'model parameters (model, <model>.*)?')
        idx = [cfg.index.get(nm) for nm in msg.name]
        if None in idx:
            unknown = [nm for nm, i in zip(msg.name, idx) if i is None]
            return self._drop('unknown_joint', f'joint(s) {unknown[:5]} not in the model '
                              f'({self._model_name()}: {", ".join(cfg.names[:3])}, ...)')
        if len(set(idx)) != ell:
            return self._drop('duplicate_joint', 'a joint is named twice')
        fields = {}
        for key in ('position', 'velocity', 'effort'):
            values = getattr(msg, key)
            if len(values) == 0:
                continue
            if len(values) != ell:
                return self._drop('bad_length', f'{key} has {len(values)} entries for {ell} '
                                  'names')
            arr = np.asarray(values, dtype=float)
            if not np.all(np.isfinite(arr)):
                return self._drop('non_finite', f'{key} has NaN or Inf')
            out = np.empty(ell)
            out[idx] = arr
            fields[key] = out
        needed = 'effort' if cfg.mode == 'torque' else 'position'
        if needed not in fields:
            return self._drop('missing_field', f'{cfg.mode} mode needs {needed}')
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        self._counts['accepted'] += 1
        self._driver.command(stamp_ns, **fields)
        return None

    def _model_name(self):
        return self._cfg.plant.name if self._cfg is not None else '?'

    # -- stepping -----------------------------------------------------------------
    def _on_timeout(self):
        cfg = self._cfg
        self._counts['timeouts'] += 1
        what = 'zero input' if cfg.mode == 'torque' else 'holding the shape'
        self.get_logger().info(f'command stream stopped for {cfg.timeout} s: {what}')

    def _on_recovery(self, message):
        self._counts['divergences'] += 1
        self._counts['recoveries'] += 1
        self.get_logger().error(message, throttle_duration_sec=1.0)

    def _advance(self, steps):
        """Integrate ``steps`` steps (see StreamedPlant.advance)."""
        self._driver.advance(steps)

    def _on_tick(self):
        if self._fault.startswith('diverged'):
            return
        try:
            self._tick()
        except SimulationDivergedError as exc:   # StreamedPlant recovers; never expected
            self._counts['divergences'] += 1
            self._fault = f'diverged: {exc}'
            self.get_logger().error(f'{exc}; stepping stopped until ~/reset or a new '
                                    'parameter set')
        except Exception as exc:  # noqa: B902 - never let a callback raise
            if not self.context.ok():
                return                # shut down (SIGINT) while this tick published
            self._fault = f'tick: {exc!r}'
            self.get_logger().error(self._fault, throttle_duration_sec=1.0)

    def _tick(self):
        cfg, stepper = self._cfg, self._stepper
        cpu = time.perf_counter()
        start = self._clock_now()[0]
        sim0 = stepper.t
        interval = cfg.steps_per_publish * cfg.dt
        if cfg.rtf == 0:
            target = math.inf
        else:
            target = self._keep_pace(start)
            behind = target is None or target - sim0 > CATCH_UP_AFTER * interval
            if not behind:
                self._yielded = False
            elif not self._yielded:
                # Newly behind by more than CATCH_UP_AFTER intervals, or by more than
                # MAX_LAG (an overrun: the pacing was re-anchored): the process was
                # descheduled and the commands sent meanwhile wait in the executor.  No step
                # now; the next tick steps as due, after they were taken in, so that the
                # integrator steps through them at their own times (or joins the stream
                # after the overrun) instead of running past the last command's
                # extrapolation first, a velocity step of up to A omega.
                target = sim0
                self._yielded = True
            elif target is None:
                target = sim0 + interval
        while True:
            k = cfg.steps_per_publish - stepper.steps % cfg.steps_per_publish
            if stepper.t + (k - 1e-6) * cfg.dt > target:
                break
            if cfg.lockstep and not self._lockstep_allows():
                break
            self._advance(k)
            self._publish()
            # As fast as possible: one publish interval per tick (in lockstep per command or
            # timer tick), so that a controller in the same executor sees every clock value.
            if cfg.rtf == 0 or self._clock_now()[0] - start > TICK_BUDGET:
                break
        self._compute += time.perf_counter() - cpu

    # -- lockstep (publish_clock, real_time_factor 0) ---------------------------------------
    def _lockstep_command(self, stamp_msg):
        """Take a command's stamp into the lockstep and step at once what it allows."""
        stamp_ns = stamp_msg.sec * 1_000_000_000 + stamp_msg.nanosec
        t_c = stamp_ns * 1e-9
        # On the plant's clock: a clock value it published (however late the command comes
        # in, e.g. when the plant ran free), not zero, not from another clock or before a reset.
        if stamp_ns <= 0 or t_c > self._stepper.t + MAX_STAMP_SKEW:
            return
        self._lock.command(t_c)
        if self._lock.limit is not None:
            self._on_tick()

    def _lockstep_allows(self):
        """Return whether the lockstep lets the plant step its next publish interval."""
        lock, wall = self._lock, time.perf_counter()
        timeouts = lock.timeouts
        allowed = lock.allows(self._stepper.t, wall, self._commands.active)
        if lock.timeouts > timeouts:
            self.get_logger().warning(
                f'lockstep: no command for {lock.timeout} s of wall time at t = '
                f'{self._stepper.t:.6f} s (newest command {lock.newest:.6f} s, interval '
                f'{lock.last_interval:.6f} s); stepping on without commands until the next one')
        elif not allowed and wall - max(lock.waiting_since, self._clock_repeated) > \
                LOCKSTEP_REPEAT:
            self._clock_repeated = wall
            if self._clock_pub is not None:
                self._clock_pub.publish(ClockMsg(clock=self._stamp()))
        return allowed

    def _keep_pace(self, wall):
        """
        Return the integrator time the pacing is due at ``wall`` (perf_counter s).

        None after an overrun: the integrator lagged by more than MAX_LAG, so the
        pacing is re-anchored to it (the lag is lost, counted in
        ``time_lost_to_overruns``) and the command stream forgets its last command
        (command times before and after a re-anchor are not comparable).
        """
        return self._pacing.keep_pace(wall, self._stepper.t)

    # -- output -------------------------------------------------------------------
    def _stamp(self):
        """
        Return the stamp of the current state: the time it is valid at.

        With /clock owned by the node that is the integrator time.  In real time
        it is the node-clock time the pacing maps the integrator time to, so a
        state published late (the integrator catching up after the process was
        descheduled, in a burst of publishes) carries the time it describes,
        not the time it was sent; the inverse of the placement of a command
        (:meth:`CommandStream.command_time`).
        """
        cfg = self._cfg
        if cfg.publish_clock:
            return stamp(self._stepper.t)
        wall, now_ns = self._clock_now()
        if cfg.rtf <= 0:
            return time_msg(now_ns)
        behind = self._pacing.behind(wall, self._stepper.t)
        return time_msg(now_ns - int(round(behind * 1e9)))

    def _publish(self):
        cfg, stepper, plant = self._cfg, self._stepper, self._cfg.plant
        now = self._stamp()
        if self._clock_pub is not None:
            self._clock_pub.publish(ClockMsg(clock=now))
        theta, theta_dot = stepper.theta, stepper.theta_dot
        js = JointState()
        js.header.stamp = now
        js.name = cfg.names
        js.position = (plant.B.T @ theta).tolist()
        js.velocity = (plant.B.T @ theta_dot).tolist()
        js.effort = [] if cfg.exact else stepper.u.tolist()
        self._js_pub.publish(js)
        w = stepper.w
        state = self._odometry.update(stepper.t, theta, theta_dot, w, stepper.v)
        self._odom_tf.publish(now, state, cfg.odom_frame, cfg.base_frame)
        self._display.update(stepper.t, theta, w, now, state)

    def _on_reset(self, request, response):
        try:
            self._driver.reset()
            self._odometry.reset()
            self._lock.clear()
            self._anchor()
            self._window = (time.perf_counter(), 0.0, self._compute)
            self._fault = ''
            self._counts['resets'] += 1
            self._publish()
            response.success = True
            response.message = json.dumps({'t': self._stepper.t, 'state': 'nominal posture '
                                           'at rest', 'scenario': self._cfg.scenario})
        except Exception as exc:  # noqa: B902 - a service must answer
            response.success = False
            response.message = f'reset failed: {exc}'
        return response

    def statistics(self):
        """JSON-able counters and timing (what /diagnostics reports)."""
        cfg, stepper = self._cfg, self._stepper
        wall0, sim0, comp0 = self._window
        wall, comp = time.perf_counter(), self._compute
        sim = stepper.t
        elapsed, spent = wall - wall0, comp - comp0
        out = {
            'scenario': cfg.scenario, 'dynamics': cfg.dynamics, 'input_mode': cfg.mode,
            'shape_prescribed': cfg.exact, 'time': sim, 'steps': stepper.steps,
            'step_size': cfg.dt, 'step_limit': cfg.step_limit,
            'real_time_factor_achieved': (sim - sim0) / elapsed if elapsed > 0 else 0.0,
            'real_time_factor_capacity': (sim - sim0) / spent if spent > 0 else 0.0,
            'time_lost_to_overruns': self._pacing.time_lost,
            'command_active': self._commands.active,
            'model': self._family or cfg.plant.name, 'joints': len(cfg.names),
            'last_drop': self._last_drop,
            'stream_frequency': self._commands.frequency,
            'stream_frequency_max': cfg.max_frequency,
            'stream_refusal': self._commands.refusal,
            'substeps': stepper.substeps, 'substeps_max': self._driver.substeps_max,
            'spectral_radius': self._driver.spectral_radius_last,
            'step_retries': self._driver.retries,
            'last_recovery': self._driver.last_recovery,
            'fault': self._fault,
            'lockstep': cfg.lockstep,
            'tf': self._odom_tf.tf_state,
        }
        out.update(self._lock.statistics())
        self._counts['overruns'] = self._pacing.overruns
        self._counts['refused'] = self._commands.refused
        out.update({f'commands_{k}': v for k, v in self._counts.items()})
        out.update({f'dropped_{k}': v for k, v in self._dropped.items()})
        return out

    def _on_diagnostics(self):
        try:
            stats = self.statistics()
            self._window = (time.perf_counter(), self._stepper.t, self._compute)
            recovered = self._counts['recoveries'] > self._recovered   # in the last second
            self._recovered = self._counts['recoveries']
            level, message = plant_status(
                self._fault, self._driver.last_recovery if recovered else '',
                self._commands.refusal, self._dropped, self._last_drop,
                self._lock.timeout if self._lock.released else None)
            self._diag_pub.publish(diagnostic_array(self, 'plant_sim', level, message, stats,
                                                    self._stamp()))
        except Exception as exc:  # noqa: B902 - never let a callback raise
            if self.context.ok():
                self.get_logger().error(f'diagnostics: {exc!r}', throttle_duration_sec=5.0)


def main(args=None):
    """
    Run the node (``ros2 run rectifier_ros plant_sim [--executor=events|single]``).

    The default is the EventsExecutor: next to a fast oscillator the
    SingleThreadedExecutor's own work takes most of the plant's CPU.
    """
    return run_node(PlantSim, args, executor_factory=executor_from_argv(args),
                    sigint_shutdown=True)


if __name__ == '__main__':
    sys.exit(main())
