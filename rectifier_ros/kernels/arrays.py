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

"""The array layout compiled kernels take: float64, C-contiguous, writeable."""

import numpy as np


def as_f64(a):
    """
    Return ``a`` as a writeable, C-contiguous float64 array (a copy only if needed).

    Compiled kernels are specialized on array layout and writeability: anything
    else would trigger a fresh multi-second compilation (numba) or be read with
    the wrong strides (C).
    """
    arr = np.asarray(a, dtype=np.float64)
    if arr.flags.c_contiguous and arr.flags.writeable:
        return arr
    return np.array(arr, dtype=np.float64, order='C')


def is_f64(a, shape=None):
    """
    Return whether ``a`` is a float64, C-contiguous, writeable ndarray of ``shape``.

    ``shape`` None accepts any two-dimensional array.
    """
    return (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous
            and a.flags.writeable and (shape is None and a.ndim == 2 or a.shape == shape))
