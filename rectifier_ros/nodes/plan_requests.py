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
The planner's open plan requests: the newest one wins, the service calls follow it.

Each request gets an increasing key.  Adding one supersedes every open request
except the one running in the worker (which cannot be interrupted); that one is
superseded when it finishes (:meth:`PlanRequests.finished` returns None for it).
A superseded request's service replies move to the newest request, so every call
is answered with the outcome of the newest plan.  ``superseded`` counts them.
"""

from dataclasses import dataclass, field


@dataclass(eq=False)
class PlanRequest:
    """One request: its trigger, the configuration it plans and the replies waiting."""

    trigger: str
    config: object
    replies: list = field(default_factory=list)


class PlanRequests:
    """The open requests by key (module docstring)."""

    def __init__(self):
        """Start with none open."""
        self._open = {}
        self.newest = 0
        self.superseded = 0

    def __bool__(self):
        """Whether a request is open (planned or waiting to be)."""
        return bool(self._open)

    def add(self, trigger, config, reply=None, running=None):
        """Open a request (``running``: the key the worker runs now); return its key."""
        self.newest += 1
        request = PlanRequest(trigger, config, [] if reply is None else [reply])
        for key in [k for k in self._open if k != running]:
            self._supersede(key, request)
        self._open[self.newest] = request
        return self.newest

    def finished(self, key):
        """Close request ``key``; return it, or None if it was superseded (or unknown)."""
        if key not in self._open:
            return None
        if key != self.newest:
            self._supersede(key, self._open[self.newest])
            return None
        return self._open.pop(key)

    def newest_config(self):
        """Return the configuration of the newest open request, or None."""
        request = self._open.get(self.newest)
        return None if request is None else request.config

    def _supersede(self, key, newer):
        old = self._open.pop(key)
        self.superseded += 1
        newer.replies.extend(old.replies)
