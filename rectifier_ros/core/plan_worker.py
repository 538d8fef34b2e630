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
Running plans off the caller's thread: the plan worker and the plan outcome.

:class:`PlanWorker` runs plan jobs in one daemon thread and hands each
outcome back without blocking the caller: the caller submits a job under an
increasing key and is notified (``notify()``, called from the worker thread,
e.g. an rclpy guard condition's ``trigger``) when an outcome is ready, then
collects it with :meth:`PlanWorker.finished` in its own thread.  Only the
newest job waits: a job that has not started when a newer one is submitted
is dropped (its key is returned by :meth:`PlanWorker.submit`); a running job
cannot be interrupted and finishes, and the caller discards its outcome if
a newer key exists.  :class:`PlanOutcome` is the result of one plan attempt
as the planner reports it (status and JSON-able payload).
"""

from collections import deque
from dataclasses import dataclass
import json
import threading

from .jsonable import jsonable


@dataclass(frozen=True, eq=False)
class PlanOutcome:
    """One plan attempt: ``ok``, ``status`` (the planner's STATUSES), JSON-able ``payload``."""

    ok: bool
    status: str
    payload: dict

    def to_json(self):
        """Strict JSON text of the payload (non-finite numbers become null)."""
        try:        # the common case: plain (or float-subclass) values, all finite
            return json.dumps(self.payload, allow_nan=False, sort_keys=True)
        except (TypeError, ValueError):
            return json.dumps(jsonable(self.payload), allow_nan=False, sort_keys=True)


@dataclass(frozen=True, eq=False)
class Finished:
    """A job's end: its ``key``, and ``value`` (its return) or ``error`` (what it raised)."""

    key: int
    value: object = None
    error: BaseException = None


class PlanWorker:
    """
    One daemon thread that runs the newest job handed to it (module docstring).

    Started on the first job and kept for the next ones.  ``notify()`` is
    called in the worker thread after each outcome is queued; it must not
    block (an rclpy guard condition's ``trigger`` does not).
    """

    def __init__(self, notify, name='gait_planner_solve'):
        """Create the worker; its thread starts with the first job."""
        self._notify = notify
        self._name = name
        self._lock = threading.Condition()
        self._pending = None
        self._running = None
        self._done = deque()
        self._thread = None
        self._stopped = False

    def submit(self, key, job):
        """
        Run ``job()`` in the thread under ``key``; return the keys of jobs it replaced.

        A job submitted while another runs waits for it; a job still waiting is
        replaced (its key is returned, it never runs).
        """
        with self._lock:
            dropped = [] if self._pending is None else [self._pending[0]]
            self._pending = (key, job)
            self._stopped = False
            if self._thread is None:
                self._thread = threading.Thread(target=self._loop, name=self._name, daemon=True)
                self._thread.start()
            self._lock.notify()
        return dropped

    @property
    def running(self):
        """Key of the job running now, or None."""
        with self._lock:
            return self._running

    @property
    def pending(self):
        """Key of the job waiting to run, or None."""
        with self._lock:
            return None if self._pending is None else self._pending[0]

    def finished(self):
        """Return (and forget) the :class:`Finished` jobs, oldest first."""
        out = []
        while self._done:
            out.append(self._done.popleft())
        return out

    def _loop(self):
        while True:
            with self._lock:
                while self._pending is None and not self._stopped:
                    self._lock.wait()
                if self._stopped:
                    self._thread = None
                    return
                (key, job), self._pending = self._pending, None
                self._running = key
            try:
                end = Finished(key, value=job())
            except BaseException as exc:  # noqa: B902 - handed to the caller
                end = Finished(key, error=exc)
            with self._lock:
                self._running = None
            self._done.append(end)
            self._notify()

    def stop(self):
        """Drop a waiting job and let the thread end after its current job."""
        with self._lock:
            self._pending = None
            self._stopped = True
            self._lock.notify()
