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
Exceptions of the kernels: plain ``ValueError`` / ``ImportError`` subclasses.

The kernels import nothing else of rectifier_ros; the plants in
:mod:`rectifier_ros.core` and :mod:`rectifier_ros.models` turn a
:class:`KernelArgumentError` that reaches a user into the core's error types.
"""


class KernelArgumentError(ValueError):
    """A kernel argument has the wrong shape, dtype or value (named in the message)."""


class KernelUnavailable(ImportError):
    """A compiled backend cannot be built or loaded here (the message says why)."""
