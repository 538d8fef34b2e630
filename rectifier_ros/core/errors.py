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
Exceptions of the numerical core.

Invalid input raises a ``ValueError`` subclass that names the offending
field.  Outcomes of a well-posed optimal gait problem that has no ordinary
solution (infeasible, unbounded, optimum on the search boundary) are not
exceptions: :func:`rectifier_ros.core.solver.solve_optimal_gait` reports them
in its result's ``status``.  :meth:`GaitResult.raise_for_status` turns them
into the :class:`GaitProblemError` subclasses below for callers who prefer
exceptions.
"""


class RectifierValueError(ValueError):
    """Base class of every input error raised by rectifier_ros."""


class InvalidModelError(RectifierValueError):
    """A model matrix or parameter has the wrong shape, value or structure."""


class InvalidArgumentError(RectifierValueError):
    """An argument of a solver or analysis function is out of its domain."""


class GaitProblemError(RuntimeError):
    """
    A well-posed gait problem has no ordinary optimum.

    Attributes
    ----------
    status : str
        One of ``'infeasible'``, ``'unbounded'``, ``'boundary'``, ``'failed'``.
    result : GaitResult or None
        The full solver result (diagnostics, and for ``'boundary'`` the best
        gait found on the search range).

    """

    status = 'failed'

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


class InfeasibleError(GaitProblemError):
    """No gait reaches the speed: Y(omega) has no positive eigenvalue."""

    status = 'infeasible'


class UnboundedError(GaitProblemError):
    """The cost is unbounded below on the speed constraint."""

    status = 'unbounded'


class BoundaryOptimumError(GaitProblemError):
    """The optimum over the frequency range lies on its boundary."""

    status = 'boundary'
