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

"""The modules run in parallel (conftest.PARALLEL_SAFE) exist and use no ROS graph."""

from pathlib import Path
import re

from conftest import PARALLEL_SAFE

HERE = Path(__file__).resolve().parent
#: What a module that starts nodes, processes or DDS traffic contains.
ROS_USE = re.compile(r'\brclpy\b|rectifier_ros\.nodes|rectifier_ros\.testing\.(processes|harness|'
                     r'load)|\bsubprocess\b|faults_util|\bros_context\b|\bplanner_process\b|'
                     r'\bplanner\)|NodeHarness|run_demo')


def test_every_parallel_module_exists_and_uses_no_ros():
    for name in sorted(PARALLEL_SAFE):
        path = HERE / f'{name}.py'
        assert path.is_file(), name
        if path == Path(__file__).resolve():
            continue
        found = ROS_USE.search(path.read_text(encoding='utf-8'))
        assert found is None, (name, found and found.group(0))
