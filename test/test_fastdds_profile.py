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
config/fastdds_services.xml: service servers wait for the caller's response reader.

rmw_fastrtps answers a request only once the server's response writer has matched the
client's response reader, waiting at most that writer's ``max_blocking_time``; the profile
raises it from Fast DDS's 100 ms to 2 s.  Checked where it acts: a server in a child
process whose client's response reader can never match (transient-local reader, volatile
writer) blocks for the profile's time before it gives the answer up, and for 100 ms
without the profile.  scripts/env.sh and rectifier_ros/testing/dds.py name the same file.
"""

import os
from pathlib import Path
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET

from rectifier_ros.testing import dds

ROOT = Path(__file__).resolve().parent.parent
PROFILE = ROOT / dds.SERVICE_PROFILES
NS = '{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}'

SERVER = """
    import time
    import warnings
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_srvs.srv import Trigger
    rclpy.init()
    server = rclpy.create_node('profile_server')
    server.create_service(Trigger, 'profile_probe', lambda request, response: response)
    caller = rclpy.create_node('profile_caller')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    client = caller.create_client(Trigger, 'profile_probe', qos_profile=qos)
    executor = SingleThreadedExecutor()
    executor.add_node(server)
    executor.add_node(caller)
    # Server and caller share this process's participant: its endpoints match at once.
    while server.count_clients('profile_probe') == 0:
        executor.spin_once(timeout_sec=0.05)
    client.call_async(Trigger.Request())
    blocked = 0.0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        deadline = time.monotonic() + 30.0
        while not caught and time.monotonic() < deadline:
            start = time.monotonic()
            executor.spin_once(timeout_sec=0.05)
            blocked = max(blocked, time.monotonic() - start)
    print('warning:', caught[0].message if caught else None)
    print('blocked', blocked)
    rclpy.try_shutdown()
"""


def max_blocking_time(path):
    """Return the ``service`` data_writer profile's max_blocking_time in seconds."""
    root = ET.parse(path).getroot()
    for writer in root.iter(f'{NS}data_writer'):
        if writer.get('profile_name') == 'service':
            t = writer.find(f'{NS}qos/{NS}reliability/{NS}max_blocking_time')
            return int(t.find(f'{NS}sec').text) + 1e-9 * int(t.find(f'{NS}nanosec').text)
    raise AssertionError(f'{path}: no data_writer profile named "service"')


def server_blocking(profile):
    """Run SERVER in a child with ``profile`` (None: without one); return seconds blocked."""
    env = dict(os.environ)
    env.pop(dds.PROFILES_VARIABLE, None)
    if profile is not None:
        env[dds.PROFILES_VARIABLE] = str(profile)
    out = subprocess.run([sys.executable, '-c', textwrap.dedent(SERVER)], env=env, cwd=ROOT,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert 'client will not receive response' in out.stdout, out.stdout + out.stderr
    return float(out.stdout.split('blocked ')[1].split()[0])


def test_env_sh_and_dds_name_the_shipped_profile():
    out = subprocess.run(['bash', '-c', '. scripts/env.sh && echo "$' + dds.PROFILES_VARIABLE
                          + '"'], cwd=ROOT, capture_output=True, check=True, timeout=30,
                         text=True, env={'PATH': os.environ['PATH']})
    assert out.stdout.strip() == dds.profiles_file() == str(PROFILE)
    assert dds.run_environment({})[dds.PROFILES_VARIABLE] == str(PROFILE)
    assert max_blocking_time(PROFILE) == 2.0


def test_a_server_waits_max_blocking_time_for_the_callers_reader():
    bound = max_blocking_time(PROFILE)
    blocked = server_blocking(PROFILE)
    assert bound - 0.01 <= blocked < 2 * bound, blocked
    # Fast DDS's default without the profile: 100 ms (half the bound leaves room for the
    # pauses of a loaded machine).
    assert server_blocking(None) < bound / 2
