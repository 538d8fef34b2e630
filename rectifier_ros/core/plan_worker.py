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
Running plans off the caller's thread: the solver thread and the plan outcome.

:class:`SolverThread` runs solves one at a time in one daemon thread, so
that a caller waiting for a solve (the ``gait_planner`` node's executor
callback) can stop waiting at once when it is told to (a shutdown) instead
of after the solve.  :class:`PlanOutcome` is the result of one plan attempt
as the planner reports it (status and JSON-able payload).
"""

from dataclasses import dataclass
import json
import queue
import threading

from .jsonable import jsonable

#: How often a caller waiting for a solve checks whether to keep waiting (s).
WAIT_POLL = 0.05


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


class PlanCancelled(Exception):
    """The wait for a solve was abandoned (the caller stopped waiting)."""


class SolverThread:
    """
    One daemon thread that runs the solves handed to it, one at a time.

    Started on the first job and kept for the next ones (no thread start
    handshake per solve).
    """

    def __init__(self, name='gait_planner_solve'):
        """Create the worker; its thread starts with the first job."""
        self._name = name
        self._jobs = queue.SimpleQueue()
        self._thread = None

    def submit(self, job):
        """Run ``job()`` in the thread (after any job still running)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._loop, args=(self._jobs,),
                                            name=self._name, daemon=True)
            self._thread.start()
        self._jobs.put(job)

    @staticmethod
    def _loop(jobs):
        for job in iter(jobs.get, None):
            job()

    def run(self, fn, keep_waiting, poll=WAIT_POLL):
        """
        Run ``fn()`` in the thread and return its result (or raise its exception).

        Every ``poll`` seconds ``keep_waiting()`` is asked; once it is false
        the wait ends with :class:`PlanCancelled` (the solve itself runs on
        in the daemon thread, its result is dropped).
        """
        box = {}
        done = threading.Event()

        def work():
            try:
                box['result'] = fn()
            except BaseException as exc:  # noqa: B902 - re-raised in the caller
                box['error'] = exc
            finally:
                done.set()

        self.submit(work)
        while not done.wait(poll):
            if not keep_waiting():
                raise PlanCancelled()
        if 'error' in box:
            raise box['error']
        return box['result']

    def stop(self):
        """Let the thread end after its current job (a later submit starts a new one)."""
        if self._thread is not None:
            self._jobs.put(None)
            self._jobs = queue.SimpleQueue()
            self._thread = None
