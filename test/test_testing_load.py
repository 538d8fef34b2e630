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

"""The background load of scripts/stress (testing/load.py): it runs, ends by itself, cleans up."""

import os
import time

from rectifier_ros.testing.load import Load


def test_load_runs_pinned_and_is_removed_on_exit():
    with Load(cpu_core=0, disk=True, seconds=30.0) as load:
        assert len(load.procs) == 2
        root = load.root
        time.sleep(0.5)
        assert load.alive and root.is_dir()
        hog = load.procs[0].pid
        assert os.sched_getaffinity(hog) == {sorted(os.sched_getaffinity(0))[0]}
    assert load.procs == [] and not root.exists()


def test_load_ends_by_itself():
    load = Load(cpu_core=0, disk=True, seconds=0.5).start()
    try:
        deadline = time.monotonic() + 20.0
        while any(p.poll() is None for p in load.procs) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert all(p.poll() is not None for p in load.procs)
    finally:
        load.stop()
