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
JSON-able copies of result dicts (numpy scalars and arrays, non-finite numbers).

One conversion for everything that prints or sends results as strict JSON
(the ``rectifier-gait --json`` output, the planner's service answers).
"""

import math

import numpy as np


def jsonable(obj):
    """
    Return a copy of ``obj`` that ``json.dumps(..., allow_nan=False)`` accepts.

    Dicts (keys as strings), lists and tuples are copied recursively, arrays
    become lists; bools, strings and None stay, numpy bools become bools;
    numpy integers become ints;
    floats and numpy floats become floats, or None when not finite.  Anything
    else becomes its ``str``.
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, str)) or obj is None:
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return str(obj)
