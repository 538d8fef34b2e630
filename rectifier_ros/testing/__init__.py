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
Scaffolding shared by the tests, the benchmarks and ``rectifier_demo``.

* :mod:`.dds`: the local-only DDS settings (shared memory, localhost discovery) and the
  check that refuses anything else;
* :mod:`.processes`: a node of this package as a separate process, and a group of them;
* :mod:`.harness`: nodes under test plus a probe node on one executor, in-process.

Only code that drives the nodes imports this package; ``core`` and ``models`` never do.
"""
