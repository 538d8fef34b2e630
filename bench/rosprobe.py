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
The benchmarks' ROS clients: service calls, stream recording, diagnostics, parameters.

One :class:`Probe` owns an rclpy context, a node and a SingleThreadedExecutor
spinning in a background thread.  Waiting is event driven (a future's done
callback sets a ``threading.Event``), never a polling sleep; recording
callbacks only append to preallocated arrays.  A :class:`Caller` is the same
with nothing but service clients on its node, by default under the
EventsExecutor: what a plain service client process has (the round trip of
``~/plan_gait`` is measured with it).  A JointState stream is
subscribed raw: the header stamp is read from the CDR bytes (little-endian
encapsulation, then ``int32 sec, uint32 nanosec``), so the probe does not pay
for deserializing 17-joint messages at 1 kHz.
"""

import struct
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rectifier_ros.testing.harness import SpinningNode
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

_STAMP = struct.Struct('<iI')
#: Best effort (as the plant subscribes: no acknowledgements back to the publisher), deep.
RECORD_QOS = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.BEST_EFFORT)


class StreamRecorder:
    """Receive times (wall clock, ns) and header stamps (ns) of a raw JointState stream."""

    def __init__(self, capacity):
        self.recv = np.zeros(capacity, dtype=np.int64)
        self.stamp = np.zeros(capacity, dtype=np.int64)
        self.count = 0
        self.dropped = 0
        self.active = False

    def __call__(self, raw):
        """Subscription callback (raw bytes)."""
        now = time.time_ns()
        if not self.active:
            return
        i = self.count
        if i >= self.recv.size:
            self.dropped += 1
            return
        sec, nsec = _STAMP.unpack_from(raw, 4)
        self.recv[i] = now
        self.stamp[i] = sec * 1_000_000_000 + nsec
        self.count = i + 1

    def start(self):
        """Clear and start recording."""
        self.count = 0
        self.dropped = 0
        self.active = True

    def stop(self):
        """Stop recording; return ``(receive_ns, stamp_ns)`` copies."""
        self.active = False
        n = self.count
        return self.recv[:n].copy(), self.stamp[:n].copy()


EXECUTORS = {'single': SingleThreadedExecutor, 'events': EventsExecutor}


class _Spinner(SpinningNode):
    """A node in its own context, spun by a background thread (``start()``)."""

    def __init__(self, name, executor='single'):
        super().__init__(name, executor=EXECUTORS[executor], period=0.1)
        self.executor_name = executor

    # -- waiting ------------------------------------------------------------------------
    @staticmethod
    def wait_future(future, timeout):
        """Block until ``future`` is done (event set by its done callback); return it or None."""
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout):
            return None
        return future.result()

    # -- services -----------------------------------------------------------------------
    def trigger_client(self, service):
        """Return a std_srvs/Trigger client of ``service``."""
        return self.node.create_client(Trigger, service)

    def wait_for_service(self, client, timeout):
        """Wait for a service server (rclpy's wait, event based)."""
        return client.wait_for_service(timeout_sec=timeout)

    def call(self, client, timeout=30.0):
        """One Trigger call; return ``(seconds, response)`` (response None on timeout)."""
        t0 = time.perf_counter()
        response = self.wait_future(client.call_async(Trigger.Request()), timeout)
        return time.perf_counter() - t0, response


class Caller(_Spinner):
    """
    Service clients only, ``executor`` ``'events'`` (default) or ``'single'``.

    The probe's /diagnostics subscription and recorders share its one spin
    thread with the responses (a planner's diagnostics arrive next to its
    answer); rclpy's SingleThreadedExecutor also runs a future's done
    callback as a task one executor iteration later, ~0.3 ms on this machine.
    """

    def __init__(self, name='bench_caller', executor='events'):
        """Create the node and start spinning."""
        super().__init__(name, executor)
        self.start()


class Probe(_Spinner):
    """A client node in its own context, spun by a background thread."""

    def __init__(self, name='bench_probe'):
        """Create the node, subscribe /diagnostics and start spinning."""
        super().__init__(name, 'single')
        self.diagnostics = {}
        self._param_clients = {}
        self._diag_event = threading.Event()
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)
        self.start()

    # -- diagnostics --------------------------------------------------------------------
    def _on_diag(self, msg):
        now = time.monotonic()
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            self.diagnostics[status.name] = (now, status.message, values)
        self._diag_event.set()

    def diagnostic(self, name_part, newer_than=0.0, timeout=5.0):
        """Values of the newest status whose name contains ``name_part`` (after ``newer_than``)."""
        deadline = time.monotonic() + timeout
        while True:
            for name, (t, message, values) in list(self.diagnostics.items()):
                if name_part in name and t > newer_than:
                    return values
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self._diag_event.clear()
            self._diag_event.wait(min(left, 0.5))

    # -- parameters ---------------------------------------------------------------------------
    def set_parameters(self, node_name, values, timeout=10.0):
        """Set parameters of a remote node; return True if all were accepted."""
        client = self._param_clients.get(node_name)
        if client is None:
            client = self._param_clients[node_name] = AsyncParameterClient(self.node, node_name)
        if not client.wait_for_services(timeout_sec=timeout):
            return False
        params = [Parameter(k, value=v) for k, v in values.items()]
        result = self.wait_future(client.set_parameters(params), timeout)
        return result is not None and all(r.successful for r in result.results)

    # -- streams --------------------------------------------------------------------------------
    def record_joint_states(self, topic, capacity):
        """Subscribe ``topic`` (JointState, raw) into a new :class:`StreamRecorder`."""
        rec = StreamRecorder(capacity)
        self.node.create_subscription(JointState, topic, rec, RECORD_QOS, raw=True)
        return rec

    def wait_for_messages(self, recorder, count, timeout):
        """Wait until a recording holds ``count`` messages (coarse, 10 ms checks)."""
        deadline = time.monotonic() + timeout
        ev = threading.Event()
        while recorder.count < count and time.monotonic() < deadline:
            ev.wait(0.01)
        return recorder.count >= count
