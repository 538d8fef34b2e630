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
Nodes in-process: nodes under test plus a probe on one executor; probes spun in a thread.

:class:`NodeHarness` spins in the caller's thread, every wait bounded: :func:`spin_until`
returns the predicate's last value, falsy on timeout, so a test writes
``assert harness.spin_until(lambda: received, 5.0)``.  The caller owns its rclpy context
(the ``ros_context`` fixture of test/conftest.py) and passes it to the nodes
(``Node(..., context=context)``).  :class:`SpinningNode` is a probe in a context of its
own spun by a background thread, for callers that wait on other processes.
"""

import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter


def spin_until(executor, predicate, timeout, period=0.02):
    """
    Spin ``executor`` until ``predicate()`` is true; give up after ``timeout`` seconds.

    Returns the last value of ``predicate()`` (falsy on timeout).  Each ``spin_once`` waits
    at most ``period`` seconds, and the loop stops early when the executor's context is
    shut down.
    """
    deadline = time.monotonic() + timeout
    result = predicate()
    while not result:
        remaining = deadline - time.monotonic()
        if remaining <= 0 or not executor.context.ok():
            break
        executor.spin_once(timeout_sec=min(period, remaining))
        result = predicate()
    return result


def node_arguments(context, params_file=None, cli=(), overrides=(), namespace=None):
    """
    Keyword arguments of a node constructor: context, ``cli_args``, parameter overrides.

    ``params_file`` becomes ``--ros-args --params-file FILE``, ``cli`` follows it;
    ``overrides`` is a mapping or ``(name, value)`` pairs.
    """
    args = ['--ros-args']
    if params_file is not None:
        args += ['--params-file', str(params_file)]
    pairs = overrides.items() if hasattr(overrides, 'items') else overrides
    kwargs = {'context': context, 'cli_args': args + list(cli),
              'parameter_overrides': [Parameter(k, value=v) for k, v in pairs]}
    if namespace:
        kwargs['namespace'] = namespace
    return kwargs


class NodeHarness:
    """
    Nodes under test and a probe node (subscriptions, publishers, clients) on one executor.

    ``executor`` is the executor class (``SingleThreadedExecutor`` unless given);
    ``period`` bounds each ``spin_once`` of :meth:`spin_until`.
    """

    def __init__(self, context, nodes=(), probe_name='probe', probe_namespace=None,
                 executor=SingleThreadedExecutor, period=0.02):
        """Create the probe in ``probe_namespace`` and add it and ``nodes`` to the executor."""
        self.context = context
        self.period = period
        self.executor = executor(context=context)
        self.probe = rclpy.create_node(probe_name, context=context,
                                       namespace=probe_namespace or '')
        self.nodes = []
        for node in nodes:
            self.add(node)
        self.executor.add_node(self.probe)

    @property
    def node(self):
        """Return the (first) node under test."""
        return self.nodes[0]

    @property
    def name(self):
        """Fully qualified name of the node under test."""
        return self.node.get_fully_qualified_name()

    def add(self, node):
        """Spin ``node`` too; destroy it on :meth:`close`; return it."""
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def spin_until(self, predicate, timeout=10.0):
        """:func:`spin_until` on this harness's executor."""
        return spin_until(self.executor, predicate, timeout, self.period)

    def spin_for(self, seconds):
        """Spin for ``seconds``."""
        spin_until(self.executor, lambda: False, seconds, self.period)

    def subscribe(self, topic, msg_type, qos=10):
        """Subscribe the probe to ``topic``; return the list the messages are appended to."""
        box = []
        self.probe.create_subscription(msg_type, topic, box.append, qos)
        return box

    def set_params(self, values):
        """``set_parameters_atomically`` on the node under test (a ``{name: value}``)."""
        return self.node.set_parameters_atomically(
            [Parameter(k, value=v) for k, v in values.items()])

    def value(self, name):
        """Value of parameter ``name`` of the node under test."""
        return self.node.get_parameter(name).value

    def call(self, srv_type, name, request=None, timeout=10.0, ready_timeout=None):
        """
        Call service ``name`` from the probe and return the response.

        Fails (AssertionError) if the service is not found within ``ready_timeout`` s
        (default ``timeout``) or does not answer within ``timeout`` s of spinning.
        """
        client = self.probe.create_client(srv_type, name)
        ready_timeout = timeout if ready_timeout is None else ready_timeout
        try:
            assert self.spin_until(client.service_is_ready, ready_timeout), f'{name} not found'
            future = client.call_async(srv_type.Request() if request is None else request)
            assert self.spin_until(future.done, timeout), f'{name} did not answer'
            return future.result()
        finally:
            self.probe.destroy_client(client)

    def close(self):
        """Shut the executor down and destroy the probe and the nodes under test."""
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        self.probe.destroy_node()


class SpinningNode:
    """
    A node in an rclpy context of its own, spun by a background thread.

    For a probe that records or calls while the caller's thread waits on other processes
    (the monitor of the multi-process tests, the benchmarks' probe).  The thread runs
    ``spin_once`` (at most ``period`` s each) until the context shuts down: an
    EventsExecutor's ``spin()`` does not return on shutdown.  Call :meth:`start` once the
    node's subscriptions exist.
    """

    def __init__(self, name, namespace=None, executor=SingleThreadedExecutor, period=0.05):
        """Create the context, the node and its executor; do not spin yet."""
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, namespace=namespace or '', context=self.context)
        self.executor = executor(context=self.context)
        self.executor.add_node(self.node)
        self.period = period
        self._thread = threading.Thread(target=self._spin, name=name, daemon=True)

    def start(self):
        """Start the spin thread."""
        self._thread.start()

    def _spin(self):
        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=self.period)
            except Exception:  # noqa: B902 - the executor may be shut down under us
                if self.context.ok():
                    raise

    def close(self):
        """Shut the context down, join the spin thread, destroy the node."""
        try:
            rclpy.try_shutdown(context=self.context)
        finally:
            self._thread.join(timeout=5.0)
            self.executor.shutdown()
            self.node.destroy_node()


class PlannerHarness(NodeHarness):
    """A ``GaitPlanner`` (arguments of :func:`node_arguments`) and a probe node."""

    def __init__(self, context, params_file=None, cli=(), overrides=(), namespace=None):
        """Create the planner and the probe ``gait_planner_probe``."""
        from ..nodes.gait_planner import GaitPlanner
        node = GaitPlanner(**node_arguments(context, params_file, cli, overrides, namespace))
        super().__init__(context, [node], probe_name='gait_planner_probe')
        from std_srvs.srv import Trigger
        self.client = self.probe.create_client(Trigger, f'{self.name}/plan_gait')

    def subscribe(self, topic='/gait', msg_type=None, qos=None):
        """Subscribe the probe (default: the latched ``/gait``); return the message list."""
        from trajectory_msgs.msg import JointTrajectory
        from ..nodes.ros_util import LATCHED_QOS
        return super().subscribe(topic, JointTrajectory if msg_type is None else msg_type,
                                 LATCHED_QOS if qos is None else qos)

    def call_plan(self, timeout=60.0):
        """Call ``~/plan_gait``; return ``(success, decoded JSON summary)``."""
        import json
        from std_srvs.srv import Trigger
        assert self.spin_until(self.client.service_is_ready, 10.0), 'plan_gait not found'
        future = self.client.call_async(Trigger.Request())
        assert self.spin_until(future.done, timeout), 'plan_gait did not answer'
        response = future.result()
        return response.success, json.loads(response.message)
