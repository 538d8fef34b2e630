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
What each ``rectifier-gait`` subcommand does once :mod:`rectifier_ros.cli` has parsed it.

A subcommand is a function ``(args, scenario, output) -> exit status``:
``args`` the parsed :class:`argparse.Namespace`, ``scenario`` the loaded
:class:`~rectifier_ros.scenarios.Scenario`, ``output`` the CLI's writer
(``output.emit(payload, text)`` prints the JSON payload under ``--json``
and the text otherwise; ``output.dumps(obj)`` renders JSON inline).

* :mod:`.gait`: ``plan``, ``simulate``, ``figures`` (a batoid scenario's
  figures: :mod:`.batoid_figures`);
* :mod:`.turning`: ``plan`` and ``simulate`` with ``--yaw-rate``;
* :mod:`.analysis`: ``modes``, ``basic``;
* :mod:`.batoid_report`: ``batoid-report`` (every analysis of section 4.2).
"""

#: Exit status of ``rectifier-gait``: ok; infeasible, unbounded or boundary outcome; invalid input.
EXIT_OK, EXIT_PROBLEM, EXIT_INVALID = 0, 1, 2
