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
Small helpers shared by the rclpy nodes of rectifier_ros.

* QoS profiles: :data:`LATCHED_QOS` (gait), :data:`STREAM_QOS` (publishers
  of joint_states / odom / joint_commands), :data:`STREAM_SUB_QOS`
  (subscribers of such streams; best effort so it matches any publisher),
  :data:`CLOCK_QOS` (/clock publisher).
* :func:`declare_spec`: declare the parameter of a
  :class:`~rectifier_ros.models.registry.ParameterSpec` (the schema every
  node's parameters are written in) and return its value; a value of the
  wrong type or out of range raises ``InvalidArgumentError``.
* :func:`declare`: declare a parameter with a full ``ParameterDescriptor``
  (type, description, numeric range, choices listed in the constraints).
* :func:`add_validator`: an on-set-parameters callback that validates the
  *whole* candidate parameter set and rejects it with the reason, never
  letting an exception escape.
* :func:`diagnostic_array`: a ``DiagnosticArray`` with one status.
* :func:`run_node`: the standard ``main()`` (ros2/demos@jazzy talker.py):
  ``KeyboardInterrupt`` / ``ExternalShutdownException`` (SIGINT and SIGTERM
  under rclpy's signal handlers) end it cleanly with exit status 0.
"""

import functools
import math
import signal
import sys

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from ..core.errors import InvalidArgumentError, RectifierValueError

#: Reliable + transient local, depth 1: a latched topic (the gait).  Publisher
#: and subscriber must both use it, or a late subscriber gets nothing.
LATCHED_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Publishers of periodic streams: reliable, volatile, depth 10 (matches
#: reliable and best-effort subscribers alike).
STREAM_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
#: Subscribers of periodic streams (commands, states): best effort, depth 10,
#: so that both reliable and best-effort publishers connect; latest wins.
STREAM_SUB_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                            reliability=ReliabilityPolicy.BEST_EFFORT,
                            durability=DurabilityPolicy.VOLATILE)
#: /clock publisher (rclpy's TimeSource subscribes best effort, depth 1).
CLOCK_QOS = QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)

_ARRAY_TYPES = {
    'string_array': Parameter.Type.STRING_ARRAY,
    'double_array': Parameter.Type.DOUBLE_ARRAY,
    'integer_array': Parameter.Type.INTEGER_ARRAY,
    'bool_array': Parameter.Type.BOOL_ARRAY,
}


def declare_spec(node, spec, *, name=None, default=None, read_only=False, upper=None,
                 constraints='', dynamic_typing=False):
    """
    Declare the parameter described by ``spec`` and return its value.

    Parameters
    ----------
    node : rclpy.node.Node
        The node declaring the parameter.
    spec : rectifier_ros.models.registry.ParameterSpec
        Name, default (its type is the parameter type), description,
        inclusive range ``min`` / ``max`` (None = open) and ``choices``.
    name : str, optional
        Declared name when it differs from ``spec.name`` (e.g. a
        ``<family>.`` prefix).
    default : optional
        Default replacing ``spec.default`` (already checked by the caller,
        e.g. a scenario file's value).
    read_only : bool
        Reject every change after declaration.
    upper : float, optional
        Upper bound tighter than ``spec.max``.
    constraints : str
        Extra text for ``additional_constraints``.
    dynamic_typing : bool
        Accept values of any type (the node's validator checks them).

    Raises
    ------
    InvalidArgumentError
        An override of the wrong type or outside the range.

    """
    name = spec.name if name is None else name
    default = spec.default if default is None else default
    lo, hi = spec.min, spec.max
    if upper is not None:
        hi = upper if hi is None else min(hi, upper)
    rng = None
    if lo is not None or hi is not None:
        rng = (-math.inf if lo is None else lo, math.inf if hi is None else hi)
    kind = spec.type_name
    try:
        return declare(node, name, default, spec.description, rng, choices=spec.choices,
                       read_only=read_only, array_type=kind if kind.endswith('_array') else None,
                       constraints=constraints, dynamic_typing=dynamic_typing)
    except InvalidParameterTypeException:
        raise InvalidArgumentError(
            f'parameter {name} must be of type {kind} (write floats as floats, '
            'e.g. 1.0)') from None
    except InvalidParameterValueException as exc:
        raise InvalidArgumentError(f'parameter {name}: {exc}') from None


def declare(node, name, default, description, range=None, *, choices=None,  # noqa: A002
            read_only=False, array_type=None, constraints='', dynamic_typing=False):
    """
    Declare parameter ``name`` with a descriptor and return its value.

    Parameters
    ----------
    node : rclpy.node.Node
        The node declaring the parameter.
    name : str
        Parameter name (``.`` separates nested YAML keys).
    default : bool, int, float, str or list
        Default value; its Python type is the parameter type (write floats
        as floats).  An empty list needs ``array_type``.
    description : str
        Human-readable description, with units.
    range : (lo, hi) or (lo, hi, step), optional
        Inclusive numeric range, enforced by rclpy (FloatingPointRange for
        floats, IntegerRange for ints).  Use ``math.inf`` for an open end.
    choices : sequence of str, optional
        Allowed values, listed in ``additional_constraints`` (rclpy does
        not enforce them: check them in the node's validator).
    read_only : bool
        Reject every change after declaration.
    array_type : {'string_array', 'double_array', 'integer_array', 'bool_array'}
        Type of an empty-list default.
    constraints : str
        Extra text for ``additional_constraints``.
    dynamic_typing : bool
        Accept values of any type after declaration.

    Returns
    -------
    The effective value (parameter override first, then ``default``).

    """
    descriptor = ParameterDescriptor(description=description, read_only=read_only,
                                     dynamic_typing=dynamic_typing)
    notes = [constraints] if constraints else []
    if choices:
        notes.append('one of: ' + ', '.join(str(c) for c in choices))
    if range is not None:
        lo, hi = range[0], range[1]
        step = range[2] if len(range) > 2 else None
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise TypeError(f'parameter {name}: a range needs a numeric default')
        if isinstance(default, int):
            descriptor.integer_range = [IntegerRange(
                from_value=int(lo) if math.isfinite(lo) else -2 ** 63,
                to_value=int(hi) if math.isfinite(hi) else 2 ** 63 - 1,
                step=int(step or 1))]
        else:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(lo) if math.isfinite(lo) else -sys.float_info.max,
                to_value=float(hi) if math.isfinite(hi) else sys.float_info.max,
                step=float(step or 0.0))]
    descriptor.additional_constraints = '; '.join(notes)
    if isinstance(default, (list, tuple)) and len(default) == 0:
        if array_type not in _ARRAY_TYPES:
            raise TypeError(f'parameter {name}: an empty-list default needs array_type')
        ptype = _ARRAY_TYPES[array_type]
        param = node.declare_parameter(name, ptype, descriptor)
        if param.type_ == Parameter.Type.NOT_SET:
            node.set_parameters([Parameter(name, ptype, [])])
            return []
        return param.value
    return node.declare_parameter(name, default, descriptor).value


def parameter_values(node):
    """Return ``{name: value}`` of every parameter declared on ``node``."""
    return {name: p.value for name, p in node.get_parameters_by_prefix('').items()}


def add_validator(node, validate):
    """
    Register ``validate(candidate, changed)`` as an on-set-parameters callback.

    ``candidate`` maps every declared parameter to its value after the
    change, ``changed`` only the parameters being set.  ``validate`` raises
    a ``ValueError`` (e.g. a :class:`RectifierValueError`) whose text is the
    rejection reason, or returns normally to accept; the parameters keep
    their old values when it raises.  Other exceptions are rejected too
    (reason ``internal error: ...``) and logged, never propagated into the
    executor.  Returns the registered callback handle.
    """
    def callback(params):
        changed = {p.name: p.value for p in params}
        candidate = parameter_values(node)
        candidate.update(changed)
        try:
            validate(candidate, changed)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        except Exception as exc:  # noqa: B902 - a callback must never raise
            node.get_logger().error(f'parameter validation failed: {exc!r}')
            return SetParametersResult(successful=False, reason=f'internal error: {exc!r}')
        return SetParametersResult(successful=True)

    return node.add_on_set_parameters_callback(callback)


def stamp(seconds):
    """Return ``builtin_interfaces/Time`` for a time in seconds (>= 0)."""
    sec = math.floor(seconds)
    nanosec = int(round((seconds - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nanosec)


def diagnostic_array(node, name, level, message, values, stamp_msg=None):
    """
    Build a ``DiagnosticArray`` holding one ``DiagnosticStatus``.

    ``level`` is ``DiagnosticStatus.OK``, ``WARN``, ``ERROR`` or ``STALE``;
    ``values`` a dict whose items become ``KeyValue`` strings; the
    ``hardware_id`` is the node's fully qualified name so that namespaced
    copies of a node stay apart on ``/diagnostics``.
    """
    msg = DiagnosticArray()
    msg.header.stamp = stamp_msg if stamp_msg is not None else node.get_clock().now().to_msg()
    status = DiagnosticStatus(level=level, name=f'{node.get_fully_qualified_name()}: {name}',
                              message=str(message),
                              hardware_id=node.get_fully_qualified_name())
    status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    msg.status = [status]
    return msg


class PollingEventsExecutor:
    """
    ``rclpy.experimental.EventsExecutor`` whose ``spin()`` returns on shutdown.

    In rclpy 7.1.6 ``EventsExecutor.spin()`` keeps blocking after SIGINT /
    SIGTERM shut the context down (measured: the process never exits), while
    ``spin_once`` in a loop sees the shutdown; so ``spin`` loops here.  (Its
    rclpy 7.1.6 version supports no guard conditions: nodes that use them,
    like ``gait_planner``, stay on the SingleThreadedExecutor.)
    """

    def __init__(self, context=None):
        """Wrap a new EventsExecutor on ``context`` (default context if None)."""
        from rclpy.experimental import EventsExecutor
        self._executor = EventsExecutor(context=context)
        self._context = context if context is not None else rclpy.get_default_context()

    def spin(self):
        """Spin until the context is shut down."""
        while self._context.ok():
            self._executor.spin_once(timeout_sec=0.1)

    def __getattr__(self, name):
        return getattr(self._executor, name)


def executor_factory(name='single'):
    """Return a factory of the executor named ``'single'`` or ``'events'``."""
    if name == 'events':
        return PollingEventsExecutor
    if name == 'single':
        return SingleThreadedExecutor
    raise InvalidArgumentError(f'unknown executor {name!r}; expected single or events')


def executor_from_argv(args=None, default='events'):
    """Return the executor factory chosen by ``--executor=events|single`` on the command line."""
    name = default
    for arg in remove_ros_args(sys.argv if args is None else args)[1:]:
        if arg.startswith('--executor='):
            name = arg.split('=', 1)[1]
    return executor_factory(name)


def _ignore(signum, frame):
    """Python-level SIGINT handler that does nothing (see :func:`ignore_sigint_in_python`)."""


def ignore_sigint_in_python():
    """
    Make SIGINT shut the rclpy context down without raising KeyboardInterrupt.

    Call it before ``rclpy.init``.  ``rclpy.init`` installs rclpy's own SIGINT
    handler, which shuts every context down from rclpy's signal thread, wakes
    the executors through their signal guard conditions and then calls the
    handler it found installed; by default that is Python's
    ``default_int_handler`` (KeyboardInterrupt), here a handler that does
    nothing.  The shutdown must not be done from a Python-level handler:
    such a handler runs between two bytecodes of the main thread, possibly
    inside ``Context.ok()`` while that holds the context's lock (a
    non-reentrant ``threading.Lock`` that every spin iteration takes), and
    ``rclpy.try_shutdown()`` waits for the same lock: the process would
    never exit.
    """
    signal.signal(signal.SIGINT, _ignore)


def run_node(node_factory, args=None, executor_factory=SingleThreadedExecutor,
             sigint_shutdown=False):
    """
    Run one node until shutdown; return the process exit status.

    The standard ``main()`` of ros2/demos@jazzy ``talker.py``: ``rclpy.init``,
    spin, and ``KeyboardInterrupt`` / ``ExternalShutdownException`` as a
    clean exit (rclpy's default signal handlers turn both SIGINT and SIGTERM
    into a context shutdown), then ``destroy_node`` and ``try_shutdown``.
    A configuration error while constructing the node (a ``ValueError``
    subclass from :mod:`rectifier_ros.core.errors`) is printed without a
    traceback and gives exit status 2.  ``sigint_shutdown``: SIGINT only shuts
    the context down (:func:`ignore_sigint_in_python`) instead of also raising
    KeyboardInterrupt, which could land inside a callback at any bytecode; the
    spin loop then ends through the shutdown (the clean path; the
    EventsExecutor needs it).
    """
    if sigint_shutdown:
        ignore_sigint_in_python()
    rclpy.init(args=args)
    node = None
    executor = None
    status = 0
    try:
        node = node_factory()
        executor = executor_factory()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # A signal handler may shut the context down between the executor's ok()
        # check and its wait set (rclpy raises RCLError, a RuntimeError, there):
        # that is a clean shutdown too; anything else is re-raised.
        if rclpy.ok():
            raise
    except RectifierValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        status = 2
    finally:
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status


def shutdown_safe(callback):
    """
    Swallow the KeyboardInterrupt that SIGINT raises inside a callback.

    rclpy's signal handler has already shut the context down, so the spin
    loop ends anyway; escaping the callback, the interrupt would make the
    EventsExecutor log a FATAL "Exception in callback" on every Ctrl-C.
    A service callback gets its (unfilled) response back.
    """
    @functools.wraps(callback)
    def wrapper(self, *args):
        try:
            return callback(self, *args)
        except KeyboardInterrupt:
            return args[1] if len(args) == 2 else None
    return wrapper


class TickStats:
    """Ring buffer of wall-clock periods between ticks (for diagnostics)."""

    def __init__(self, size=4096):
        self.periods = np.zeros(size)
        self.count = 0
        self.last = None

    def tick(self, now):
        """Record a tick at ``now`` (s, wall clock)."""
        if self.last is not None:
            self.periods[self.count % self.periods.size] = now - self.last
            self.count += 1
        self.last = now

    def summary(self):
        """Rate and period percentiles of the recorded ticks ({} before two ticks)."""
        n = min(self.count, self.periods.size)
        if n == 0:
            return {}
        p = self.periods[:n] if self.count <= self.periods.size else self.periods
        return {'rate_hz': 1.0 / float(np.mean(p)),
                'period_p50_ms': 1e3 * float(np.percentile(p, 50)),
                'period_p99_ms': 1e3 * float(np.percentile(p, 99)),
                'period_max_ms': 1e3 * float(np.max(p))}
