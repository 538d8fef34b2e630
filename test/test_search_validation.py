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

"""The quick set of ``bench/search_validation.py``: no dense scan beats the global search."""

import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                'bench'))

import search_validation  # noqa: E402


@pytest.mark.parametrize('case', list(search_validation.cases(quick=True)),
                         ids=lambda c: c[0])
def test_no_scan_beats_the_search(case):
    """The scan's best cost is not below the search's by more than 1e-9 (relative)."""
    _, model, objective, speed, points = case
    status, ours, scan = search_validation.check(model, objective, speed, points)
    assert status == 'ok'
    assert scan[1] >= ours[1] * (1 - 1e-9) - 1e-15
