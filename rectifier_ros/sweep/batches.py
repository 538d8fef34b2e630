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
Cases per task: long enough that an executor's cost per task is small, short enough to balance.

A process pool or a Dask cluster pays a fixed cost per task (pickling the inputs and the
rows, a round trip to the worker, the scheduler's bookkeeping), a few milliseconds here:
as much as a whole leech plan.  A task therefore evaluates a batch of consecutive cases
whose expected wall time is about :data:`TARGET_SECONDS`, judged from the cases' own
``solve_time`` so far (the first tasks are single cases, until one is timed).  Near the
end of a sweep batches shrink so that every worker still gets some of what is left.
Batching does not change a row: every case is still :func:`~.run.evaluate_case` on its
own inputs.  A batch is also what an interrupted sweep can lose (its rows are journaled
when the batch returns), so the target stays well under a second.
"""

import math

#: Wall time a batch of cases should take in its worker (s).
TARGET_SECONDS = 0.2
#: Cases per batch at most.
MAX_CASES = 32


class BatchSizer:
    """
    Batch sizes for ``workers`` workers from the mean ``solve_time`` of the rows so far.

    ``size(remaining)`` is ``TARGET_SECONDS / mean`` cases (1 before any row is timed),
    at most :data:`MAX_CASES` and at most ``ceil(remaining / (2 workers))``.
    """

    def __init__(self, workers, target=TARGET_SECONDS, limit=MAX_CASES):
        self.workers = max(1, int(workers))
        self.target = float(target)
        self.limit = max(1, int(limit))
        self._seconds = 0.0
        self._timed = 0

    def observe(self, rows):
        """Count the ``solve_time`` of finished rows."""
        for row in rows:
            seconds = row.get('solve_time')
            if seconds is not None and math.isfinite(seconds) and seconds >= 0:
                self._seconds += seconds
                self._timed += 1

    def size(self, remaining):
        """Cases for the next batch when ``remaining`` cases are not yet submitted."""
        if remaining <= 0:
            return 0
        if self._timed == 0:
            return 1
        mean = max(self._seconds / self._timed, 1e-6)
        size = min(max(1, int(self.target / mean)), self.limit)
        return min(size, max(1, math.ceil(remaining / (2 * self.workers))))


def batched(jobs, sizer):
    """
    Split ``jobs`` (a list) into consecutive batches; the next size is asked of ``sizer``.

    A generator: each batch is sized when it is drawn, so rows observed in between count.
    """
    start = 0
    while start < len(jobs):
        size = sizer.size(len(jobs) - start)
        yield jobs[start:start + size]
        start += size
