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

"""Pin BLAS/OpenMP to one thread: small eigenproblems run ~10x slower threaded on 2 cores."""

_LIMITER = []


def limit_blas_threads(count=1):
    """
    Limit the BLAS and OpenMP thread pools of this process to ``count`` threads.

    Uses threadpoolctl when installed (it acts on already loaded libraries);
    returns True when a limit was applied.  Setting ``OPENBLAS_NUM_THREADS=1``
    before Python starts has the same effect.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return False
    import numpy  # noqa: F401 - load BLAS so that the limit applies to it
    _LIMITER.append(threadpool_limits(limits=int(count)))
    return True
